// Zhang camera calibration from views of a chessboard or ChArUco board ([face-blasting] §2.2.1,
// Appendix A Figures A1-A2), and undistortion of images with the result.
//
// Corner detection: cv::findChessboardCorners, then cv::cornerSubPix with a window chosen per
// corner from the local square size in pixels (half-window = subpix_window_fraction * the
// shortest grid edge at that corner, clamped to [2, 15] px). A constant window is too small on
// large squares or reaches the next corner on small ones; a window from the view's median square
// reaches past the foreshortened squares of a tilted board (measured on synthetic boards and
// OpenCV's sample chessboards: docs/calibrate.md). ChArUco: cv::aruco marker detection + corner
// interpolation
// (its refinement window follows the marker spacing). Views where the board is not found are
// rejected and listed; calibration needs at least min_views.
//
// Frames and units: board frame as tk/synth/chessboard.hpp (origin at the first inner corner,
// metres); extrinsics are board-to-camera (cam_from_board, Rodrigues rvec + tvec), as OpenCV's
// calibration sample writes them. Pixels in OpenCV's convention inside the camera file.
#pragma once

#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "tk/core/progress.hpp"
#include "tk/io/camera_yaml.hpp"
#include "tk/photo/image_list.hpp"

namespace tk::photo {

enum class CalibrationBoard { kChessboard, kCharuco };

struct CalibrateOptions {
  CalibrationBoard board = CalibrationBoard::kChessboard;
  int cols = 9;             // inner corners per row
  int rows = 6;             // inner corners per column
  double square_m = 0.03;   // square side [m]
  double marker_ratio = 0.7;                 // ChArUco marker side / square side
  std::string dictionary = "DICT_5X5_250";   // ChArUco dictionary (cv::aruco name)
  double subpix_window_fraction = 0.3;       // cornerSubPix half-window / local square side
  int subpix_window_px = 0;                  // > 0: fixed half-window instead [px]
  int min_corners_charuco = 8;               // fewer interpolated corners: view rejected
  int min_views = 3;                         // fewer accepted views: error
  bool fix_aspect_ratio = false;             // cv::CALIB_FIX_ASPECT_RATIO (fx/fy as guessed: 1)
  bool zero_tangent = false;                 // cv::CALIB_ZERO_TANGENT_DIST
  bool use_k3 = false;                       // estimate k3 (otherwise cv::CALIB_FIX_K3, k3 = 0)
  bool fix_principal_point = false;          // cv::CALIB_FIX_PRINCIPAL_POINT (image centre)
  int histogram_bins = 20;                   // per-corner error histogram in the report

  bool Check(std::string* why) const;
};

struct CalibrationView {
  std::string name;
  bool used = false;
  std::string reason;            // why it was rejected (empty when used)
  int corners = 0;
  double square_px = 0;          // median projected square side
  int subpix_half_window_px = 0;      // median over the corners
  int subpix_half_window_min_px = 0;
  int subpix_half_window_max_px = 0;
  double rms_px = 0;             // per-view RMS reprojection error (used views)
  double max_px = 0;
  double rvec[3] = {0, 0, 0};    // cam_from_board
  double tvec[3] = {0, 0, 0};
  std::vector<std::array<double, 2>> corners_px;  // refined corners, OpenCV pixels, board order
  std::vector<std::array<double, 3>> board_points_m;  // the same corners in the board frame
  std::vector<int> corner_ids;  // ChArUco corner ids (chessboard: row-major grid order)
};

struct CalibrationResult {
  io::CameraIntrinsicsFile intrinsics;  // all keys of OpenCV's sample, ready to write
  std::vector<CalibrationView> views;   // every input, in input order
  double rms_px = 0;                    // over all corners of the used views
  std::vector<double> corner_errors_px; // per corner of the used views, in view order
  double histogram_max_px = 0;
  std::vector<int> histogram;           // corner-error counts over [0, histogram_max_px]
  int flags = 0;                        // cv::CALIB_* used
};

// Throws tk::Error naming the file(s): unreadable image, image size unlike the first image's,
// no board found anywhere, fewer than min_views accepted views; tk::UsageError for bad options.
CalibrationResult RunCalibrate(const CalibrateOptions& options,
                               const std::vector<ImageInput>& images,
                               core::Progress& progress = core::NullProgress());

// Report JSON of a calibration (per view, distribution, intrinsics).
std::string CalibrationResultsJsonText(const CalibrationResult& result);

// Figure A1: per-view RMS reprojection error as bars with the overall RMS as a line.
void WriteReprojectionErrorPng(const std::filesystem::path& path, const CalibrationResult& r,
                               const CalibrateOptions& options);
// Figure A2: the boards of the used views drawn as wireframes in front of the camera.
void WriteBoardPosesPng(const std::filesystem::path& path, const CalibrationResult& r,
                        const CalibrateOptions& options);

// Undistorts each image with the camera file (cv::undistort, same camera matrix, so the result
// is the pinhole camera K of the file) into `output_dir` under the same names, plus
// output_dir/camera.yml with zero distortion unless an image is named so. Output folder written
// atomically; refuses a folder that holds an input. Throws tk::Error naming the file: unreadable
// image, image size unlike the camera file's.
void UndistortImages(const io::CameraIntrinsicsFile& camera, const std::vector<ImageInput>& images,
                     const std::filesystem::path& output_dir,
                     core::Progress& progress = core::NullProgress());

// tk::UsageError when `output_dir` is the folder of one of the inputs (outputs would overwrite
// them).
void RefuseOutputOverInputs(const std::vector<ImageInput>& images,
                            const std::filesystem::path& output_dir);

}  // namespace tk::photo
