// `synth chessboard`: calibration board views with exact intrinsics (docs/synth.md).
#include <memory>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "tk/core/log.hpp"
#include "tk/synth/chessboard.hpp"

namespace tk::tools::synth {

void AddChessboardCommand(tk::core::ToolApp& app, SceneRunner* run) {
  CLI::App* sub = app.cli().add_subcommand(
      "chessboard", "Views of a chessboard or ChArUco board through a camera with known "
                    "intrinsics and distortion (truth: camera.yml, poses.json)");
  auto options = std::make_shared<tk::synth::ChessboardOptions>();
  auto output = std::make_shared<std::string>();
  auto board = std::make_shared<std::string>("chessboard");
  sub->add_option("-o,--output", *output, "Output directory (replaced)")->required();
  sub->add_option("--board", *board, "Board type")->check(CLI::IsMember({"chessboard", "charuco"}));
  sub->add_option("--cols", options->cols, "Inner corners per row");
  sub->add_option("--rows", options->rows, "Inner corners per column");
  sub->add_option("--square-m", options->square_m, "Square side [m]");
  sub->add_option("--marker-ratio", options->marker_ratio, "ChArUco marker side / square side");
  sub->add_option("--dictionary", options->dictionary, "ChArUco dictionary (cv::aruco name)");
  sub->add_option("--views", options->views, "Number of views");
  sub->add_option("--width-px", options->width_px, "Image width [px]");
  sub->add_option("--height-px", options->height_px, "Image height [px]");
  sub->add_option("--fx-px", options->fx_px, "Focal length x [px]");
  sub->add_option("--fy-px", options->fy_px, "Focal length y [px]");
  sub->add_option("--cx-px", options->cx_px,
                  "Principal point x [px], COLMAP convention (top-left pixel centre 0.5); <0 = "
                  "image centre");
  sub->add_option("--cy-px", options->cy_px, "Principal point y [px]; <0 = image centre");
  sub->add_option("--k1", options->k1, "Radial distortion k1");
  sub->add_option("--k2", options->k2, "Radial distortion k2");
  sub->add_option("--p1", options->p1, "Tangential distortion p1");
  sub->add_option("--p2", options->p2, "Tangential distortion p2");
  sub->add_option("--k3", options->k3, "Radial distortion k3");
  sub->add_option("--fill", options->fill, "Board width / image width in a frontal view");
  sub->add_option("--max-tilt-deg", options->max_tilt_deg, "Largest board tilt [deg]");
  sub->add_option("--blur-px", options->blur_px, "Gaussian blur sigma [px] (0 = none)");
  sub->add_option("--noise-dn", options->noise_dn, "Sensor noise sigma [grey levels]");
  sub->add_option("--light-gradient", options->light_gradient,
                  "Largest relative brightness change across the image");
  sub->callback([&app, run, options, output, board] {
    *run = [&app, options, output, board] {
      options->board = *board == "charuco" ? tk::synth::BoardType::kCharuco
                                           : tk::synth::BoardType::kChessboard;
      options->seed = app.common().seed;
      const tk::synth::ChessboardSummary summary =
          tk::synth::RunChessboard(*options, *output, app.progress());
      app.report().AddOutput(*output);
      app.report().results()["views"] = summary.views;
      app.report().results()["square_px_median"] = summary.square_px_median;
      tk::core::LogInfo("wrote " + std::to_string(summary.views) + " views to " + *output);
      return 0;
    };
  });
}

}  // namespace tk::tools::synth
