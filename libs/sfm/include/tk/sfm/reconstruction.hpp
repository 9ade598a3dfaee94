// The state incremental SfM works on: cameras (intrinsics), images with their keypoints and
// poses, and tracks (one per 3D point candidate) built from the pairwise verified matches.
//
// A track is a set of (image, keypoint) observations of one scene point, joined by union-find
// over the verified matches of every pair (BuildTracks). A chain of matches that would put two
// keypoints of one image into a track is inconsistent (a wrong match somewhere): BuildTracks
// never makes that union, so such a chain is split where it conflicts. Matches are joined in
// order of their support (how many third images confirm them through a match to the same
// keypoint), so the true matches form the tracks and a wrong match, having no support, is the
// one that gets refused. Once triangulated, a track carries its point (world frame) and a flag
// per observation telling whether that observation is part of the point (registered image, not an
// outlier).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "tk/geometry/camera.hpp"
#include "tk/geometry/rigid3.hpp"
#include "tk/io/colmap_database.hpp"
#include "tk/io/colmap_model.hpp"

namespace tk::sfm {

struct SfmImage {
  std::uint32_t image_id = 0;   // the database's id
  std::string name;
  std::uint32_t camera_id = 0;
  std::vector<Eigen::Vector2d> keypoints;    // pixels, COLMAP convention
  std::vector<Eigen::Vector2d> normalized;   // keypoints undistorted to X/Z, Y/Z
  std::vector<int> track_of_keypoint;        // -1: in no track
  bool registered = false;
  geometry::Rigid3d cam_from_world;
};

struct TrackElement {
  int image = 0;     // index into Reconstruction::images
  int keypoint = 0;  // index into that image's keypoints
};

struct Track {
  std::vector<TrackElement> elements;
  bool triangulated = false;
  Eigen::Vector3d point_in_world = Eigen::Vector3d::Zero();
  std::vector<char> in_point;  // per element: the observation belongs to the point
  std::array<std::uint8_t, 3> rgb = {128, 128, 128};
  double mean_error_px = -1.0;

  std::size_t NumObservations() const;
};

// Pairwise verified matches between two images (indices into Reconstruction::images).
struct ImagePair {
  int image1 = 0, image2 = 0;
  std::vector<io::ColmapMatch> matches;  // keypoint indices in image1, image2
};

struct Reconstruction {
  std::map<std::uint32_t, geometry::Camera> cameras;
  std::vector<SfmImage> images;
  std::vector<ImagePair> pairs;
  std::vector<Track> tracks;

  const geometry::Camera& CameraOf(const SfmImage& image) const;
  std::size_t NumRegistered() const;
  std::size_t NumPoints() const;  // triangulated tracks
  // Undistorts every keypoint with its camera (after the intrinsics change).
  void ComputeNormalized();
};

struct TrackStats {
  std::size_t num_tracks = 0;
  std::size_t num_matches = 0;
  std::size_t num_unsupported_matches = 0;  // confirmed by no third image
  std::size_t num_conflicting_matches = 0;  // refused: would join two keypoints of one image
  // Joined although they held a keypoint of the same image, at the same pixel (one detection at
  // several orientations): the track keeps one of the two keypoints.
  std::size_t num_same_pixel_keypoints_joined = 0;
};

// Consistent union-find over the verified matches of `reconstruction.pairs` (see above); fills
// `tracks` and every image's `track_of_keypoint`. Tracks are ordered by their smallest (image,
// keypoint). Throws tk::Error for a match that refers to a keypoint the image does not have.
TrackStats BuildTracks(Reconstruction* reconstruction);

// Reprojection error of one observation in pixels; infinity behind the camera.
double ReprojectionErrorPx(const Reconstruction& reconstruction, const Track& track,
                           const TrackElement& element);

// Mean colour of each triangulated point over its observations in the images under `image_dir`
// (image names from the database). Throws tk::Error naming an image that cannot be read.
void ExtractColors(const std::filesystem::path& image_dir, Reconstruction* reconstruction);

// The registered images and triangulated points as a COLMAP model (image and camera ids from the
// database, point ids 1.. in track order, points2D = every keypoint).
io::ColmapModel ToColmapModel(const Reconstruction& reconstruction);

}  // namespace tk::sfm
