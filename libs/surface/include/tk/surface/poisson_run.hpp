// The `poisson` tool's whole run: normals when the cloud has none, screened Poisson
// reconstruction, the watertight/manifold check, trimming, and the report's numbers.
#pragma once

#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "tk/core/progress.hpp"
#include "tk/io/point_cloud.hpp"
#include "tk/surface/poisson.hpp"

namespace tk::surface {

struct PoissonRunOptions {
  PoissonOptions poisson;
  TrimOptions trim;            // min_density 0 = no trimming
  int normal_neighbours = 12;  // k of the PCA normals (only for a cloud without normals)
  // Statistical outlier removal before the reconstruction (0 = off): a point whose mean distance
  // to its `outlier_neighbours` nearest points exceeds the mean over the cloud by more than
  // `outlier_sigma` standard deviations is dropped. Isolated points both pull spurious surface
  // and widen the bounding cube, so they coarsen every cell.
  // Only the points inside this axis-aligned box (global coordinates: the cloud's origin added)
  // are used, when crop_box has 6 values: min x, y, z, max x, y, z. Empty = all points.
  std::vector<double> crop_box;
  // Only the points whose `num_images` field (densify's count of images that agree on the
  // point) is at least this are used (0 = all; the cloud must have the field otherwise). Points
  // that few images agree on are the least accurate of a photogrammetric cloud; without them
  // the surface they alone carried has no support and density trimming removes it.
  int min_images = 0;
  int outlier_neighbours = 0;
  double outlier_sigma = 3.0;
  // Trimming relative to the median sampling density at the samples (0 = off); when > 0 it sets
  // trim.min_density = trim_relative * that median.
  double trim_relative = 0;
  // Camera centres (world frame, the cloud's frame) to orient estimated normals towards; empty =
  // minimum-spanning-tree propagation.
  std::vector<Eigen::Vector3d> viewpoints;

  bool Check(std::string* why) const;
};

struct PoissonRun {
  PoissonResult result;          // result.mesh is trimmed when trimming was asked for
  MeshCheck before_trim;
  MeshCheck after_trim;
  TrimStats trim;
  std::size_t cropped = 0;  // points outside crop_box
  std::size_t few_images = 0;  // points below min_images
  std::size_t outliers_removed = 0;
  double trim_density = 0;  // the density the mesh was trimmed at (0 = not trimmed)
  bool normals_estimated = false;
  std::string normal_orientation;  // "input", "viewpoints", "mst"
  int mst_parts = 0;
  double seconds_normals = 0, seconds_check = 0;
  std::vector<std::string> warnings;
};

// `source` names the input in errors. The cloud's origin is carried to the mesh.
PoissonRun RunPoisson(const io::PointCloud& cloud, const PoissonRunOptions& options,
                      const std::string& source, core::Progress* progress);

nlohmann::json PoissonResultsJson(const PoissonRun& run, const PoissonRunOptions& options);

}  // namespace tk::surface
