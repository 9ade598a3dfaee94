// poisson: screened Poisson surface reconstruction of an oriented cloud. docs/poisson.md
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "tk/core/cli.hpp"
#include "tk/core/error.hpp"
#include "tk/core/log.hpp"
#include "tk/geometry/rigid3.hpp"
#include "tk/io/colmap_model.hpp"
#include "tk/io/ply.hpp"
#include "tk/io/point_cloud_io.hpp"
#include "tk/surface/poisson_run.hpp"

namespace {

// Peak resident memory of this process in MB (Linux), or -1.
double PeakRssMb() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("VmHWM:", 0) == 0) {
      std::istringstream s(line.substr(6));
      double kb = 0;
      s >> kb;
      return kb / 1024.0;
    }
  }
  return -1;
}

}  // namespace

int main(int argc, char** argv) {
  return tk::core::RunTool("poisson", [&] {
    tk::core::ToolApp app(
        "poisson",
        "Screened Poisson surface reconstruction of an oriented point cloud: a closed, manifold\n"
        "triangle mesh with the sampling density per vertex, optionally trimmed to the data.\n"
        "  poisson dense.ply -o mesh.ply --depth 9 --trim 500 --report poisson.json");
    tk::surface::PoissonRunOptions options;
    std::string input, output, boundary = "neumann", model;
    auto& cli = app.cli();
    cli.add_option("input", input,
                   "Oriented cloud (PLY with nx ny nz; LAS, PCD, XYZ read too). Without normals "
                   "they are estimated, with a warning");
    cli.add_option("-o,--output", output,
                   "Output mesh PLY (binary little-endian): vertices with `density`, faces");
    cli.add_option("--depth", options.poisson.depth,
                   "Finest octree depth, at most: the bounding cube is split into 2^depth cells per "
                   "axis, or fewer where the samples are too sparse for it (docs/poisson.md)")
        ->capture_default_str();
    cli.add_option("--samples-per-node", options.poisson.samples_per_node,
                   "Normals are splatted at the depth where about this many samples fall in a "
                   "node: raise it for noisy clouds")
        ->capture_default_str();
    cli.add_option("--point-weight", options.poisson.point_weight,
                   "Screening weight alpha: how strongly the surface is pulled through the "
                   "samples (0 = plain Poisson)")
        ->capture_default_str();
    cli.add_option("--solver-tolerance", options.poisson.tolerance,
                   "Conjugate gradients stop at each depth when the residual is this share of "
                   "its start")
        ->capture_default_str();
    cli.add_option("--solver-iterations", options.poisson.max_iterations,
                   "Conjugate-gradient iterations per depth, at most")
        ->capture_default_str();
    cli.add_option("--boundary", boundary, "Boundary condition on the cube: neumann, dirichlet, free")
        ->capture_default_str();
    cli.add_option("--trim", options.trim.min_density,
                   "Remove the faces with a vertex whose density (estimated samples per unit "
                   "area, e.g. per m^2; the report gives the median at the samples) is below "
                   "this; 0 = no trimming")
        ->capture_default_str();
    cli.add_option("--trim-relative", options.trim_relative,
                   "Trim at this share of the median sampling density at the samples, instead "
                   "of an absolute --trim (0.5 cuts a uniformly sampled sheet at the edge of its "
                   "data); 0 = off")
        ->capture_default_str();
    options.trim.min_island_ratio = 0.001;
    cli.add_option("--min-island-ratio", options.trim.min_island_ratio,
                   "With --trim: then remove the parts with less area than this share of the "
                   "largest part")
        ->capture_default_str();
    cli.add_option("--normal-neighbours", options.normal_neighbours,
                   "Neighbours of the PCA normals (cloud without normals only)")
        ->capture_default_str();
    cli.add_option("--crop-box", options.crop_box,
                   "Use only the points inside this box: min x,y,z,max x,y,z (e.g. the face in "
                   "the tunnel frame)")
        ->delimiter(',')
        ->expected(6);
    cli.add_option("--min-images", options.min_images,
                   "Use only the points whose `num_images` field (densify: the images that agree "
                   "on the point) is at least this; 0 = every point")
        ->capture_default_str();
    cli.add_option("--outlier-neighbours", options.outlier_neighbours,
                   "Drop isolated points first: a point whose mean distance to this many "
                   "nearest points is more than --outlier-sigma standard deviations above the "
                   "cloud's mean; 0 = keep every point")
        ->capture_default_str();
    cli.add_option("--outlier-sigma", options.outlier_sigma,
                   "With --outlier-neighbours: the limit in standard deviations")
        ->capture_default_str();
    cli.add_option("--model", model,
                   "COLMAP model folder (cameras/images/points3D, .txt or .bin): estimated "
                   "normals are turned towards the nearest camera centre");
    if (!app.Parse(argc, argv)) return 0;
    if (input.empty()) throw tk::UsageError("no input cloud (see 'poisson --help')");
    if (output.empty() && app.common().report_path.empty()) {
      throw tk::UsageError("nothing to write: give -o and/or --report");
    }
    options.poisson.boundary = tk::surface::BoundaryTypeFromName(boundary);
    std::string why;
    if (!options.Check(&why)) throw tk::UsageError(why);

    const tk::io::PointCloud cloud = tk::io::ReadPointCloud(input);
    app.report().AddInput(input);
    if (!model.empty()) {
      const tk::io::ColmapModel m = tk::io::ReadColmapModel(model);
      for (auto id : m.image_order) {
        options.viewpoints.push_back(tk::geometry::CameraCenterInWorld(m.images.at(id).cam_from_world));
      }
      if (options.viewpoints.empty()) throw tk::Error(model + ": the model has no images");
      app.report().AddInput(model);
    }
    tk::surface::PoissonRun run =
        tk::surface::RunPoisson(cloud, options, input, &app.progress());
    for (const auto& w : run.warnings) {
      tk::core::LogWarning(w);
      app.report().AddWarning(w);
    }
    if (!output.empty()) {
      tk::io::WritePlyMesh(output, run.result.mesh);
      app.report().AddOutput(output);
    }
    auto results = tk::surface::PoissonResultsJson(run, options);
    results["peak_rss_mb"] = PeakRssMb();
    app.report().results() = results;
    app.FinishReport();
    if (run.result.depth < options.poisson.depth) {
      tk::core::LogInfo("depth " + std::to_string(run.result.depth) + " instead of " +
                        std::to_string(options.poisson.depth) +
                        ": the samples are too sparse for a finer one (--samples-per-node)");
    }
    tk::core::LogInfo(std::to_string(run.result.mesh.vertices.size()) + " vertices, " +
                      std::to_string(run.result.mesh.faces.size()) + " faces");
    return 0;
  });
}
