// Preprocessing of a tunnel cloud ([tunnel-pointnet] §2.3.1): wall points by label, crop, statistical
// outlier removal, voxel down-sampling, and a shift to a local origin at the centroid so large
// (UTM) coordinates stay exact: a point's global coordinate is `origin + point`.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "tk/core/progress.hpp"
#include "tk/io/point_cloud.hpp"

namespace tk::tunnel {

struct PreprocessOptions {
  std::string label_field = "label";  // keep only points whose field equals wall_label ...
  int wall_label = 0;                 // ... when the field exists (else every point is kept)
  bool use_labels = true;             // false: ignore the field
  int sor_k = 16;                     // statistical outlier removal neighbours (0 = off)
  double sor_std_ratio = 2.0;         // drop points whose mean k-NN distance > mean + ratio * std
  double voxel_m = 0.05;              // down-sampling size (0 = off)
  // kSpacing (default): minimum-distance subsampling, no two kept points closer than voxel_m;
  // isotropic. kVoxel: the paper's voxel-grid centroids, whose density along a thin wall depends
  // on how the wall crosses the grid (measured: 2-4 cm bias of a 2.5 m ring's geometric median).
  enum class Downsample { kSpacing, kVoxel } downsample = Downsample::kSpacing;
  // The points of each section slab are subsampled at this size (0 = not subsampled: the slab
  // keeps one point per cell of voxel_m / 2, which the streamed pass 2 collects). Every point
  // counts against the range noise in the over-/under-break areas (docs/profiles.md).
  double section_voxel_m = 0.0;
  // Crop box in global coordinates (both or neither).
  std::optional<Eigen::Vector3d> crop_min, crop_max;

  bool Check(std::string* why) const;
};

struct PreparedCloud {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // global coordinate of local (0, 0, 0)
  std::vector<Eigen::Vector3d> points;               // local, metres
  std::size_t input_points = 0;
  std::size_t after_labels = 0;
  std::size_t after_crop = 0;
  std::size_t after_sor = 0;
  std::size_t after_voxel = 0;
  bool labels_used = false;
};

// `origin` (optional) forces the local origin (used for a second epoch so both share one frame);
// otherwise the centroid of the kept points. Throws tk::Error naming `source` when the cloud is
// empty, has NaN coordinates, or nothing is left after filtering.
PreparedCloud Preprocess(const io::PointCloud& cloud, const PreprocessOptions& options,
                         const std::string& source,
                         const std::optional<Eigen::Vector3d>& origin = std::nullopt,
                         core::Progress& progress = core::NullProgress());

// Voxel grid down-sampling: the centroid of the points in each occupied voxel, in voxel-key order
// (deterministic).
std::vector<Eigen::Vector3d> VoxelDownsample(const std::vector<Eigen::Vector3d>& points,
                                             double voxel_m);

// Minimum-distance subsampling: points in a fixed pseudo-random order, kept when no kept point lies within
// `spacing_m` (deterministic).
std::vector<Eigen::Vector3d> SpacingDownsample(const std::vector<Eigen::Vector3d>& points,
                                               double spacing_m);

// Statistical outlier removal: keep[i] is false for the removed points.
std::vector<bool> StatisticalOutliers(const std::vector<Eigen::Vector3d>& points, int k,
                                      double std_ratio);

}  // namespace tk::tunnel
