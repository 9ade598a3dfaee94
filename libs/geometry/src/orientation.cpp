#include "tk/geometry/orientation.hpp"

#include <Eigen/Geometry>
#include <cmath>

#include "tk/core/error.hpp"

namespace tk::geometry {
namespace {
constexpr double kDeg = 180.0 / M_PI;

double Wrap360(double deg) {
  double d = std::fmod(deg, 360.0);
  if (d < 0) d += 360.0;
  return d >= 360.0 ? 0.0 : d;
}
}  // namespace

Orientation OrientationFromNormal(const Eigen::Vector3d& normal_enu) {
  Eigen::Vector3d n = normal_enu.normalized();
  if (n.z() < 0) n = -n;
  Orientation o;
  o.dip_deg = std::acos(std::min(1.0, n.z())) * kDeg;
  o.dip_direction_deg = Wrap360(std::atan2(n.x(), n.y()) * kDeg);
  return o;
}

Eigen::Vector3d NormalFromOrientation(const Orientation& o) {
  const double dip = o.dip_deg / kDeg, dd = o.dip_direction_deg / kDeg;
  return {std::sin(dip) * std::sin(dd), std::sin(dip) * std::cos(dd), std::cos(dip)};
}

double DipDirectionByQuadrantRule(double a, double b) {
  if (b == 0) return a > 0 ? 90.0 : (a < 0 ? 270.0 : 0.0);
  const double base = std::atan(a / b) * kDeg;
  double q;
  if (a >= 0 && b >= 0) {
    q = 0;
  } else if (a >= 0 && b < 0) {
    q = 180;  // atan(a/b) is negative here: the azimuth lies in the south-east quadrant
  } else if (a < 0 && b < 0) {
    q = 180;
  } else {
    q = 360;
  }
  return Wrap360(base + q);
}

LevelFrame FrameFromUpNorth(const Eigen::Vector3d& up_in_model,
                            const Eigen::Vector3d& north_in_model) {
  if (up_in_model.norm() == 0 || north_in_model.norm() == 0) {
    throw UsageError("--up and --north must be non-zero vectors");
  }
  const Eigen::Vector3d up = up_in_model.normalized();
  Eigen::Vector3d north = north_in_model - north_in_model.dot(up) * up;
  if (north.norm() < 1e-6 * north_in_model.norm()) {
    throw UsageError("--north must not be parallel to --up");
  }
  north.normalize();
  const Eigen::Vector3d east = north.cross(up);
  LevelFrame f;
  f.enu_from_model.row(0) = east.transpose();
  f.enu_from_model.row(1) = north.transpose();
  f.enu_from_model.row(2) = up.transpose();
  f.georeferenced = true;
  f.description = "up/north given in model coordinates";
  return f;
}

LevelFrame FrameFromTunnelAzimuth(double azimuth_deg) {
  const double a = azimuth_deg / kDeg;
  LevelFrame f;
  // Columns: model x (right of the drive), model y (drive direction), model z (up) in ENU.
  f.enu_from_model.col(0) = Eigen::Vector3d(std::cos(a), -std::sin(a), 0);
  f.enu_from_model.col(1) = Eigen::Vector3d(std::sin(a), std::cos(a), 0);
  f.enu_from_model.col(2) = Eigen::Vector3d(0, 0, 1);
  f.georeferenced = true;
  f.description = "model z up, y along the tunnel drive at azimuth " + std::to_string(azimuth_deg);
  return f;
}

LevelFrame ModelFrame() {
  LevelFrame f;
  f.georeferenced = false;
  f.description = "model axes (x east, y north, z up assumed; angles are relative)";
  return f;
}

}  // namespace tk::geometry
