// Camera models: the COLMAP 3.8 models that tunnelkit reads and writes, with COLMAP's names,
// model ids and parameter orders (src/base/camera_models.h in COLMAP 3.8):
//
//   id model           params
//   0  SIMPLE_PINHOLE  f, cx, cy
//   1  PINHOLE         fx, fy, cx, cy
//   2  SIMPLE_RADIAL   f, cx, cy, k
//   3  RADIAL          f, cx, cy, k1, k2
//   4  OPENCV          fx, fy, cx, cy, k1, k2, p1, p2
//   6  FULL_OPENCV     fx, fy, cx, cy, k1, k2, p1, p2, k3, k4, k5, k6
//
// Distortion acts on normalised camera coordinates (x, y) = (X/Z, Y/Z), exactly as in COLMAP
// and OpenCV's cv::projectPoints: with r2 = x^2 + y^2,
//   radial = (1 + k1 r2 + k2 r2^2 + k3 r2^3) / (1 + k4 r2 + k5 r2^2 + k6 r2^3)
//   x' = x radial + 2 p1 x y + p2 (r2 + 2 x^2),   y' = y radial + p1 (r2 + 2 y^2) + 2 p2 x y
// (SIMPLE_RADIAL: k1 = k, RADIAL: k1, k2; the others zero), then pixel = (fx x' + cx, fy y' + cy).
//
// Pixel convention: COLMAP's. The image spans [0, width] x [0, height]; the centre of the
// top-left pixel is (0.5, 0.5). OpenCV puts that centre at (0, 0): an OpenCV pixel coordinate
// (and an OpenCV principal point) is the COLMAP one minus 0.5. The OpenCV conversions below
// apply that shift (see docs/formats.md "Pixel convention").
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "tk/geometry/rigid3.hpp"

namespace tk::geometry {

enum class CameraModel : int {
  kSimplePinhole = 0,
  kPinhole = 1,
  kSimpleRadial = 2,
  kRadial = 3,
  kOpenCV = 4,
  kFullOpenCV = 6,
};

// COLMAP's model id (0, 1, 2, 3, 4, 6).
inline int CameraModelId(CameraModel model) { return static_cast<int>(model); }
// Throws tk::Error for an id tunnelkit does not support (5 OPENCV_FISHEYE, 7 FOV, ...).
CameraModel CameraModelFromId(int id);
// COLMAP's name: "SIMPLE_PINHOLE", "PINHOLE", "SIMPLE_RADIAL", "RADIAL", "OPENCV", "FULL_OPENCV".
const char* CameraModelName(CameraModel model);
// Throws tk::Error for an unknown or unsupported name.
CameraModel CameraModelFromName(const std::string& name);
// Number of parameters (3, 4, 4, 5, 8, 12).
std::size_t NumParams(CameraModel model);
// COLMAP's parameter list, e.g. "fx, fy, cx, cy, k1, k2, p1, p2".
const char* CameraModelParamsInfo(CameraModel model);

// Pixel convention shifts (see the header comment).
inline Eigen::Vector2d ColmapFromOpenCVPixel(const Eigen::Vector2d& pixel_opencv) {
  return pixel_opencv + Eigen::Vector2d(0.5, 0.5);
}
inline Eigen::Vector2d OpenCVFromColmapPixel(const Eigen::Vector2d& pixel_colmap) {
  return pixel_colmap - Eigen::Vector2d(0.5, 0.5);
}

// OpenCV's view of a camera: K (3x3) and distortion (k1 k2 p1 p2 k3 [k4 k5 k6]), in OpenCV's
// pixel convention.
struct OpenCVCalibration {
  Eigen::Matrix3d camera_matrix = Eigen::Matrix3d::Identity();
  Eigen::VectorXd distortion;
};

struct Camera {
  CameraModel model = CameraModel::kPinhole;
  int width = 0;   // pixels
  int height = 0;  // pixels
  std::vector<double> params;  // NumParams(model) values in COLMAP's order

  // A camera with focal length `focal_px` (fx = fy), the principal point at the image centre
  // (width/2, height/2 in COLMAP's convention) and zero distortion. Like COLMAP's
  // Camera::InitializeWithId.
  static Camera Create(CameraModel model, double focal_px, int width, int height);

  double FocalLengthX() const;
  double FocalLengthY() const;
  double MeanFocalLength() const { return 0.5 * (FocalLengthX() + FocalLengthY()); }
  double PrincipalPointX() const;
  double PrincipalPointY() const;
  void SetFocalLength(double fx, double fy);  // SIMPLE_* and RADIAL take the mean
  void SetPrincipalPoint(double cx, double cy);
  bool HasDistortion() const;  // any non-zero k or p

  // K in COLMAP's pixel convention.
  Eigen::Matrix3d CalibrationMatrix() const;

  // Throws tk::Error naming `source` if the parameter count does not match the model, a
  // parameter is NaN/infinite, the size is not positive or a focal length is not positive.
  void Validate(const std::string& source) const;

  // Normalised camera coordinates (x, y) = (X/Z, Y/Z) -> pixel (COLMAP convention), distortion
  // applied as COLMAP 3.8 does (WorldToImage).
  Eigen::Vector2d ImgFromCam(const Eigen::Vector2d& normalized) const;

  // Pixel -> normalised camera coordinates, inverting the distortion by damped Newton
  // iterations (analytic Jacobian) until ImgFromCam of the result is within 1e-10 px of the pixel.
  // TryCamFromImg returns nullopt when that does not happen within 100 iterations (a pixel
  // outside the region where the distortion is invertible, e.g. beyond the fold of a strong
  // barrel distortion, or a singular Jacobian); CamFromImg throws tk::Error then.
  // Models without distortion are inverted in closed form.
  std::optional<Eigen::Vector2d> TryCamFromImg(const Eigen::Vector2d& pixel) const;
  Eigen::Vector2d CamFromImg(const Eigen::Vector2d& pixel) const;

  // OpenCV K and distortion in OpenCV's pixel convention (cx, cy minus 0.5). FULL_OPENCV gives 8
  // coefficients, every other model 5 (k1 k2 p1 p2 k3; SIMPLE_RADIAL k1 = k, pinholes zeros).
  OpenCVCalibration ToOpenCV() const;
};

// The camera for an OpenCV calibration (K and distortion in OpenCV's pixel convention; cx and cy
// gain 0.5). The model follows the coefficients: none -> PINHOLE; 4, 5 or 8 with k3..k6 all zero
// -> OPENCV; otherwise FULL_OPENCV. 12 or 14 coefficients (thin prism, tilt) are accepted only
// when those extra terms are zero; other counts, skew, K(2,:) != (0 0 1), NaN -> tk::Error.
Camera CameraFromOpenCV(const Eigen::Matrix3d& camera_matrix, const Eigen::VectorXd& distortion,
                        int width, int height);

// Pixel of a world point in a camera with pose cam_from_world; nullopt when the point is not in
// front of the camera (depth <= 1e-12 in camera units). The pixel may lie outside the image.
std::optional<Eigen::Vector2d> ProjectPoint(const Camera& camera, const Rigid3d& cam_from_world,
                                            const Eigen::Vector3d& point_in_world);

}  // namespace tk::geometry
