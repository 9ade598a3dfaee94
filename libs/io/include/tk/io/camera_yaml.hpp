// Camera intrinsics files: OpenCV FileStorage YAML or JSON with the keys OpenCV's calibration
// sample (samples/cpp/calibration.cpp, saveCameraParams) writes, so OpenCV users read them as is:
//
//   calibration_time            string      optional
//   nr_of_frames                int         optional
//   image_width, image_height   int         required, pixels
//   board_width, board_height   int         optional, inner chessboard corners
//   square_size                 real        optional, board units (metres in tunnelkit)
//   flags                       int         optional, cv::CALIB_* flags used
//   camera_matrix               3x3 double  required, K in OpenCV's pixel convention
//   distortion_coefficients     1xN / Nx1   required, N in {4, 5, 8, 12, 14}: k1 k2 p1 p2 [k3 [k4 k5 k6 [...]]]
//   avg_reprojection_error      real        optional, pixels (RMS over all corners)
//   per_view_reprojection_errors Nx1        optional, pixels
//   extrinsic_parameters        Nx6         optional, per view: rvec (Rodrigues, rad) then tvec
//
// Pixel convention: OpenCV's (centre of the top-left pixel at (0, 0)), since these are OpenCV
// files; CameraFromIntrinsics / IntrinsicsFromCamera convert to and from tunnelkit's (COLMAP's)
// convention by shifting the principal point by 0.5 px (docs/formats.md "Pixel convention").
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "tk/geometry/camera.hpp"

namespace tk::io {

struct CameraIntrinsicsFile {
  std::string calibration_time;  // written only when not empty (outputs stay reproducible)
  std::optional<int> nr_of_frames;
  int image_width = 0;
  int image_height = 0;
  std::optional<int> board_width;
  std::optional<int> board_height;
  std::optional<double> square_size;
  std::optional<int> flags;
  Eigen::Matrix3d camera_matrix = Eigen::Matrix3d::Identity();
  Eigen::VectorXd distortion_coefficients = Eigen::VectorXd::Zero(5);
  std::optional<double> avg_reprojection_error;
  std::vector<double> per_view_reprojection_errors;  // empty: not written
  Eigen::Matrix<double, Eigen::Dynamic, 6> extrinsic_parameters;  // 0 rows: not written

  // Throws tk::Error naming `source` and the key: size not positive, camera_matrix not finite
  // or not [fx 0 cx; 0 fy cy; 0 0 1] with positive focal lengths, a distortion count other than
  // 4/5/8/12/14, NaN/infinite values anywhere, negative errors or counts.
  void Validate(const std::string& source) const;
};

// Reads a YAML (.yaml/.yml), JSON (.json) or XML (.xml) FileStorage file; the content decides the
// syntax. Throws tk::Error naming the file (and the key) when the file is missing, not a
// FileStorage file, lacks a required key, holds a matrix of the wrong size or type, or fails
// Validate. Vectors may also be plain lists. Unknown keys (e.g. the sample's image_points) are
// ignored.
CameraIntrinsicsFile ReadCameraYaml(const std::filesystem::path& path);

// Writes atomically, YAML for .yaml/.yml, JSON for .json, XML for .xml (other extensions are a
// tk::Error). Validates first; a failed write leaves any existing file untouched.
void WriteCameraYaml(const std::filesystem::path& path, const CameraIntrinsicsFile& intrinsics);

// The camera of an intrinsics file: OPENCV or FULL_OPENCV by the coefficients (see
// tk::geometry::CameraFromOpenCV), principal point shifted into COLMAP's convention.
geometry::Camera CameraFromIntrinsics(const CameraIntrinsicsFile& intrinsics);
// The intrinsics of a camera (only the size, K and distortion are set).
CameraIntrinsicsFile IntrinsicsFromCamera(const geometry::Camera& camera);

}  // namespace tk::io
