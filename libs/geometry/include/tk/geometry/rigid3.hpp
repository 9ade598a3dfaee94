// Rigid and similarity transforms between 3D frames.
//
// Naming follows COLMAP: a transform `b_from_a` maps a point given in frame a to frame b,
// `point_in_b = b_from_a * point_in_a`, and composes right to left:
// `c_from_a = c_from_b * b_from_a`. A camera pose is `cam_from_world` (world to camera), the same
// as COLMAP's image qvec/tvec. Rotations are unit Hamilton quaternions (Eigen's convention).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

namespace tk::geometry {

using Matrix3x4d = Eigen::Matrix<double, 3, 4>;

struct Rigid3d {
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  Rigid3d() = default;
  Rigid3d(const Eigen::Quaterniond& rotation_in, const Eigen::Vector3d& translation_in)
      : rotation(rotation_in), translation(translation_in) {}

  // [R | t]; FromMatrix3x4 orthonormalises nothing: R must be a rotation (its quaternion is
  // normalised).
  Matrix3x4d ToMatrix3x4() const;
  static Rigid3d FromMatrix3x4(const Matrix3x4d& matrix);

  // a_from_b for this = b_from_a.
  Rigid3d Inverse() const;

  // R * point + t.
  Eigen::Vector3d operator*(const Eigen::Vector3d& point) const {
    return rotation * point + translation;
  }
  // Composition: (c_from_b * b_from_a) = c_from_a.
  Rigid3d operator*(const Rigid3d& b_from_a) const {
    return Rigid3d(rotation * b_from_a.rotation, rotation * b_from_a.translation + translation);
  }
};

// Centre of a camera in world coordinates from its pose: -R^T t.
inline Eigen::Vector3d CameraCenterInWorld(const Rigid3d& cam_from_world) {
  return cam_from_world.Inverse().translation;
}

// point_in_b = scale * (R * point_in_a) + t.
struct Sim3d {
  double scale = 1.0;
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  Sim3d() = default;
  Sim3d(double scale_in, const Eigen::Quaterniond& rotation_in,
        const Eigen::Vector3d& translation_in)
      : scale(scale_in), rotation(rotation_in), translation(translation_in) {}

  Matrix3x4d ToMatrix3x4() const;  // [s R | t]
  Sim3d Inverse() const;           // throws nothing; scale must be non-zero
  Eigen::Vector3d operator*(const Eigen::Vector3d& point) const {
    return scale * (rotation * point) + translation;
  }
  Sim3d operator*(const Sim3d& b_from_a) const {
    return Sim3d(scale * b_from_a.scale, rotation * b_from_a.rotation,
                 scale * (rotation * b_from_a.translation) + translation);
  }
  // The pose of a camera after the world moved by this transform (new_world_from_old_world):
  // new cam_from_world = cam_from_old_world * old_from_new, with the translation rescaled.
  Rigid3d TransformPose(const Rigid3d& cam_from_old_world) const;
};

// Least-squares similarity b_from_a with points_in_b[i] ~ b_from_a * points_in_a[i]
// (Umeyama 1991, via Eigen::umeyama). With estimate_scale false the scale is fixed to 1 (a rigid
// fit). Throws tk::Error when the sizes differ, there are fewer than 3 pairs, a coordinate is not
// finite, or the points in a are collinear (the rotation is then not determined).
Sim3d EstimateSim3d(const std::vector<Eigen::Vector3d>& points_in_a,
                    const std::vector<Eigen::Vector3d>& points_in_b, bool estimate_scale = true);

}  // namespace tk::geometry
