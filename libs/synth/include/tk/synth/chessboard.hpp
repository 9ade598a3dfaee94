// `synth chessboard`: views of a planar calibration board (chessboard or ChArUco) through a camera
// with known intrinsics and distortion, rendered exactly (docs/synth.md "chessboard").
//
// Rendering: every output pixel is mapped through the inverse distortion (Camera::CamFromImg,
// tk/geometry/camera.hpp) to a ray, the ray is intersected with the board plane, and the board
// pattern is integrated over the pixel footprint with 8 x 8 sub-samples (board coordinates
// interpolated bilinearly between the exact mappings of the pixel corners). So the ideal image
// is geometrically exact to far below a pixel; blur, uneven light and noise are added after.
//
// Board frame: origin at the first inner corner (the top-left one as printed), x to the right
// along a row of inner corners, y down the columns, z = x cross y into the board; metres. Inner
// corner (i, j) (column, row) is at (i * square, j * square, 0), the order of
// cv::findChessboardCorners on an upright view. The printed board has one square of white margin
// around the (cols + 1) x (rows + 1) squares; the top-left square is black.
// A ChArUco board (cv::aruco::CharucoBoard::create of OpenCV 4.6, squares = inner corners + 1)
// is drawn by OpenCV at 64 px per square and mapped onto the same frame.
//
// Outputs in the output directory (written atomically as a whole):
//   images/view_NNN.png    8-bit grey views
//   camera.yml             the true intrinsics (tk/io/camera_yaml.hpp, OpenCV convention)
//   poses.json             the true cam_from_board per view and the board's corner coordinates
//   scene.json             the parameters, seed and a summary
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include "tk/core/progress.hpp"

namespace tk::synth {

enum class BoardType : std::uint8_t { kChessboard, kCharuco };

struct ChessboardOptions {
  BoardType board = BoardType::kChessboard;
  int cols = 9;               // inner corners per row
  int rows = 6;               // inner corners per column
  double square_m = 0.03;
  double marker_ratio = 0.7;  // ChArUco marker side / square side
  std::string dictionary = "DICT_5X5_250";  // ChArUco: a cv::aruco predefined dictionary name
  int views = 15;
  int width_px = 800;
  int height_px = 600;
  // Intrinsics in tunnelkit's (COLMAP's) pixel convention; cx, cy < 0 = the image centre.
  double fx_px = 700.0, fy_px = 700.0, cx_px = -1.0, cy_px = -1.0;
  double k1 = -0.12, k2 = 0.05, p1 = 0.001, p2 = -0.0005, k3 = 0.0;
  double fill = 0.55;          // board width / image width in a frontal view
  double max_tilt_deg = 40.0;  // largest tilt of the board against the image plane
  double blur_px = 0.7;        // Gaussian blur sigma (0 = none)
  double noise_dn = 2.0;       // sensor noise sigma in grey levels (0 = none)
  double light_gradient = 0.3; // largest relative brightness change across the image
  std::uint64_t seed = 1;

  bool Check(std::string* why) const;
};

struct ChessboardSummary {
  int views = 0;
  double square_px_median = 0.0;  // median projected square size over views
};

// Renders and writes the views and truth files into `output_dir` (replaced atomically). Throws
// tk::UsageError for bad options (including a distortion that is not invertible inside the image
// and a board that cannot be placed fully inside the image), tk::Error on write failures.
ChessboardSummary RunChessboard(const ChessboardOptions& options,
                                const std::filesystem::path& output_dir,
                                tk::core::Progress& progress = tk::core::NullProgress());

}  // namespace tk::synth
