#include "tk/synth/roadway_scene.hpp"

#include <cmath>
#include <limits>

#include "tk/core/error.hpp"

namespace tk::synth {
namespace {

constexpr double kPi = 3.14159265358979323846;
double Rad(double deg) { return deg * kPi / 180.0; }

Eigen::Matrix3d Rx(double a) {
  Eigen::Matrix3d r;
  r << 1, 0, 0, 0, std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a);
  return r;
}
Eigen::Matrix3d Ry(double a) {
  Eigen::Matrix3d r;
  r << std::cos(a), 0, std::sin(a), 0, 1, 0, -std::sin(a), 0, std::cos(a);
  return r;
}
Eigen::Matrix3d Rz(double a) {
  Eigen::Matrix3d r;
  r << std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a), 0, 0, 0, 1;
  return r;
}

// The rig: LiDAR 1 m ahead of and 0.9 m above the navigation unit, tilted 1 deg down; the camera
// 0.12 m below the LiDAR, 0.05 m to its right, with a small mounting rotation.
constexpr double kLidarAhead_m = 1.0;
constexpr double kLidarAbove_m = 0.9;
constexpr double kLidarTilt_deg = 1.0;
constexpr double kDuctHanger_m = 0.05;

}  // namespace

const char* RoadwayRegionName(RoadwayRegion region) {
  switch (region) {
    case RoadwayRegion::kNone: return "none";
    case RoadwayRegion::kRoof: return "roof";
    case RoadwayRegion::kFloor: return "floor";
    case RoadwayRegion::kLeft: return "left";
    case RoadwayRegion::kRight: return "right";
    case RoadwayRegion::kFace: return "face";
    case RoadwayRegion::kFeature: return "feature";
  }
  return "?";
}

Eigen::Matrix3d NavigationRotation(double yaw_deg, double pitch_deg, double roll_deg) {
  return Rz(Rad(yaw_deg)) * Rx(Rad(pitch_deg)) * Ry(Rad(roll_deg));
}

bool RoadwayOptions::Check(std::string* why) const {
  auto fail = [&](const std::string& text) {
    if (why) *why = text;
    return false;
  };
  if (!(width_m >= 2.0 && width_m <= 20.0)) return fail("roadway width must be in [2, 20] m");
  if (!(height_m >= 2.0 && height_m <= 10.0)) return fail("roadway height must be in [2, 10] m");
  if (!(face_y_m > 5.0 && rear_y_m < 0.0)) return fail("the face must lie ahead of the origin");
  if (!(rig_to_face_m >= 3.0 && rig_to_face_m < face_y_m - rear_y_m - 3.0)) {
    return fail("rig-to-face distance must be at least 3 m and leave the rig inside the roadway");
  }
  if (!(std::abs(nav_x_m) < 0.5 * width_m - 0.5)) return fail("the roadheader must be inside");
  if (!(nav_z_m + kLidarAbove_m < roof_z_m - 0.3 && nav_z_m > roof_z_m - height_m + 0.2)) {
    return fail("the navigation unit and the LiDAR must be between floor and roof");
  }
  if (!(std::abs(yaw_deg) <= 20.0 && std::abs(pitch_deg) <= 20.0 && std::abs(roll_deg) <= 20.0)) {
    return fail("yaw, pitch and roll must be within 20 deg");
  }
  if (image_width < 64 || image_height < 64 || image_width > 8192 || image_height > 8192) {
    return fail("image size must be in [64, 8192] px");
  }
  if (!(focal_px > 10.0)) return fail("focal length must be positive");
  if (distortion.size() != 4) return fail("distortion needs four values: k1 k2 p1 p2");
  if (lidar_points < 1 || lidar_points > 50000000) return fail("LiDAR points in [1, 5e7]");
  if (!(lidar_rate_hz > 0.0)) return fail("LiDAR rate must be positive");
  if (!(range_noise_m >= 0.0 && range_noise_m < 0.5)) return fail("range noise in [0, 0.5) m");
  if (!(angular_noise_deg >= 0.0 && angular_noise_deg < 1.0)) {
    return fail("angular noise in [0, 1) deg");
  }
  if (!(fov_h_deg > 1.0 && fov_h_deg < 170.0 && fov_v_deg > 1.0 && fov_v_deg < 170.0)) {
    return fail("LiDAR field of view in (1, 170) deg");
  }
  for (double r : {roof_duct_radius_m, rib_duct_radius_m}) {
    if (!(r > 0.05 && r < 0.25 * std::min(width_m, height_m))) return fail("bad duct radius");
  }
  if (!(nav_yaw_noise_deg >= 0.0 && nav_yaw_noise_deg < 2.0 && nav_tilt_noise_deg >= 0.0 &&
        nav_tilt_noise_deg < 2.0 && nav_position_noise_m >= 0.0 && nav_position_noise_m < 0.5)) {
    return fail("navigation noise: angles in [0, 2) deg, position in [0, 0.5) m");
  }
  if (board_views < 0 || board_views > 16) return fail("board views in [0, 16]");
  if (!(board_scan_s > 0.0 && board_scan_s * lidar_rate_hz <= 5e6)) {
    return fail("board scan time must be positive and give at most 5 million shots");
  }
  if (board_cols < 3 || board_rows < 3 || board_cols > 20 || board_rows > 20) {
    return fail("board inner corners in [3, 20] per side");
  }
  if (!(board_square_m > 0.02 && board_square_m < 0.5 && board_margin_m >= 0.0 &&
        board_margin_m < 0.5)) {
    return fail("board square in (0.02, 0.5) m, margin in [0, 0.5) m");
  }
  return true;
}

