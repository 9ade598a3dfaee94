// Synthetic tunnels with known truth for the tunnel tests: a profile (closed polygon in section
// coordinates, h right, v up) swept along a horizontal alignment of a straight and an arc.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <functional>
#include <vector>

#include "tk/io/point_cloud.hpp"

namespace tk::tunnel::testing {

struct Alignment {
  double straight_m = 20.0;   // first straight
  double arc_radius_m = 40.0;
  double arc_angle_deg = 0.0;  // turning left; 0 = straight only
  double straight2_m = 0.0;    // after the arc
  double length() const;
  // Axis point and unit tangent at arc length s (z = 0, starts at the origin heading +x).
  Eigen::Vector3d Point(double s) const;
  Eigen::Vector3d Tangent(double s) const;
};

struct SweepOptions {
  double along_step_m = 0.05;
  double around_step_m = 0.05;
  double noise_m = 0.01;
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  // added to every point (UTM tests)
  std::uint64_t seed = 7;
  // Points with v below this (section coordinates) are dropped (an open floor); -inf keeps all.
  double drop_below_v = -1e300;
};

// The boundary sampled every `step` of arc length.
std::vector<Eigen::Vector2d> Densify(const std::vector<Eigen::Vector2d>& polygon, double step);

// Sweeps `profile` (section coordinates relative to the axis) along the alignment.
io::PointCloud SweepTunnel(const Alignment& alignment, const std::vector<Eigen::Vector2d>& profile,
                           const SweepOptions& options);

// A circle of radius r about the axis, with an optional radial bump function of the angle (rad).
std::vector<Eigen::Vector2d> CircleProfile(double r, const std::function<double(double)>& bump = {},
                                           int n = 2000);

}  // namespace tk::tunnel::testing
