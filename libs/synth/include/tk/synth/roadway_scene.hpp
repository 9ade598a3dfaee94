// The coal-mine roadway of `synth roadway` ([roadway-twin], docs/synth.md "roadway"): a rectangular
// roadway ending at the cutting face, ventilation ducts on the roof and the left rib, and a
// camera + LiDAR rig on a roadheader whose navigation system gives its pose.
//
// Frames (all right-handed, metres):
//   roadway Or    [roadway-twin] §2.1: origin at the laser guidance device on the roof midline at the
//                 rear; X lateral (to the right looking at the face), Y heading (towards the face),
//                 Z up. The roof is at Z = roof_z_m, the face at Y = face_y_m.
//   navigation Ot the pose measurement unit on the roadheader: X right, Y forward, Z up of the
//                 machine. roadway_from_nav = [Rz(yaw) Rx(pitch) Ry(roll) | position]: yaw about Z
//                 (positive turns the heading to the left, towards -X), pitch about X (nose up),
//                 roll about Y (positive lowers the right side).
//   lidar OL      Livox convention: X forward (boresight), Y left, Z up.
//   camera Oc     OpenCV/COLMAP: x right, y down, z forward (optical axis).
// Transforms are named target_from_source (tk/geometry/rigid3.hpp). [roadway-twin] eq. 4 writes
// X_L = R X_C + T, i.e. lidar_from_camera; projecting LiDAR points into the image uses its
// inverse camera_from_lidar. Both are written (extrinsics.json).
//
// Region ids (per LiDAR point `region`, per pixel in region.png): 0 none, 1 roof, 2 floor,
// 3 left rib, 4 right rib, 5 face, 6 feature (ventilation ducts).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "tk/geometry/camera.hpp"
#include "tk/geometry/rigid3.hpp"

namespace tk::synth {

enum class RoadwayRegion : std::uint8_t {
  kNone = 0,
  kRoof = 1,
  kFloor = 2,
  kLeft = 3,
  kRight = 4,
  kFace = 5,
  kFeature = 6,
};
const char* RoadwayRegionName(RoadwayRegion region);

struct RoadwayOptions {
  double width_m = 6.0;
  double height_m = 3.5;
  double roof_z_m = 0.3;    // the guidance laser hangs this far below the roof
  double face_y_m = 48.0;   // the face, ahead of the guidance laser
  double rear_y_m = -10.0;  // the roadway is closed behind the origin (out of every view)
  bool roof_duct = true;
  double roof_duct_radius_m = 0.4;
  double roof_duct_x_m = 1.2;
  double roof_duct_end_m = 4.0;  // the duct ends this far before the face
  bool rib_duct = true;          // on the left rib
  double rib_duct_radius_m = 0.3;
  double rib_duct_z_m = 1.6;     // axis height above the floor
  double rib_duct_end_m = 7.0;

  // Navigation pose of the roadheader (Ot in Or).
  double rig_to_face_m = 29.0;  // LiDAR to face along Y; the nav unit is 1 m behind the LiDAR
  double nav_x_m = 0.35;
  double nav_z_m = -2.3;        // height of the unit in Or (below the guidance laser)
  double yaw_deg = 2.0;
  double pitch_deg = 1.0;
  double roll_deg = -0.8;
  // The pose the navigation system reports (navigation.json) is the true one plus Gaussian noise
  // of these sigmas; the truth stays in extrinsics.json. Defaults: a third of the attitude
  // accuracy quoted for the paper's laser-guided system (0.15 deg heading, 0.02 deg pitch/roll).
  double nav_yaw_noise_deg = 0.05;
  double nav_tilt_noise_deg = 0.007;
  double nav_position_noise_m = 0.005;

