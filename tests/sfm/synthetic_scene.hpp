// A synthetic correspondence scene with the capture geometry of a tunnel face survey: stations
// along the tunnel axis, several images per station translated across a rough face ~5 m away.
// Points on the face are projected through the camera model with Gaussian pixel noise; each
// image's keypoints are shuffled and padded with clutter; every pair's verified matches are the
// true correspondences plus a share of wrong ones (what leaks through geometric verification).
// Written into a COLMAP database with tunnelkit's writer, with marker detections and control
// points beside it. World frame: x across the tunnel, y along the axis towards the face, z up.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "tk/geometry/camera.hpp"
#include "tk/geometry/rigid3.hpp"

namespace tk::testing {

struct SyntheticSceneOptions {
  int stations = 3;
  int images_per_station = 5;
  double station_spacing_m = 1.0;   // along the axis
  double across_spacing_m = 0.9;    // between images of a station
  double face_distance_m = 5.0;     // from the first station
  int num_points = 3000;
  double noise_px = 0.5;
  double wrong_match_ratio = 0.05;  // wrong matches per true match in every verified pair
  int clutter_keypoints = 150;      // keypoints of nothing, per image
  double focal_px = 1400;
  int width = 1920, height = 1280;
  geometry::CameraModel model = geometry::CameraModel::kPinhole;
  double k1 = 0.0;                  // for models with distortion
  double k2 = 0.0;                  // for RADIAL and OPENCV
  // The database declares a SIMPLE_RADIAL camera at the true focal length with k1 = 0, whatever
  // the lens (`model`, k1, k2) is: a guess for sfm to refine.
  bool database_simple_radial = false;
  double marker_noise_px = 0.2;
  // Share of a point's keypoints that get a second detection `second_detection_px` away (as a
  // detector can find one blob twice); each match then takes either of the two at random, so
  // chains of matches put two keypoints of one image into one point. Drawn from a generator of
  // their own, after everything else: with 0 the scene is the same as without them.
  double second_detection_ratio = 0.0;
  double second_detection_px = 1.5;
  std::uint64_t seed = 7;
};

struct SyntheticScene {
  geometry::Camera camera;
  std::vector<std::string> names;
  std::vector<geometry::Rigid3d> cams_from_world;
  std::vector<Eigen::Vector3d> points;
  std::map<std::string, Eigen::Vector3d> markers;  // id -> position
  // Per image, per keypoint in the database: the index of the point it sees, or -1 (clutter).
  std::vector<std::vector<int>> point_of_keypoint;
  double extent_m = 0.0;                            // bounding-box diagonal of points + cameras
};

// Writes `database` (must not exist), and when the paths are not empty, the marker detections
// CSV (image,id,x,y) and control points CSV (id,x,y,z).
SyntheticScene WriteSyntheticScene(const SyntheticSceneOptions& options,
                                   const std::filesystem::path& database,
                                   const std::filesystem::path& detections_csv = {},
                                   const std::filesystem::path& control_points_csv = {});

}  // namespace tk::testing
