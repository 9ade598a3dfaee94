// COLMAP's SQLite database (features and matches), with COLMAP 3.8's exact schema
// (src/base/database.cc: cameras, images, keypoints, descriptors, matches, two_view_geometries),
// so that COLMAP maps our matches and we read COLMAP's.
//
// - Image pairs: pair_id = id1 * 2147483647 + id2 with id1 < id2. Writers swap a pair given as
//   (larger, smaller) and its data with it (match columns, F/E transposed, H inverted, the
//   relative pose inverted), as COLMAP does; readers swap back for the order asked for.
// - keypoints: float32 rows x 6 (x, y, a11, a12, a21, a22), pixels in COLMAP's convention (the
//   top-left pixel centre is (0.5, 0.5)); rows x 2 (x, y) and rows x 4 (x, y, scale,
//   orientation) are read too. descriptors: uint8 rows x 128 (SIFT). matches and inlier matches:
//   uint32 rows x 2 (point2D index in image 1, in image 2).
// - two_view_geometries: config (the enum below), F, E, H as row-major 3x3 float64 blobs, qvec
//   (w, x, y, z) and tvec float64 of cam2_from_cam1; all five are empty blobs when there are no
//   inlier matches (what COLMAP writes).
// - cameras: model id, width, height, params (float64), prior_focal_length (0/1).
//
// Every malformed row (blob size not rows x cols x element size, unsupported camera model,
// wrong column count, NaN keypoints) is a tk::Error naming the file, the table and the id. The
// SQLite library stays inside colmap_database.cpp.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "tk/geometry/camera.hpp"
#include "tk/geometry/rigid3.hpp"

namespace tk::io {

using ColmapPairId = std::uint64_t;
inline constexpr std::uint64_t kColmapMaxNumImages = 2147483647;  // image ids are below this

// Throws tk::Error when an id is >= kColmapMaxNumImages or the ids are equal.
ColmapPairId ColmapPairIdFromImageIds(std::uint32_t image_id1, std::uint32_t image_id2);
// (smaller id, larger id).
std::pair<std::uint32_t, std::uint32_t> ColmapImageIdsFromPairId(ColmapPairId pair_id);

struct ColmapKeypoint {
  float x = 0, y = 0;                           // pixels, COLMAP convention
  float a11 = 1, a12 = 0, a21 = 0, a22 = 1;     // affine shape (scale * rotation for SIFT)

  // COLMAP's FeatureKeypoint(x, y, scale, orientation): a = scale * [cos -sin; sin cos].
  static ColmapKeypoint FromScaleOrientation(float x, float y, float scale,
                                             float orientation_rad);
  float ComputeScale() const;        // mean of the column norms, as COLMAP
  float ComputeOrientation() const;  // atan2(a21, a11), radians
};

using ColmapDescriptors =
    Eigen::Matrix<std::uint8_t, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

struct ColmapMatch {
  std::uint32_t point2D_idx1 = 0;
  std::uint32_t point2D_idx2 = 0;
  bool operator==(const ColmapMatch& o) const {
    return point2D_idx1 == o.point2D_idx1 && point2D_idx2 == o.point2D_idx2;
  }
};

// COLMAP's TwoViewGeometry::ConfigurationType.
enum class ColmapTwoViewConfig : int {
  kUndefined = 0,
  kDegenerate = 1,
  kCalibrated = 2,
  kUncalibrated = 3,
  kPlanar = 4,
  kPanoramic = 5,
  kPlanarOrPanoramic = 6,
  kWatermark = 7,
  kMultiple = 8,
};

struct ColmapTwoViewGeometry {
  ColmapTwoViewConfig config = ColmapTwoViewConfig::kUndefined;
  std::vector<ColmapMatch> inlier_matches;
  Eigen::Matrix3d F = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d E = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  geometry::Rigid3d cam2_from_cam1;

