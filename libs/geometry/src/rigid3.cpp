#include "tk/geometry/rigid3.hpp"

#include <Eigen/SVD>
#include <cmath>
#include <string>

#include "tk/core/error.hpp"

namespace tk::geometry {

Matrix3x4d Rigid3d::ToMatrix3x4() const {
  Matrix3x4d matrix;
  matrix.leftCols<3>() = rotation.toRotationMatrix();
  matrix.col(3) = translation;
  return matrix;
}

Rigid3d Rigid3d::FromMatrix3x4(const Matrix3x4d& matrix) {
  return Rigid3d(Eigen::Quaterniond(Eigen::Matrix3d(matrix.leftCols<3>())).normalized(),
                 matrix.col(3));
}

Rigid3d Rigid3d::Inverse() const {
  const Eigen::Quaterniond inverse_rotation = rotation.conjugate();
  return Rigid3d(inverse_rotation, -(inverse_rotation * translation));
}

Matrix3x4d Sim3d::ToMatrix3x4() const {
  Matrix3x4d matrix;
  matrix.leftCols<3>() = scale * rotation.toRotationMatrix();
  matrix.col(3) = translation;
  return matrix;
}

Sim3d Sim3d::Inverse() const {
  const Eigen::Quaterniond inverse_rotation = rotation.conjugate();
  const double inverse_scale = 1.0 / scale;
  return Sim3d(inverse_scale, inverse_rotation, -inverse_scale * (inverse_rotation * translation));
}

Rigid3d Sim3d::TransformPose(const Rigid3d& cam_from_old_world) const {
  const Eigen::Quaterniond rotation_new = cam_from_old_world.rotation * rotation.conjugate();
  return Rigid3d(rotation_new, scale * cam_from_old_world.translation - rotation_new * translation);
}

Sim3d EstimateSim3d(const std::vector<Eigen::Vector3d>& points_in_a,
                    const std::vector<Eigen::Vector3d>& points_in_b, bool estimate_scale) {
  if (points_in_a.size() != points_in_b.size()) {
    throw Error("EstimateSim3d: " + std::to_string(points_in_a.size()) + " source points but " +
                std::to_string(points_in_b.size()) + " target points");
  }
  const Eigen::Index n = static_cast<Eigen::Index>(points_in_a.size());
  if (n < 3) {
    throw Error("EstimateSim3d: need at least 3 point pairs, got " + std::to_string(n));
  }
  Eigen::Matrix3Xd a(3, n);
  Eigen::Matrix3Xd b(3, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    a.col(i) = points_in_a[static_cast<std::size_t>(i)];
    b.col(i) = points_in_b[static_cast<std::size_t>(i)];
  }
  if (!a.allFinite() || !b.allFinite()) {
    throw Error("EstimateSim3d: a point coordinate is NaN or infinite");
  }
  // Collinear (or coincident) source points leave the rotation about their line free.
  const Eigen::Matrix3Xd centred = a.colwise() - a.rowwise().mean();
  const Eigen::JacobiSVD<Eigen::Matrix3Xd> svd(centred);
  const Eigen::Vector3d singular = svd.singularValues();
  constexpr double kCollinearRatio = 1e-9;  // relative spread across the line, far above rounding
  if (!(singular(0) > 0.0) || singular(1) < kCollinearRatio * singular(0)) {
    throw Error("EstimateSim3d: the source points are collinear or coincident");
  }
  const Eigen::Matrix4d transform = Eigen::umeyama(a, b, estimate_scale);
  const Eigen::Matrix3d scaled_rotation = transform.topLeftCorner<3, 3>();
  const double scale = std::cbrt(scaled_rotation.determinant());
  if (!(scale > 0.0) || !std::isfinite(scale)) {
    throw Error("EstimateSim3d: degenerate target points (scale " + std::to_string(scale) + ")");
  }
  return Sim3d(scale, Eigen::Quaterniond(Eigen::Matrix3d(scaled_rotation / scale)).normalized(),
               transform.topRightCorner<3, 1>());
}

}  // namespace tk::geometry
