// sfm: incremental structure from motion with bundle adjustment ([face-blasting] §2.5(1)). docs/sfm.md
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "tk/core/atomic_file.hpp"
#include "tk/core/cli.hpp"
#include "tk/core/error.hpp"
#include "tk/core/log.hpp"
#include "tk/core/parallel.hpp"
#include "tk/io/aruco_dictionary.hpp"
#include "tk/io/colmap_database.hpp"
#include "tk/io/colmap_model.hpp"
#include "tk/photo/marker_detect.hpp"
#include "tk/sfm/sfm_run.hpp"

namespace {

// --detect-markers: the printed targets of `dictionary` in the database's images under
// `image_path` (the detections sfm then uses and writes out).
std::vector<tk::photo::MarkerDetection> DetectMarkers(const std::string& database,
                                                      const std::string& image_path,
                                                      const std::string& dictionary_name) {
  const auto dictionary = tk::io::FindArucoDictionary(dictionary_name);
  if (!dictionary) {
    throw tk::UsageError("--detect-markers '" + dictionary_name +
                         "': not a cv::aruco predefined dictionary (one of " +
                         tk::io::ArucoDictionaryNames() + ")");
  }
  if (image_path.empty()) {
    throw tk::UsageError("--detect-markers needs --image-path (the folder of the images)");
  }
  std::vector<std::string> names;
  for (const auto& image :
       tk::io::ColmapDatabase(database, tk::io::ColmapDatabaseMode::kReadOnly).ReadImages()) {
    names.push_back(image.name);
  }
  return tk::photo::DetectArucoMarkersInImages(image_path, names, *dictionary);
}

// The report's account of the detections: how many, in how many images, per marker id.
nlohmann::json DetectionCounts(const std::string& dictionary, std::size_t images,
                               const std::vector<tk::photo::MarkerDetection>& detections) {
  std::map<std::string, int> per_marker;
  std::set<std::string> with_markers;
  for (const auto& d : detections) {
    ++per_marker[std::to_string(d.id)];
    with_markers.insert(d.image);
  }
  return {{"dictionary", dictionary},
          {"images_searched", images},
          {"images_with_markers", with_markers.size()},
          {"detections", detections.size()},
          {"per_marker", per_marker}};
}

}  // namespace