  // Extrinsic calibration: a chessboard on a stand in front of the rig, seen by both sensors in
  // `board_views` poses (calib/). Inner corners cols x rows, square size, white margin.
  int board_views = 4;
  int board_cols = 7;
  int board_rows = 5;
  double board_square_m = 0.12;
  double board_margin_m = 0.08;
  // The LiDAR integrates each calibration view this long (the board stands still; the
  // non-repetitive scan fills the board as time goes on): board_scan_s * lidar_rate_hz shots.
  double board_scan_s = 1.0;

  // Sensors.
  int image_width = 1920;
  int image_height = 1080;
  double focal_px = 1050.0;
  std::vector<double> distortion = {-0.08, 0.02, 0.0004, -0.0003};  // OPENCV k1 k2 p1 p2
  int lidar_points = 240000;
  double lidar_rate_hz = 240000.0;
  double range_noise_m = 0.02;     // Livox Avia: range random error < 2 cm
  double angular_noise_deg = 0.05; // Livox Avia: angular random error < 0.05 deg
  double fov_h_deg = 70.4;
  double fov_v_deg = 77.2;

  bool Check(std::string* why) const;
};

struct RoadwayHit {
  double t = 0.0;  // distance along the unit ray
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // facing the ray origin
  RoadwayRegion region = RoadwayRegion::kNone;
  int surface = 0;  // 0 roof 1 floor 2 left 3 right 4 face 5 rear, 6 + k duct k
};

struct RoadwayDuct {
  Eigen::Vector2d axis_xz = Eigen::Vector2d::Zero();  // axis along Y at this (X, Z)
  double radius = 0.0;
  double y0 = 0.0;  // from
  double y1 = 0.0;  // to (the open end facing the face is a disc)
};

class RoadwayScene {
 public:
  // Throws tk::UsageError when the options are inconsistent (e.g. the rig outside the roadway).
  explicit RoadwayScene(const RoadwayOptions& options);

  const RoadwayOptions& options() const { return options_; }
  double roof_z() const { return options_.roof_z_m; }
  double floor_z() const { return options_.roof_z_m - options_.height_m; }
  double half_width() const { return 0.5 * options_.width_m; }
  const std::vector<RoadwayDuct>& ducts() const { return ducts_; }

  const geometry::Rigid3d& roadway_from_nav() const { return roadway_from_nav_; }
  const geometry::Rigid3d& nav_from_lidar() const { return nav_from_lidar_; }
  const geometry::Rigid3d& camera_from_lidar() const { return camera_from_lidar_; }
  geometry::Rigid3d roadway_from_lidar() const { return roadway_from_nav_ * nav_from_lidar_; }
  geometry::Rigid3d roadway_from_camera() const {
    return roadway_from_lidar() * camera_from_lidar_.Inverse();
  }
  const geometry::Camera& camera() const { return camera_; }

  // The first surface along origin + t dir (dir unit, roadway frame); nullopt only for rays that
  // leave through no surface (impossible from inside the closed roadway).
  std::optional<RoadwayHit> Cast(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir) const;

  // Face corners ([roadway-twin] Fig. 2): inner corners p1..p4 of the cutting face at Y = face_y, and
  // outer corners q1..q4 of the nearest cross-section (same X, Z, at Y = face_y - d) whose four
  // corners all project into the image. Order: top-left, top-right, bottom-right, bottom-left
  // as the camera sees the face (top = roof, left = -X).
  std::vector<Eigen::Vector3d> InnerCorners() const;
  std::vector<Eigen::Vector3d> CornersAt(double y) const;
  double OuterDepth() const;  // d

 private:
  RoadwayOptions options_;
  std::vector<RoadwayDuct> ducts_;
  geometry::Rigid3d roadway_from_nav_;
  geometry::Rigid3d nav_from_lidar_;
  geometry::Rigid3d camera_from_lidar_;
  geometry::Camera camera_;
};

// Rotation of roadway_from_nav from yaw, pitch, roll in degrees: Rz(yaw) Rx(pitch) Ry(roll).
Eigen::Matrix3d NavigationRotation(double yaw_deg, double pitch_deg, double roll_deg);

}  // namespace tk::synth
