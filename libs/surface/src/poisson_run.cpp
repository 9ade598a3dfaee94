#include "tk/surface/poisson_run.hpp"

#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>

#include "tk/core/error.hpp"
#include "tk/surface/normals.hpp"

namespace tk::surface {

bool PoissonRunOptions::Check(std::string* why) const {
  if (!poisson.Check(why)) return false;
  if (!(trim.min_density >= 0)) {
    if (why) *why = "--trim must be >= 0";
    return false;
  }
  if (!(trim.min_island_ratio >= 0 && trim.min_island_ratio < 1)) {
    if (why) *why = "--min-island-ratio must be in [0, 1)";
    return false;
  }
  if (!crop_box.empty()) {
    bool ok = crop_box.size() == 6;
    for (std::size_t a = 0; ok && a < 3; ++a)
      ok = std::isfinite(crop_box[a]) && std::isfinite(crop_box[a + 3]) && crop_box[a] < crop_box[a + 3];
    if (!ok) {
      if (why) *why = "--crop-box needs 6 finite values: min x,y,z then max x,y,z, each min < max";
      return false;
    }
  }
  if (outlier_neighbours < 0) {
    if (why) *why = "--outlier-neighbours must be >= 0";
    return false;
  }
  if (!(outlier_sigma > 0) || !std::isfinite(outlier_sigma)) {
    if (why) *why = "--outlier-sigma must be > 0";
    return false;
  }
  if (!(trim_relative >= 0) || !std::isfinite(trim_relative)) {
    if (why) *why = "--trim-relative must be >= 0";
    return false;
  }
  if (trim_relative > 0 && trim.min_density > 0) {
    if (why) *why = "give --trim or --trim-relative, not both";
    return false;
  }
  if (min_images < 0) {
    if (why) *why = "--min-images must be >= 0";
    return false;
  }
  if (normal_neighbours < 3) {
    if (why) *why = "--normal-neighbours must be >= 3";
    return false;
  }
  return true;
}

PoissonRun RunPoisson(const io::PointCloud& cloud, const PoissonRunOptions& options,
                      const std::string& source, core::Progress* progress) {
  std::string why;
  if (!options.Check(&why)) throw UsageError(why);
  cloud.Validate(source);
  if (cloud.size() < 4) {
    throw Error(source + ": " + std::to_string(cloud.size()) +
                " points; a surface needs at least 4 (and many more to be meaningful)");
  }
  using Clock = std::chrono::steady_clock;
  PoissonRun run;
  auto t0 = Clock::now();
  std::vector<Eigen::Vector3d> positions = cloud.positions;
  std::vector<Eigen::Vector3f> normals = cloud.normals;
  // Keeps the points i (indices into the current arrays) with keep(i), in order; returns how
  // many were dropped and throws when fewer than 4 are left (`what` says which filter).
  auto filter = [&](auto keep, const std::string& what) {
    std::size_t kept = 0;
    for (std::size_t i = 0; i < positions.size(); ++i) {
      if (!keep(i)) continue;
      positions[kept] = positions[i];
      if (!normals.empty()) normals[kept] = normals[i];
      ++kept;
    }
    const std::size_t dropped = positions.size() - kept;
    positions.resize(kept);
    if (!normals.empty()) normals.resize(kept);
    if (kept < 4) {
      throw Error(source + ": " + std::to_string(kept) + " points " + what +
                  "; a surface needs at least 4");
    }
    return dropped;
  };
  if (options.min_images > 0) {
    const io::ScalarField* images = cloud.FindField("num_images");
    if (!images) {
      throw Error(source + ": --min-images needs a per-point `num_images` field (densify writes one)");
    }
    run.few_images = filter([&](std::size_t i) { return images->values[i] >= options.min_images; },
                            "are seen in at least " + std::to_string(options.min_images) +
                                " images (--min-images)");
  }
  if (!options.crop_box.empty()) {
    const auto& b = options.crop_box;
    run.cropped = filter(
        [&](std::size_t i) {
          const Eigen::Vector3d g = positions[i] + cloud.origin;
          return !(g.x() < b[0] || g.y() < b[1] || g.z() < b[2] || g.x() > b[3] || g.y() > b[4] ||
                   g.z() > b[5]);
        },
        "inside --crop-box");
  }
  if (options.outlier_neighbours > 0) {
    const std::vector<char> outlier =
        StatisticalOutliers(positions, options.outlier_neighbours, options.outlier_sigma);
    run.outliers_removed = filter([&](std::size_t i) { return !outlier[i]; }, "are left by the outlier filter");
  }
  if (normals.empty()) {
    run.normals_estimated = true;
    normals = EstimateNormalsPca(positions, options.normal_neighbours);
    if (!options.viewpoints.empty()) {
      std::vector<Eigen::Vector3d> local;
      for (const auto& c : options.viewpoints) local.push_back(c - cloud.origin);
      OrientTowardsViewpoints(positions, local, &normals);
      run.normal_orientation = "viewpoints";
      run.warnings.push_back(source + " has no normals: estimated by PCA (" +
                             std::to_string(options.normal_neighbours) +
                             " neighbours) and oriented towards the nearest of " +
                             std::to_string(local.size()) + " camera centres");
    } else {
      run.mst_parts = OrientByMst(positions, options.normal_neighbours, &normals);
      run.normal_orientation = "mst";
      run.warnings.push_back(source + " has no normals: estimated by PCA (" +
                             std::to_string(options.normal_neighbours) +
                             " neighbours) and oriented by spanning-tree propagation from the "
                             "highest point (+z); give --model to orient them towards the cameras");
    }
  } else {
    run.normal_orientation = "input";
    std::size_t zero = 0;
    for (const auto& n : normals) zero += !(n.squaredNorm() > 0);
    if (zero == normals.size()) throw Error(source + ": every normal is zero");
    if (zero > 0) {
      run.warnings.push_back(source + ": " + std::to_string(zero) +
                             " points have a zero normal and only constrain the value");
    }
  }
  run.seconds_normals = std::chrono::duration<double>(Clock::now() - t0).count();
  run.result = ReconstructPoisson(positions, normals, options.poisson, progress);
  run.result.mesh.vertices.origin = cloud.origin;
  if (run.result.mesh.faces.empty()) {
    throw Error(source + ": the reconstruction has no surface (are the normals consistent?)");
  }
  t0 = Clock::now();
  run.before_trim = CheckMesh(run.result.mesh);
  if (!run.before_trim.watertight) {
    run.warnings.push_back("the surface meets the bounding cube: " +
                           std::to_string(run.before_trim.boundary_edges) +
                           " boundary edges before trimming");
  }
  TrimOptions trim = options.trim;
  if (options.trim_relative > 0) trim.min_density = options.trim_relative * run.result.sample_density_median;
  run.trim_density = trim.min_density;
  if (trim.min_density > 0) {
    run.trim = TrimMesh(trim, &run.result.mesh);
    if (run.result.mesh.faces.empty()) {
      throw Error(source + ": --trim " + std::to_string(trim.min_density) +
                  " removes every face (vertex densities are written as `density`; lower it)");
    }
  }
  run.after_trim = CheckMesh(run.result.mesh);
  run.seconds_check = std::chrono::duration<double>(Clock::now() - t0).count();
  return run;
}

namespace {
nlohmann::json CheckJson(const MeshCheck& c) {
  return {{"watertight", c.watertight},
          {"manifold", c.manifold},
          {"euler_characteristic", c.euler_characteristic},
          {"components", c.components},
          {"boundary_edges", c.boundary_edges},
          {"nonmanifold_edges", c.nonmanifold_edges}};
}
}  // namespace

nlohmann::json PoissonResultsJson(const PoissonRun& run, const PoissonRunOptions& options) {
  const auto& r = run.result;
  nlohmann::json levels = nlohmann::json::array();
  for (const auto& l : r.levels) {
    levels.push_back({{"depth", l.depth},
                      {"nodes", l.nodes},
                      {"splatted_samples", l.splats},
                      {"iterations", l.iterations},
                      {"initial_residual", l.initial_residual},
                      {"final_residual", l.final_residual}});
  }
  nlohmann::json j;
  j["vertices"] = r.mesh.vertices.size();
  j["faces"] = r.mesh.faces.size();
  j["iso_value"] = r.iso_value;
  j["cube_side"] = r.cube_side;
  j["depth"] = r.depth;
  j["depth_requested"] = options.poisson.depth;
  j["finest_cell"] = r.finest_cell;
  j["kernel_depth"] = r.kernel_depth;
  j["sample_density_median"] = r.sample_density_median;
  j["boundary"] = BoundaryTypeName(options.poisson.boundary);
  j["levels"] = levels;
  j["normals"] = {{"estimated", run.normals_estimated},
                  {"orientation", run.normal_orientation},
                  {"neighbours", options.normal_neighbours},
                  {"mst_parts", run.mst_parts}};
  j["before_trim"] = CheckJson(run.before_trim);
  j["after_trim"] = CheckJson(run.after_trim);
  j["crop"] = {{"box", options.crop_box}, {"removed", run.cropped}};
  j["min_images"] = {{"min", options.min_images}, {"removed", run.few_images}};
  j["outliers"] = {{"neighbours", options.outlier_neighbours},
                   {"sigma", options.outlier_sigma},
                   {"removed", run.outliers_removed}};
  j["trim"] = {{"min_density", run.trim_density},
               {"relative", options.trim_relative},
               {"min_island_ratio", options.trim.min_island_ratio},
               {"faces_removed_density", run.trim.faces_removed_density},
               {"faces_removed_islands", run.trim.faces_removed_islands},
               {"components_kept", run.trim.components_kept}};
  j["seconds"] = {{"normals", run.seconds_normals},
                  {"setup", r.seconds_setup},
                  {"solve", r.seconds_solve},
                  {"extract", r.seconds_extract},
                  {"check_and_trim", run.seconds_check}};
  return j;
}

}  // namespace tk::surface