RoadwayScene::RoadwayScene(const RoadwayOptions& options) : options_(options) {
  std::string why;
  if (!options.Check(&why)) throw UsageError(why);
  const double hw = half_width();
  if (options_.roof_duct) {
    const double r = options_.roof_duct_radius_m;
    ducts_.push_back({{options_.roof_duct_x_m, roof_z() - kDuctHanger_m - r}, r, options_.rear_y_m,
                      options_.face_y_m - options_.roof_duct_end_m});
  }
  if (options_.rib_duct) {
    const double r = options_.rib_duct_radius_m;
    ducts_.push_back({{-hw + kDuctHanger_m + r, floor_z() + options_.rib_duct_z_m}, r,
                      options_.rear_y_m, options_.face_y_m - options_.rib_duct_end_m});
  }

  const Eigen::Matrix3d r_nav = NavigationRotation(options_.yaw_deg, options_.pitch_deg,
                                                   options_.roll_deg);
  const double lidar_y = options_.face_y_m - options_.rig_to_face_m;
  roadway_from_nav_ = geometry::Rigid3d(
      Eigen::Quaterniond(r_nav),
      Eigen::Vector3d(options_.nav_x_m, lidar_y - kLidarAhead_m, options_.nav_z_m));
  Eigen::Matrix3d nav_r_lidar;
  nav_r_lidar.col(0) = Eigen::Vector3d(0, 1, 0);   // LiDAR forward = machine forward
  nav_r_lidar.col(1) = Eigen::Vector3d(-1, 0, 0);  // LiDAR left
  nav_r_lidar.col(2) = Eigen::Vector3d(0, 0, 1);
  nav_r_lidar = nav_r_lidar * Ry(Rad(kLidarTilt_deg));  // nose down about the LiDAR's Y
  nav_from_lidar_ = geometry::Rigid3d(Eigen::Quaterniond(nav_r_lidar),
                                      Eigen::Vector3d(0.0, kLidarAhead_m, kLidarAbove_m));
  Eigen::Matrix3d lidar_r_camera;
  lidar_r_camera.col(0) = Eigen::Vector3d(0, -1, 0);  // camera x (right) = -LiDAR y
  lidar_r_camera.col(1) = Eigen::Vector3d(0, 0, -1);  // camera y (down) = -LiDAR z
  lidar_r_camera.col(2) = Eigen::Vector3d(1, 0, 0);   // camera z (forward) = LiDAR x
  lidar_r_camera = lidar_r_camera * Rz(Rad(0.5)) * Ry(Rad(-0.8)) * Rx(Rad(1.2));
  const geometry::Rigid3d lidar_from_camera(Eigen::Quaterniond(lidar_r_camera),
                                            Eigen::Vector3d(0.0, -0.05, -0.12));
  camera_from_lidar_ = lidar_from_camera.Inverse();

  camera_ = geometry::Camera::Create(geometry::CameraModel::kOpenCV, options_.focal_px,
                                     options_.image_width, options_.image_height);
  for (std::size_t i = 0; i < 4; ++i) camera_.params[4 + i] = options_.distortion[i];
  camera_.Validate("synth roadway camera");

  const Eigen::Vector3d lidar = roadway_from_lidar().translation;
  if (std::abs(lidar.x()) > hw - 0.3 || lidar.z() > roof_z() - 0.3 || lidar.z() < floor_z() + 0.3) {
    throw UsageError("the LiDAR lies outside the roadway: check --nav-x/--nav-z");
  }
  for (const auto& duct : ducts_) {
    if ((Eigen::Vector2d(lidar.x(), lidar.z()) - duct.axis_xz).norm() < duct.radius + 0.2) {
      throw UsageError("the LiDAR lies inside a ventilation duct: move the rig or the duct");
    }
  }
}

