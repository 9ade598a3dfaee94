#include "tk/geometry/camera.hpp"

#include <Eigen/LU>
#include <cmath>
#include <sstream>

#include "tk/core/error.hpp"

namespace tk::geometry {
namespace {

struct ModelInfo {
  CameraModel model;
  const char* name;
  std::size_t num_params;
  const char* params_info;
};

constexpr ModelInfo kModels[] = {
    {CameraModel::kSimplePinhole, "SIMPLE_PINHOLE", 3, "f, cx, cy"},
    {CameraModel::kPinhole, "PINHOLE", 4, "fx, fy, cx, cy"},
    {CameraModel::kSimpleRadial, "SIMPLE_RADIAL", 4, "f, cx, cy, k"},
    {CameraModel::kRadial, "RADIAL", 5, "f, cx, cy, k1, k2"},
    {CameraModel::kOpenCV, "OPENCV", 8, "fx, fy, cx, cy, k1, k2, p1, p2"},
    {CameraModel::kFullOpenCV, "FULL_OPENCV", 12,
     "fx, fy, cx, cy, k1, k2, p1, p2, k3, k4, k5, k6"},
};

const ModelInfo& Info(CameraModel model) {
  for (const ModelInfo& info : kModels) {
    if (info.model == model) return info;
  }
  throw Error("camera model id " + std::to_string(static_cast<int>(model)) + " is not supported");
}

bool IsSingleFocal(CameraModel model) {
  return model == CameraModel::kSimplePinhole || model == CameraModel::kSimpleRadial ||
         model == CameraModel::kRadial;
}

// Every supported model written in FULL_OPENCV's terms, for the Jacobian.
struct Distortion {
  double k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0, k4 = 0, k5 = 0, k6 = 0;
};

Distortion DistortionOf(const Camera& camera) {
  const std::vector<double>& p = camera.params;
  Distortion d;
  switch (camera.model) {
    case CameraModel::kSimplePinhole:
    case CameraModel::kPinhole:
      break;
    case CameraModel::kSimpleRadial:
      d.k1 = p[3];
      break;
    case CameraModel::kRadial:
      d.k1 = p[3];
      d.k2 = p[4];
      break;
    case CameraModel::kOpenCV:
      d.k1 = p[4];
      d.k2 = p[5];
      d.p1 = p[6];
      d.p2 = p[7];
      break;
    case CameraModel::kFullOpenCV:
      d.k1 = p[4];
      d.k2 = p[5];
      d.p1 = p[6];
      d.p2 = p[7];
      d.k3 = p[8];
      d.k4 = p[9];
      d.k5 = p[10];
      d.k6 = p[11];
      break;
  }
  return d;
}

// d(distorted normalised)/d(undistorted normalised) at (u, v).
Eigen::Matrix2d DistortionJacobian(const Distortion& d, double u, double v) {
  const double r2 = u * u + v * v;
  const double r4 = r2 * r2;
  const double num = 1 + d.k1 * r2 + d.k2 * r4 + d.k3 * r4 * r2;
  const double den = 1 + d.k4 * r2 + d.k5 * r4 + d.k6 * r4 * r2;
  const double dnum = d.k1 + 2 * d.k2 * r2 + 3 * d.k3 * r4;
  const double dden = d.k4 + 2 * d.k5 * r2 + 3 * d.k6 * r4;
  const double radial = num / den;
  const double dradial = (dnum * den - num * dden) / (den * den);  // d radial / d r2
  Eigen::Matrix2d jacobian;
  jacobian(0, 0) = radial + 2 * u * u * dradial + 2 * d.p1 * v + 6 * d.p2 * u;
  jacobian(0, 1) = 2 * u * v * dradial + 2 * d.p1 * u + 2 * d.p2 * v;
  jacobian(1, 0) = 2 * u * v * dradial + 2 * d.p2 * v + 2 * d.p1 * u;
  jacobian(1, 1) = radial + 2 * v * v * dradial + 2 * d.p2 * u + 6 * d.p1 * v;
  return jacobian;
}

}  // namespace

CameraModel CameraModelFromId(int id) {
  for (const ModelInfo& info : kModels) {
    if (static_cast<int>(info.model) == id) return info.model;
  }
  throw Error("camera model id " + std::to_string(id) +
              " is not supported (supported: 0 SIMPLE_PINHOLE, 1 PINHOLE, 2 SIMPLE_RADIAL, "
              "3 RADIAL, 4 OPENCV, 6 FULL_OPENCV)");
}

const char* CameraModelName(CameraModel model) { return Info(model).name; }

CameraModel CameraModelFromName(const std::string& name) {
  for (const ModelInfo& info : kModels) {
    if (name == info.name) return info.model;
  }
  throw Error("camera model '" + name +
              "' is not supported (supported: SIMPLE_PINHOLE, PINHOLE, SIMPLE_RADIAL, RADIAL, "
              "OPENCV, FULL_OPENCV)");
}

std::size_t NumParams(CameraModel model) { return Info(model).num_params; }

const char* CameraModelParamsInfo(CameraModel model) { return Info(model).params_info; }

Camera Camera::Create(CameraModel model, double focal_px, int width, int height) {
  Camera camera;
  camera.model = model;
  camera.width = width;
  camera.height = height;
  camera.params.assign(NumParams(model), 0.0);
  camera.SetFocalLength(focal_px, focal_px);
  camera.SetPrincipalPoint(width / 2.0, height / 2.0);
  return camera;
}

double Camera::FocalLengthX() const { return params.at(0); }
double Camera::FocalLengthY() const { return IsSingleFocal(model) ? params.at(0) : params.at(1); }
double Camera::PrincipalPointX() const { return params.at(IsSingleFocal(model) ? 1 : 2); }
double Camera::PrincipalPointY() const { return params.at(IsSingleFocal(model) ? 2 : 3); }

void Camera::SetFocalLength(double fx, double fy) {
  if (IsSingleFocal(model)) {
    params.at(0) = 0.5 * (fx + fy);
  } else {
    params.at(0) = fx;
    params.at(1) = fy;
  }
}

void Camera::SetPrincipalPoint(double cx, double cy) {
  const std::size_t first = IsSingleFocal(model) ? 1 : 2;
  params.at(first) = cx;
  params.at(first + 1) = cy;
}

bool Camera::HasDistortion() const {
  const std::size_t first = IsSingleFocal(model) ? 3 : 4;
  for (std::size_t i = first; i < params.size(); ++i) {
    if (params[i] != 0.0) return true;
  }
  return false;
}

Eigen::Matrix3d Camera::CalibrationMatrix() const {
  Eigen::Matrix3d k = Eigen::Matrix3d::Identity();
  k(0, 0) = FocalLengthX();
  k(1, 1) = FocalLengthY();
  k(0, 2) = PrincipalPointX();
  k(1, 2) = PrincipalPointY();
  return k;
}

void Camera::Validate(const std::string& source) const {
  const ModelInfo& info = Info(model);
  if (params.size() != info.num_params) {
    throw Error(source + ": camera model " + info.name + " takes " +
                std::to_string(info.num_params) + " parameters (" + info.params_info +
                "), got " + std::to_string(params.size()));
  }
  for (std::size_t i = 0; i < params.size(); ++i) {
    if (!std::isfinite(params[i])) {
      throw Error(source + ": camera parameter " + std::to_string(i) + " is NaN or infinite");
    }
  }
  if (width <= 0 || height <= 0) {
    throw Error(source + ": camera size " + std::to_string(width) + "x" + std::to_string(height) +
                " is not positive");
  }
  if (!(FocalLengthX() > 0.0) || !(FocalLengthY() > 0.0)) {
    throw Error(source + ": camera focal length is not positive");
  }
}

Eigen::Vector2d Camera::ImgFromCam(const Eigen::Vector2d& normalized) const {
  const double u = normalized.x();
  const double v = normalized.y();
  const std::vector<double>& p = params;
  // The operation order of each model follows COLMAP 3.8 (camera_models.h WorldToImage), so the
  // results agree with COLMAP's to the last bit wherever the compiler does not reassociate.
  switch (model) {
    case CameraModel::kSimplePinhole:
      return {p.at(0) * u + p.at(1), p.at(0) * v + p.at(2)};
    case CameraModel::kPinhole:
      return {p.at(0) * u + p.at(2), p.at(1) * v + p.at(3)};
    case CameraModel::kSimpleRadial: {
      const double r2 = u * u + v * v;
      const double radial = p.at(3) * r2;
      return {p[0] * (u + u * radial) + p[1], p[0] * (v + v * radial) + p[2]};
    }
    case CameraModel::kRadial: {
      const double r2 = u * u + v * v;
      const double radial = p.at(3) * r2 + p.at(4) * r2 * r2;
      return {p[0] * (u + u * radial) + p[1], p[0] * (v + v * radial) + p[2]};
    }
    case CameraModel::kOpenCV: {
      const double k1 = p.at(4), k2 = p.at(5), p1 = p.at(6), p2 = p.at(7);
      const double u2 = u * u, uv = u * v, v2 = v * v, r2 = u2 + v2;
      const double radial = k1 * r2 + k2 * r2 * r2;
      const double du = u * radial + 2 * p1 * uv + p2 * (r2 + 2 * u2);
      const double dv = v * radial + 2 * p2 * uv + p1 * (r2 + 2 * v2);
      return {p[0] * (u + du) + p[2], p[1] * (v + dv) + p[3]};
    }
    case CameraModel::kFullOpenCV: {
      const double k1 = p.at(4), k2 = p.at(5), p1 = p.at(6), p2 = p.at(7);
      const double k3 = p.at(8), k4 = p.at(9), k5 = p.at(10), k6 = p.at(11);
      const double u2 = u * u, uv = u * v, v2 = v * v, r2 = u2 + v2;
      const double r4 = r2 * r2, r6 = r4 * r2;
      const double radial = (1 + k1 * r2 + k2 * r4 + k3 * r6) / (1 + k4 * r2 + k5 * r4 + k6 * r6);
      const double du = u * radial + 2 * p1 * uv + p2 * (r2 + 2 * u2) - u;
      const double dv = v * radial + 2 * p2 * uv + p1 * (r2 + 2 * v2) - v;
      return {p[0] * (u + du) + p[2], p[1] * (v + dv) + p[3]};
    }
  }
  throw Error("camera model id " + std::to_string(static_cast<int>(model)) + " is not supported");
}

std::optional<Eigen::Vector2d> Camera::TryCamFromImg(const Eigen::Vector2d& pixel) const {
  const double fx = FocalLengthX(), fy = FocalLengthY();
  const Eigen::Vector2d c(PrincipalPointX(), PrincipalPointY());
  Eigen::Vector2d n((pixel.x() - c.x()) / fx, (pixel.y() - c.y()) / fy);
  if (!n.allFinite()) return std::nullopt;
  if (!HasDistortion()) return n;

  constexpr double kTolerancepx = 1e-10;  // the contract in the header
  constexpr int kMaxIterations = 100;
  constexpr int kMaxHalvings = 40;
  const Distortion d = DistortionOf(*this);
  Eigen::Vector2d residual = ImgFromCam(n) - pixel;
  double residual_norm = residual.norm();
  for (int iteration = 0; iteration < kMaxIterations && residual_norm >= kTolerancepx;
       ++iteration) {
    Eigen::Matrix2d jacobian = DistortionJacobian(d, n.x(), n.y());
    jacobian.row(0) *= fx;
    jacobian.row(1) *= fy;
    const double det = jacobian.determinant();
    if (!(std::abs(det) > 0.0) || !std::isfinite(det)) return std::nullopt;
    const Eigen::Vector2d step = -jacobian.inverse() * residual;
    // Damped: halve the step until the residual decreases.
    double scale = 1.0;
    bool improved = false;
    for (int halving = 0; halving < kMaxHalvings; ++halving, scale *= 0.5) {
      const Eigen::Vector2d candidate = n + scale * step;
      const Eigen::Vector2d candidate_residual = ImgFromCam(candidate) - pixel;
      const double candidate_norm = candidate_residual.norm();
      if (candidate_norm < residual_norm) {
        n = candidate;
        residual = candidate_residual;
        residual_norm = candidate_norm;
        improved = true;
        break;
      }
    }
    if (!improved) break;  // stalled at rounding level
  }
  if (!(residual_norm < kTolerancepx)) return std::nullopt;
  // A solution beyond the fold of the distortion curve is not the physical ray.
  if (!(DistortionJacobian(d, n.x(), n.y()).determinant() > 0.0)) return std::nullopt;
  return n;
}

Eigen::Vector2d Camera::CamFromImg(const Eigen::Vector2d& pixel) const {
  const std::optional<Eigen::Vector2d> normalized = TryCamFromImg(pixel);
  if (!normalized) {
    std::ostringstream message;
    message.precision(17);
    message << "cannot undistort pixel (" << pixel.x() << ", " << pixel.y() << ") of a "
            << CameraModelName(model) << " camera: the distortion is not invertible there";
    throw Error(message.str());
  }
  return *normalized;
}

OpenCVCalibration Camera::ToOpenCV() const {
  OpenCVCalibration calibration;
  calibration.camera_matrix = CalibrationMatrix();
  calibration.camera_matrix(0, 2) -= 0.5;
  calibration.camera_matrix(1, 2) -= 0.5;
  const Distortion d = DistortionOf(*this);
  if (model == CameraModel::kFullOpenCV) {
    calibration.distortion.resize(8);
    calibration.distortion << d.k1, d.k2, d.p1, d.p2, d.k3, d.k4, d.k5, d.k6;
  } else {
    calibration.distortion.resize(5);
    calibration.distortion << d.k1, d.k2, d.p1, d.p2, d.k3;
  }
  return calibration;
}

Camera CameraFromOpenCV(const Eigen::Matrix3d& camera_matrix, const Eigen::VectorXd& distortion,
                        int width, int height) {
  const Eigen::Matrix3d& k = camera_matrix;
  if (!k.allFinite() || !distortion.allFinite()) {
    throw Error("OpenCV calibration: camera_matrix or distortion has NaN or infinite values");
  }
  if (k(0, 1) != 0.0 || k(1, 0) != 0.0 || k(2, 0) != 0.0 || k(2, 1) != 0.0 || k(2, 2) != 1.0) {
    throw Error(
        "OpenCV calibration: camera_matrix must be [fx 0 cx; 0 fy cy; 0 0 1] (no skew)");
  }
  const Eigen::Index n = distortion.size();
  if (n != 0 && n != 4 && n != 5 && n != 8 && n != 12 && n != 14) {
    throw Error("OpenCV calibration: " + std::to_string(n) +
                " distortion coefficients (OpenCV uses 4, 5, 8, 12 or 14)");
  }
  for (Eigen::Index i = 8; i < n; ++i) {
    if (distortion(i) != 0.0) {
      throw Error(
          "OpenCV calibration: thin-prism or tilt coefficients (s1..s4, taux, tauy) are not "
          "supported by COLMAP's camera models");
    }
  }
  auto coefficient = [&](Eigen::Index i) { return i < n ? distortion(i) : 0.0; };
  const bool rational = coefficient(5) != 0.0 || coefficient(6) != 0.0 || coefficient(7) != 0.0;
  Camera camera;
  camera.width = width;
  camera.height = height;
  const double cx = k(0, 2) + 0.5;
  const double cy = k(1, 2) + 0.5;
  if (n == 0) {
    camera.model = CameraModel::kPinhole;
    camera.params = {k(0, 0), k(1, 1), cx, cy};
  } else if (coefficient(4) == 0.0 && !rational) {
    camera.model = CameraModel::kOpenCV;
    camera.params = {k(0, 0), k(1, 1), cx, cy, coefficient(0), coefficient(1), coefficient(2),
                     coefficient(3)};
  } else {
    camera.model = CameraModel::kFullOpenCV;
    camera.params = {k(0, 0),        k(1, 1),        cx,             cy,
                     coefficient(0), coefficient(1), coefficient(2), coefficient(3),
                     coefficient(4), coefficient(5), coefficient(6), coefficient(7)};
  }
  return camera;
}

std::optional<Eigen::Vector2d> ProjectPoint(const Camera& camera, const Rigid3d& cam_from_world,
                                            const Eigen::Vector3d& point_in_world) {
  constexpr double kMinDepth = 1e-12;
  const Eigen::Vector3d point_in_cam = cam_from_world * point_in_world;
  if (!(point_in_cam.z() > kMinDepth)) return std::nullopt;
  return camera.ImgFromCam(point_in_cam.head<2>() / point_in_cam.z());
}

}  // namespace tk::geometry
