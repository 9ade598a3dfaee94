// `fuse calibrate`: camera-LiDAR extrinsics from synchronised views of a chessboard
// ([roadway-twin] §2.2, Figure 4). For each view:
//   camera  the inner corners (OpenCV findChessboardCorners + cornerSubPix, the window from the
//           square size in pixels) and the board pose by PnP with the calibrated intrinsics: the
//           board plane n_c . x = d_c, its centre and in-plane axes in the camera frame;
//   LiDAR   the board's points: returns at least `min_intensity` (a white board is the
//           brightest target in a roadway) within [min_range, max_range], a RANSAC plane, the
//           largest connected cluster on it, its plane by PCA refined on the range residuals
//           (the noise lies along the rays, so the orthogonal fit is tilted towards them).
// With at least 3 views whose boards are tilted differently, the closed-form start (rotation by
// aligning the plane normals, translation from the plane offsets) is refined by Levenberg-
// Marquardt in Ceres (at most 300 iterations, function tolerance 1e-6, as in the paper) jointly
// over camera_from_lidar and each view's board pose: the chessboard corners' reprojection (over
// the view's corner RMS), each LiDAR board point's range residual to the board plane (over the
// view's range RMS) and, where its ray meets the plane outside the board outline, its distance to
// the outline (sigma 1 cm). Neither sensor's board pose is taken as exact: the camera fixes where
// the board is across the image, the LiDAR its tilt.
// The reprojection check projects each view's LiDAR board points into the image with the result
// and flags those more than 1 px outside the detected board outline.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "tk/core/progress.hpp"
#include "tk/geometry/camera.hpp"
#include "tk/geometry/rigid3.hpp"

namespace tk::fusion {

struct CalibrateOptions {
  int corners_x = 7;             // inner corners along the board's width
  int corners_y = 5;             // inner corners along its height
  double square_m = 0.12;
  double margin_m = 0.08;        // white border around the squares
  double min_intensity = 215.0;  // LiDAR returns of the board (uchar intensity)
  double min_range_m = 0.5;
  double max_range_m = 10.0;
  double plane_threshold_m = 0.05;  // RANSAC inlier distance (2.5 sigma of a 2 cm range noise)
  double cluster_radius_m = 0.15;   // neighbours within this radius join the board cluster
  int min_board_points = 50;
  int max_iterations = 300;      // Levenberg-Marquardt
  double tolerance = 1e-6;       // relative cost change that stops it
  double flag_px = 1.0;          // reprojection check
  bool Check(std::string* why) const;
};

struct CalibrationView {
  std::filesystem::path image, cloud;
};
// The views in a directory: every *.png / *.jpg with a *.ply (or .pcd, .las, .xyz) of the same
// stem, sorted by name.
std::vector<CalibrationView> FindCalibrationViews(const std::filesystem::path& dir);

struct CalibrationResult {
  geometry::Rigid3d camera_from_lidar;
  nlohmann::json report;  // per view, the solver summary, the reprojection check
};

// tk::Error when fewer than 3 views give both a chessboard and a board plane (the message names
// each view and why), or an image's size differs from the calibration.
CalibrationResult CalibrateCameraLidar(const geometry::Camera& camera,
                                       const std::vector<CalibrationView>& views,
                                       const CalibrateOptions& options, std::uint64_t seed,
                                       core::Progress& progress);

}  // namespace tk::fusion