std::optional<RoadwayHit> RoadwayScene::Cast(const Eigen::Vector3d& o,
                                             const Eigen::Vector3d& d) const {
  RoadwayHit best;
  best.t = std::numeric_limits<double>::infinity();
  auto consider = [&](double t, int surface, const Eigen::Vector3d& normal, RoadwayRegion region) {
    if (t > 1e-9 && t < best.t) {
      best.t = t;
      best.surface = surface;
      best.normal = normal;
      best.region = region;
    }
  };
  const double hw = half_width();
  // The closed box, seen from inside: the ray leaves through the planes it moves towards.
  if (d.z() > 0) consider((roof_z() - o.z()) / d.z(), 0, {0, 0, -1}, RoadwayRegion::kRoof);
  if (d.z() < 0) consider((floor_z() - o.z()) / d.z(), 1, {0, 0, 1}, RoadwayRegion::kFloor);
  if (d.x() < 0) consider((-hw - o.x()) / d.x(), 2, {1, 0, 0}, RoadwayRegion::kLeft);
  if (d.x() > 0) consider((hw - o.x()) / d.x(), 3, {-1, 0, 0}, RoadwayRegion::kRight);
  if (d.y() > 0) consider((options_.face_y_m - o.y()) / d.y(), 4, {0, -1, 0}, RoadwayRegion::kFace);
  if (d.y() < 0) consider((options_.rear_y_m - o.y()) / d.y(), 5, {0, 1, 0}, RoadwayRegion::kNone);
  // Ducts: cylinders along Y, and the disc closing the end towards the face.
  for (std::size_t k = 0; k < ducts_.size(); ++k) {
    const RoadwayDuct& duct = ducts_[k];
    const Eigen::Vector2d oxz(o.x(), o.z());
    const Eigen::Vector2d dxz(d.x(), d.z());
    const Eigen::Vector2d w = oxz - duct.axis_xz;
    const double a = dxz.squaredNorm();
    if (a > 1e-300) {
      const double b = w.dot(dxz);
      const double c = w.squaredNorm() - duct.radius * duct.radius;
      const double disc = b * b - a * c;
      if (disc > 0.0) {
        const double t = (-b - std::sqrt(disc)) / a;
        const double y = o.y() + t * d.y();
        if (t > 1e-9 && y >= duct.y0 && y <= duct.y1 && t < best.t) {
          const Eigen::Vector2d n = (oxz + t * dxz - duct.axis_xz) / duct.radius;
          consider(t, 6 + static_cast<int>(k), {n.x(), 0, n.y()}, RoadwayRegion::kFeature);
        }
      }
    }
    if (d.y() < 0) {
      const double t = (duct.y1 - o.y()) / d.y();
      const Eigen::Vector3d p = o + t * d;
      if ((Eigen::Vector2d(p.x(), p.z()) - duct.axis_xz).norm() <= duct.radius) {
        consider(t, 6 + static_cast<int>(k), {0, 1, 0}, RoadwayRegion::kFeature);
      }
    }
  }
  if (!std::isfinite(best.t)) return std::nullopt;
  best.point = o + best.t * d;
  return best;
}

std::vector<Eigen::Vector3d> RoadwayScene::CornersAt(double y) const {
  const double hw = half_width();
  return {{-hw, y, roof_z()}, {hw, y, roof_z()}, {hw, y, floor_z()}, {-hw, y, floor_z()}};
}

std::vector<Eigen::Vector3d> RoadwayScene::InnerCorners() const {
  return CornersAt(options_.face_y_m);
}

double RoadwayScene::OuterDepth() const {
  const geometry::Rigid3d camera_from_roadway = roadway_from_camera().Inverse();
  auto fits = [&](double y) {
    for (const auto& corner : CornersAt(y)) {
      const auto pixel = geometry::ProjectPoint(camera_, camera_from_roadway, corner);
      if (!pixel || pixel->x() < 0.0 || pixel->y() < 0.0 || pixel->x() > camera_.width ||
          pixel->y() > camera_.height) {
        return false;
      }
      // Beyond the fold of the distortion a pixel inside the image can belong to a ray outside
      // the view: require the undistortion to give the same ray back.
      const auto back = camera_.TryCamFromImg(*pixel);
      const Eigen::Vector3d in_camera = camera_from_roadway * corner;
      if (!back || (back->homogeneous().normalized() - in_camera.normalized()).norm() > 1e-6) {
        return false;
      }
    }
    return true;
  };
  double hi = options_.face_y_m;  // fits
  if (!fits(hi)) {
    throw UsageError("the camera does not see the whole face: move the rig back (--rig-to-face)");
  }
  double lo = roadway_from_camera().translation.y() + 0.05;
  if (fits(lo)) return options_.face_y_m - lo;
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (lo + hi);
    (fits(mid) ? hi : lo) = mid;
  }
  return options_.face_y_m - hi;
}

}  // namespace tk::synth