int main(int argc, char** argv) {
  return tk::core::RunTool("sfm", [&] {
    tk::core::ToolApp app(
        "sfm",
        "Incremental structure from motion on a COLMAP match database (written by `match`):\n"
        "initial pair by the essential matrix, PnP registration, triangulation, Ceres bundle\n"
        "adjustment ([face-blasting] §2.5(1)). Writes a COLMAP model folder, a sparse PLY and a plan view.\n"
        "  sfm matches.db --camera camera.yml -o sparse --ply sparse.ply --report sfm.json\n"
        "  sfm matches.db --camera camera.yml -o sparse --detections markers.csv --scale-bar 1,2,2.0\n"
        "  sfm matches.db -o sparse --image-path images --detect-markers DICT_4X4_50 \\\n"
        "      --control-points cp.csv");
    tk::sfm::SfmOptions options;
    auto& mapper = options.mapper;
    bool two_view_tracks = false;
    std::string database, output, format = "binary", ply, png, solver = "auto", camera, images,
                detections, detect_markers, control, init_pair;
    // The losses' defaults are the library's.
    std::string loss = tk::sfm::RobustLossName(mapper.ba.loss),
                global_loss = tk::sfm::RobustLossName(mapper.global_ba_loss);
    std::vector<std::string> scale_bars;
    auto& cli = app.cli();
    cli.add_option("database", database, "COLMAP database with verified matches")->required();
    cli.add_option("-o,--output", output, "Output COLMAP model folder (cameras, images, points3D)");
    cli.add_option("--format", format, "Model folder format: binary or text")->capture_default_str();
    cli.add_option("--ply", ply, "Sparse cloud PLY (colour, track_length, error [px])");
    cli.add_option("--png", png, "Plan view of cameras and points (PNG)");
    cli.add_option("--camera", camera, "Intrinsics YAML from `calibrate`, shared by every image");
    cli.add_option("--focal-px", options.focal_px,
                   "Focal length fallback [px] for the database's cameras (EXIF-like)");
    cli.add_option("--image-path", images, "Folder of the images (point colours)");
    cli.add_option("--refine-intrinsics", options.refine_intrinsics,
                   "Refine focal length and distortion in global bundle adjustment")
        ->capture_default_str();
    cli.add_option("--full-camera", options.try_full_camera_model,
                   "With intrinsics refined (--refine-intrinsics, or a database without a focal "
                   "length): after the last adjustment also try a SIMPLE_RADIAL / RADIAL camera as "
                   "OPENCV (principal point, fx, fy, k1, k2, p1, p2 refined), kept when its focal "
                   "length is determined within 0.2 % (convergent views); the report's "
                   "full_camera_model says what happened")
        ->capture_default_str();
    cli.add_option("--radial-camera", options.try_radial_camera_model,
                   "With intrinsics refined, then: try a SIMPLE_RADIAL camera as RADIAL (k2 added), "
                   "kept when k2 lowers the squared reprojection error beyond chance (chi-square, "
                   "p = 1e-6); the report's radial_camera_model says what happened")
        ->capture_default_str();
    cli.add_option("--detections", detections, "Marker detections CSV: image,id,x,y [px, COLMAP]");
    cli.add_option("--detect-markers", detect_markers,
                   "Detect printed ArUco markers of this dictionary (e.g. DICT_4X4_50) in the "
                   "--image-path images instead of --detections; centre = the diagonals' "
                   "intersection of the sub-pixel corners; written to OUT/marker_detections.csv");
    cli.add_option("--scale-bar", scale_bars, "a,b,length: marker ids and distance [m] (repeatable)");
    cli.add_option("--control-points", control, "Control points CSV: id,x,y,z [m, tunnel frame]");
    bool no_split = false;
    cli.add_flag("--no-split", no_split,
                 "Build one model only (images it cannot register are listed, not modelled)");
    cli.add_option("--init-pair", init_pair, "Initial pair: two image names, comma-separated");
    cli.add_option("--min-num-matches", mapper.min_num_matches, "Pairs with fewer verified matches are ignored")
        ->capture_default_str();
    cli.add_option("--init-min-inliers", mapper.init_min_num_inliers, "Initial pair: essential inliers")
        ->capture_default_str();
    cli.add_option("--init-min-angle", mapper.init_min_tri_angle_deg,
                   "Initial pair: median triangulation angle [deg]")
        ->capture_default_str();
    cli.add_option("--init-max-h-ratio", mapper.init_max_homography_ratio,
                   "Initial pair: homography / essential inlier ratio at most")
        ->capture_default_str();
    cli.add_option("--essential-max-error", mapper.essential_max_error_px,
                   "Initial pair: essential RANSAC threshold [px]")
        ->capture_default_str();
    cli.add_option("--pnp-max-error", mapper.abs_pose_max_error_px, "PnP RANSAC threshold [px]")
        ->capture_default_str();
    cli.add_option("--pnp-min-inliers", mapper.abs_pose_min_num_inliers, "PnP: minimum inliers")
        ->capture_default_str();
    cli.add_option("--pnp-min-inlier-ratio", mapper.abs_pose_min_inlier_ratio, "PnP: minimum inlier ratio")
        ->capture_default_str();
    cli.add_option("--max-reproj-error", mapper.max_reproj_error_px,
                   "Observations further from their point are outliers [px]")
        ->capture_default_str();
    cli.add_option("--min-tri-angle", mapper.min_tri_angle_deg,
                   "Points seen under a smaller angle are dropped [deg]")
        ->capture_default_str();
    cli.add_flag("--two-view-tracks,!--ignore-two-view-tracks", two_view_tracks,
                 "Also triangulate tracks that only two images share (by default only those of the "
                 "initial pair are, as COLMAP does)");
    cli.add_option("--local-ba-images", mapper.local_ba_num_images, "Images in local bundle adjustment")
        ->capture_default_str();
    cli.add_option("--global-ba-ratio", mapper.global_ba_images_ratio,
                   "Global bundle adjustment when the model grew by this factor")
        ->capture_default_str();
    cli.add_option("--ba-loss", loss,
                   "Loss of the local adjustments, which see each new image's observations before "
                   "they are filtered: trivial, huber, cauchy")
        ->capture_default_str();
    cli.add_option("--global-ba-loss", global_loss,
                   "Loss of the global adjustments, which follow the filtering (least squares: "
                   "trivial; or huber, cauchy)")
        ->capture_default_str();
    cli.add_option("--ba-loss-scale", mapper.ba.loss_scale_px, "Robust loss scale [px]")
        ->capture_default_str();
    cli.add_option("--ba-solver", solver, "auto, dense_schur, sparse_schur, iterative_schur")
        ->capture_default_str();
    cli.add_option("--ba-max-iterations", mapper.global_ba_max_iterations,
                   "Global bundle adjustment iterations")
        ->capture_default_str();
    cli.add_option("--ba-growth-tolerance", mapper.growth_ba_function_tolerance,
                   "The adjustments while the model grows stop when an iteration changes the cost "
                   "by less than this fraction")
        ->capture_default_str();
    cli.add_option("--ba-final-tolerance", mapper.final_ba_function_tolerance,
                   "The global adjustments after the last registration stop when an iteration "
                   "changes the cost by less than this fraction")
        ->capture_default_str();
    if (!app.Parse(argc, argv)) return 0;
    mapper.ignore_two_view_tracks = !two_view_tracks;

    if (output.empty() && ply.empty() && png.empty() && app.common().report_path.empty()) {
      throw tk::UsageError("nothing to write: give -o, --ply, --png or --report");
    }
    if (format != "binary" && format != "text") throw tk::UsageError("--format must be binary or text");
    options.database = database;
    options.split_models = !no_split;
    options.camera_yaml = camera;
    options.image_path = images;
    options.detections_csv = detections;
    options.control_points_csv = control;
    for (const auto& s : scale_bars) options.scale_bars.push_back(tk::sfm::ParseScaleBar(s));
    if (!init_pair.empty()) {
      const auto comma = init_pair.find(',');
      if (comma == std::string::npos || comma == 0 || comma + 1 == init_pair.size()) {
        throw tk::UsageError("--init-pair: expected two image names separated by a comma");
      }
      mapper.init_pair = std::make_pair(init_pair.substr(0, comma), init_pair.substr(comma + 1));
    }
    mapper.ba.loss = tk::sfm::RobustLossFromName(loss);
    mapper.global_ba_loss = tk::sfm::RobustLossFromName(global_loss);
    mapper.ba.linear_solver = tk::sfm::BaLinearSolverFromName(solver);
    mapper.ba.threads = tk::core::ThreadCount();
    mapper.seed = app.common().seed;
    options.use_marker_observations = !detect_markers.empty();
    options.detections_source = "--detect-markers " + detect_markers;
    std::string why;
    if (!options.Check(&why)) throw tk::UsageError(why);
    std::vector<tk::photo::MarkerDetection> detected;
    if (options.use_marker_observations) {
      detected = DetectMarkers(database, images, detect_markers);
      for (const auto& d : detected) {
        options.marker_observations.push_back({d.image, std::to_string(d.id), d.centre});
      }
    }

    app.report().AddInput(database);
    if (!camera.empty()) app.report().AddInput(camera);
    if (!detections.empty()) app.report().AddInput(detections);
    if (!control.empty()) app.report().AddInput(control);
    const tk::sfm::SfmRun run = tk::sfm::RunSfm(options, app.progress());
    for (const auto& w : run.warnings) {
      tk::core::LogWarning(w);
      app.report().AddWarning(w);
    }
    if (!output.empty()) {
      // The first model in OUT itself; further models (a split) in OUT/1, OUT/2, ...
      const auto model_format =
          format == "text" ? tk::io::ColmapFormat::kText : tk::io::ColmapFormat::kBinary;
      tk::core::AtomicDirectory out(output);
      tk::io::WriteColmapModel(out.path(), tk::sfm::ToColmapModel(run.reconstruction),
                               model_format);
      if (options.use_marker_observations) {
        tk::photo::WriteMarkerDetectionsCsv(out.path() / "marker_detections.csv", detected);
      }
      for (std::size_t m = 0; m < run.other_models.size(); ++m) {
        tk::io::WriteColmapModel(out.path() / std::to_string(m + 1),
                                 tk::sfm::ToColmapModel(run.other_models[m].reconstruction),
                                 model_format);
      }
      // Split models of an earlier run in OUT would be stale (or block the rename): remove them.
      for (int m = 1; std::filesystem::is_directory(std::filesystem::path(output) / std::to_string(m)); ++m) {
        std::filesystem::remove_all(std::filesystem::path(output) / std::to_string(m));
      }
      out.Commit();
      app.report().AddOutput(output);
    }
    if (!ply.empty()) {
      tk::sfm::WriteSparsePly(ply, run);
      app.report().AddOutput(ply);
    }
    if (!png.empty()) {
      tk::sfm::WriteSfmTopViewPng(png, run);
      app.report().AddOutput(png);
    }
    app.report().results() = tk::sfm::SfmResultsJson(run);
    if (options.use_marker_observations) {
      auto counts = DetectionCounts(detect_markers, run.reconstruction.images.size(), detected);
      if (!output.empty()) {
        counts["csv"] = (std::filesystem::path(output) / "marker_detections.csv").string();
      }
      app.report().results()["marker_detections"] = counts;
    }
    for (const auto& [name, s] : run.stage_seconds) app.report().AddStage(name, s);
    app.FinishReport();
    char line[256];
    std::snprintf(line, sizeof line, "registered %zu of %zu images, %zu points, mean reprojection error %.3f px",
                  run.reconstruction.NumRegistered(), run.reconstruction.images.size(),
                  run.reconstruction.NumPoints(), run.MeanReprojectionErrorPx());
    tk::core::LogInfo(line);
    return 0;
  });
}
