// calibrate: Zhang camera calibration from chessboard / ChArUco views ([face-blasting] §2.2.1) and
// undistortion with the result. docs/calibrate.md
#include <nlohmann/json.hpp>

#include "tk/core/cli.hpp"
#include "tk/core/error.hpp"
#include "tk/core/log.hpp"
#include "tk/io/camera_yaml.hpp"
#include "tk/photo/calibrate.hpp"

int main(int argc, char** argv) {
  return tk::core::RunTool("calibrate", [&] {
    tk::core::ToolApp app(
        "calibrate",
        "Zhang camera calibration from views of a chessboard or ChArUco board ([face-blasting] §2.2.1,\n"
        "Appendix A Figures A1-A2): corners with sub-pixel refinement (window per corner from the\n"
        "local square size in px), views without a board rejected and listed,\n"
        "cv::calibrateCamera, then a camera file with the keys of OpenCV's calibration sample\n"
        "(OpenCV pixel convention).\n"
        "  calibrate boards/ -o camera.yml --cols 9 --rows 6 --square-m 0.03 --report calib.json\n"
        "  calibrate --undistort camera.yml photos/ -o undistorted/");
    tk::photo::CalibrateOptions o;
    std::vector<std::string> inputs;
    std::string output, board = "chessboard", undistort, errors_png, poses_png;
    auto& cli = app.cli();
    cli.add_option("images", inputs, "Board images, or folders of them (sorted by name)");
    cli.add_option("-o,--output", output,
                   "Camera file to write (.yml/.yaml/.json/.xml); with --undistort: the output "
                   "folder (same names; camera.yml with zero distortion beside them)");
    cli.add_option("--undistort", undistort,
                   "Undistort the images with this camera file instead of calibrating");
    cli.add_option("--board", board, "Board type")
        ->check(CLI::IsMember({"chessboard", "charuco"}))
        ->capture_default_str();
    cli.add_option("--cols", o.cols, "Inner corners per row (ChArUco: squares - 1)")
        ->capture_default_str();
    cli.add_option("--rows", o.rows, "Inner corners per column")->capture_default_str();
    cli.add_option("--square-m", o.square_m, "Square side [m] (sets the unit of the extrinsics)")
        ->capture_default_str();
    cli.add_option("--marker-ratio", o.marker_ratio, "ChArUco: marker side / square side")
        ->capture_default_str();
    cli.add_option("--dictionary", o.dictionary, "ChArUco: cv::aruco dictionary name")
        ->capture_default_str();
    cli.add_option("--subpix-window-fraction", o.subpix_window_fraction,
                   "cornerSubPix half-window as a fraction of the local square side in px (the "
                   "shortest grid edge at each corner; clamped to 2..15 px)")
        ->capture_default_str();
    cli.add_option("--subpix-window-px", o.subpix_window_px,
                   "Fixed cornerSubPix half-window [px] (0 = from the square size)")
        ->capture_default_str();
    cli.add_option("--min-views", o.min_views, "Fewer views with a board found: error")
        ->capture_default_str();
    cli.add_option("--min-corners-charuco", o.min_corners_charuco,
                   "ChArUco: fewer interpolated corners and the view is rejected")
        ->capture_default_str();
    cli.add_flag("--fix-aspect-ratio", o.fix_aspect_ratio, "Keep fx / fy = 1 (CALIB_FIX_ASPECT_RATIO)");
    cli.add_flag("--zero-tangent", o.zero_tangent, "p1 = p2 = 0 (CALIB_ZERO_TANGENT_DIST)");
    cli.add_flag("--k3", o.use_k3, "Estimate k3 too (default: k3 = 0, CALIB_FIX_K3; COLMAP's "
                                   "OPENCV model has no k3)");
    cli.add_flag("--fix-principal-point", o.fix_principal_point,
                 "Principal point at the image centre (CALIB_FIX_PRINCIPAL_POINT)");
    cli.add_option("--histogram-bins", o.histogram_bins,
                   "Bins of the per-corner error histogram in the report")
        ->capture_default_str();
    cli.add_option("--errors-png", errors_png,
                   "Write the per-view reprojection error bars (Figure A1) as PNG");
    cli.add_option("--poses-png", poses_png,
                   "Write the board poses relative to the camera (Figure A2) as PNG");
    if (!app.Parse(argc, argv)) return 0;
    if (inputs.empty()) throw tk::UsageError("no input images (see 'calibrate --help')");
    if (output.empty()) throw tk::UsageError("-o is required");
    o.board = board == "charuco" ? tk::photo::CalibrationBoard::kCharuco
                                 : tk::photo::CalibrationBoard::kChessboard;
    std::string why;
    if (!o.Check(&why)) throw tk::UsageError(why);
    const auto images = tk::photo::ExpandImageInputs(inputs);
    for (const auto& im : images) app.report().AddInput(im.path);

    if (!undistort.empty()) {
      const auto camera = tk::io::ReadCameraYaml(undistort);
      app.report().AddInput(undistort);
      tk::photo::UndistortImages(camera, images, output, app.progress());
      app.report().AddOutput(output);
      app.report().results()["undistorted"] = images.size();
      app.FinishReport();
      tk::core::LogInfo("undistorted " + std::to_string(images.size()) + " image(s) into " +
                        output);
      return 0;
    }

    const auto result = tk::photo::RunCalibrate(o, images, app.progress());
    for (const auto& v : result.views) {
      if (!v.used) {
        const std::string w = "rejected '" + v.name + "': " + v.reason;
        tk::core::LogWarning(w);
        app.report().AddWarning(w);
      }
    }
    tk::io::WriteCameraYaml(output, result.intrinsics);
    app.report().AddOutput(output);
    app.report().results() = nlohmann::json::parse(tk::photo::CalibrationResultsJsonText(result));
    if (!errors_png.empty()) {
      tk::photo::WriteReprojectionErrorPng(errors_png, result, o);
      app.report().AddOutput(errors_png);
    }
    if (!poses_png.empty()) {
      tk::photo::WriteBoardPosesPng(poses_png, result, o);
      app.report().AddOutput(poses_png);
    }
    app.FinishReport();
    const auto& K = result.intrinsics.camera_matrix;
    char line[200];
    std::snprintf(line, sizeof line, "%d/%zu views, RMS %.4f px, fx %.2f fy %.2f cx %.2f cy %.2f",
                  *result.intrinsics.nr_of_frames, result.views.size(), result.rms_px, K(0, 0),
                  K(1, 1), K(0, 2), K(1, 2));
    tk::core::LogInfo(line);
    return 0;
  });
}