  // The geometry of the swapped pair (image 2, image 1): F and E transposed, H inverted, the pose
  // inverted, the match columns swapped (COLMAP's TwoViewGeometry::Invert).
  ColmapTwoViewGeometry Inverted() const;
};

struct ColmapDatabaseCamera {
  std::uint32_t camera_id = 0;
  geometry::Camera camera;
  bool prior_focal_length = false;  // the focal length came from EXIF or the user
};

struct ColmapDatabaseImage {
  std::uint32_t image_id = 0;
  std::string name;
  std::uint32_t camera_id = 0;
  // COLMAP 3.8's prior_qw..prior_qz and prior_tx..prior_tz columns (NULL when unset).
  std::optional<Eigen::Vector4d> prior_qvec;
  std::optional<Eigen::Vector3d> prior_tvec;
};

enum class ColmapDatabaseMode {
  kReadOnly,   // the file must exist and hold COLMAP's tables
  kReadWrite,  // the same, writable
  kCreate,     // the file must not exist; creates COLMAP's schema
};

class ColmapDatabase {
 public:
  // Throws tk::Error naming the file: missing (or existing, for kCreate), not an SQLite
  // database, lacking one of COLMAP's tables or columns.
  ColmapDatabase(const std::filesystem::path& path, ColmapDatabaseMode mode);
  ~ColmapDatabase();
  ColmapDatabase(ColmapDatabase&&) noexcept;
  ColmapDatabase& operator=(ColmapDatabase&&) noexcept;
  ColmapDatabase(const ColmapDatabase&) = delete;
  ColmapDatabase& operator=(const ColmapDatabase&) = delete;

  const std::filesystem::path& path() const;

  // Groups writes into one transaction (much faster for many rows; all or nothing). Commit
  // ends it; a database closed or destroyed inside one rolls it back.
  void BeginTransaction();
  void Commit();

  // Returns the id (the given one, or the next free one). Errors: camera invalid, id taken.
  std::uint32_t AddCamera(const geometry::Camera& camera, bool prior_focal_length = false,
                          std::optional<std::uint32_t> camera_id = std::nullopt);
  // Errors: name taken, camera missing, id taken or >= kColmapMaxNumImages.
  std::uint32_t AddImage(const ColmapDatabaseImage& image, bool use_image_id = false);

  // Replace any earlier rows of the same image or pair.
  void WriteKeypoints(std::uint32_t image_id, const std::vector<ColmapKeypoint>& keypoints);
  void WriteDescriptors(std::uint32_t image_id, const ColmapDescriptors& descriptors);
  void WriteMatches(std::uint32_t image_id1, std::uint32_t image_id2,
                    const std::vector<ColmapMatch>& matches);
  void WriteTwoViewGeometry(std::uint32_t image_id1, std::uint32_t image_id2,
                            const ColmapTwoViewGeometry& geometry);

  std::vector<ColmapDatabaseCamera> ReadCameras() const;  // ascending id
  std::vector<ColmapDatabaseImage> ReadImages() const;    // ascending id
  std::optional<ColmapDatabaseImage> FindImage(const std::string& name) const;
  // Empty when the image has no row.
  std::vector<ColmapKeypoint> ReadKeypoints(std::uint32_t image_id) const;
  ColmapDescriptors ReadDescriptors(std::uint32_t image_id) const;
  // In the order asked for (columns swapped back when image_id1 > image_id2).
  std::vector<ColmapMatch> ReadMatches(std::uint32_t image_id1, std::uint32_t image_id2) const;
  std::optional<ColmapTwoViewGeometry> ReadTwoViewGeometry(std::uint32_t image_id1,
                                                           std::uint32_t image_id2) const;
  // Every pair, as stored (smaller id first), ascending pair id.
  std::vector<std::pair<ColmapPairId, std::vector<ColmapMatch>>> ReadAllMatches() const;
  std::vector<std::pair<ColmapPairId, ColmapTwoViewGeometry>> ReadAllTwoViewGeometries() const;

  std::size_t NumCameras() const;
  std::size_t NumImages() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tk::io
