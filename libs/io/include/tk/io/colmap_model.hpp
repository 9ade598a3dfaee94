// COLMAP sparse models: a folder with cameras, images and points3D, as text (.txt) or binary
// (.bin), in exactly COLMAP 3.8's layout (src/base/reconstruction.cc, Read/Write*Text/Binary).
//
// - Poses are `cam_from_world` (world to camera): COLMAP's qvec (Hamilton, qw qx qy qz) and tvec.
// - 2D points are pixels in COLMAP's convention (top-left pixel centre at (0.5, 0.5)).
// - Text files are written as COLMAP writes them (header comments with counts and means, doubles
//   as printf "%.17g", single spaces), so a text model written by COLMAP reads and writes back
//   byte-identically. COLMAP keeps its cameras/images/points in hash maps and writes them in that
//   map's order; the reader records the file order in `*_order` and the writers follow it (ids
//   no longer present are skipped, ids not listed follow in ascending order).
// - Binary: little-endian; uint64 counts; camera: uint32 id, int32 model id, uint64 width,
//   height, doubles; image: uint32 id, 4+3 doubles, uint32 camera id, NUL-terminated name, uint64
//   count, (double x, double y, uint64 point3D id) each; point: uint64 id, 3 doubles, 3 uint8,
//   double error, uint64 track length, (uint32 image id, uint32 point2D index) each.
//
// Quaternions: readers keep the stored bits when the norm is 1 within 1e-12 (so round trips are
// exact) and normalise otherwise; writers do the same. A zero or non-finite quaternion is an error.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "tk/geometry/camera.hpp"
#include "tk/geometry/rigid3.hpp"

namespace tk::io {

// COLMAP's kInvalidPoint3DId; "-1" in text files.
inline constexpr std::uint64_t kInvalidPoint3DId = std::numeric_limits<std::uint64_t>::max();

struct ColmapPoint2D {
  Eigen::Vector2d xy = Eigen::Vector2d::Zero();  // pixels, COLMAP convention
  std::uint64_t point3D_id = kInvalidPoint3DId;
  bool HasPoint3D() const { return point3D_id != kInvalidPoint3DId; }
};

struct ColmapImage {
  std::string name;  // relative to the image folder
  std::uint32_t camera_id = 0;
  geometry::Rigid3d cam_from_world;
  std::vector<ColmapPoint2D> points2D;

  std::size_t NumPoints3D() const;  // points2D with a 3D point
};

struct ColmapTrackElement {
  std::uint32_t image_id = 0;
  std::uint32_t point2D_idx = 0;
  bool operator==(const ColmapTrackElement& o) const {
    return image_id == o.image_id && point2D_idx == o.point2D_idx;
  }
};

struct ColmapPoint3D {
  Eigen::Vector3d xyz = Eigen::Vector3d::Zero();  // world frame
  std::array<std::uint8_t, 3> rgb = {0, 0, 0};
  double error = -1.0;  // mean reprojection error in px; COLMAP uses -1 for "not computed"
  std::vector<ColmapTrackElement> track;
};

struct ColmapModel {
  std::map<std::uint32_t, geometry::Camera> cameras;
  std::map<std::uint32_t, ColmapImage> images;
  std::map<std::uint64_t, ColmapPoint3D> points3D;

  // The order of the records in the file that was read (see the header comment). Leave empty to
  // write in ascending id order.
  std::vector<std::uint32_t> camera_order;
  std::vector<std::uint32_t> image_order;
  std::vector<std::uint64_t> point3D_order;

  // Number of points2D with a 3D point over all images (COLMAP's ComputeNumObservations).
  std::size_t NumObservations() const;
  double MeanTrackLength() const;            // NumObservations / #points3D, 0 when empty
  double MeanObservationsPerImage() const;   // NumObservations / #images, 0 when empty

  // Throws tk::Error naming `source`: an invalid camera, an image whose camera is missing, a
  // non-finite or zero quaternion, NaN/infinite coordinates, a 2D point referring to a missing 3D
  // point, a track element referring to a missing image or point2D index, or a track and the
  // images' point3D ids that disagree.
  void Validate(const std::string& source) const;
};

enum class ColmapFormat { kText, kBinary };

// kBinary when cameras.bin, images.bin and points3D.bin exist (COLMAP's preference), else kText
// when the three .txt exist; tk::Error naming the folder and the missing files otherwise.
ColmapFormat DetectColmapFormat(const std::filesystem::path& dir);

// Reads and validates a model folder (format auto-detected, or as given). Errors name the file
// (and line for text, byte offset for binary): missing files, malformed lines, unknown camera
// models, wrong parameter counts, truncated binaries, counts larger than the file can hold
// (checked before any allocation), duplicate ids, trailing bytes, and everything Validate checks.
ColmapModel ReadColmapModel(const std::filesystem::path& dir);
ColmapModel ReadColmapModel(const std::filesystem::path& dir, ColmapFormat format);

// Validates, then writes the three files into a temporary sibling folder renamed into place
// (tk::core::AtomicDirectory). The other format's three files, if the folder has them, are
// removed, so that a later read does not pick up a stale model. The text writer refuses image
// names with whitespace (COLMAP 3.8's text reader splits at spaces; binary can hold them).
void WriteColmapModel(const std::filesystem::path& dir, const ColmapModel& model,
                      ColmapFormat format);

}  // namespace tk::io
