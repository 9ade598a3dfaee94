// The design cross-section of a synthetic tunnel in section coordinates (h to the right, v up,
// metres; the design floor is v = 0 and the section is symmetric about h = 0).
//
// Shapes (W = width, H = height from the floor to the crown):
//   rectangular  floor, vertical walls, flat roof.
//   arched       vertical walls to the springline H - f, then a circular arch of rise f
//                (f = W/2: semicircular; radius (W^2/4 + f^2) / 2f).
//   horseshoe    the standard horseshoe: a crown semicircle of radius r = W/2 on the springline
//                H - r, and side walls that are arcs of radius 2r centred on the springline at
//                the opposite side (h = -/+ r), down to a flat floor narrower than W.
//   circular     a circle of diameter W whose bottom is cut by a flat floor chord at v = 0 (the
//                circle centre is at H - W/2).
//
// The boundary is a closed chain of line and arc pieces traversed counterclockwise in the (h, v)
// plane starting at the floor centre (0, 0): floor to the right, right wall, roof, left wall,
// floor back to the start. u is the arc length along it (0 <= u < perimeter). The inward normal
// is the tangent turned +90 degrees. Each piece is tagged floor or wall (the roof is wall).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace tk::synth {

enum class ProfileShape { kHorseshoe, kArched, kRectangular, kCircular };

// "horseshoe", "arched", "rectangular", "circular"; ProfileShapeFromName throws tk::UsageError.
const char* ProfileShapeName(ProfileShape shape);
ProfileShape ProfileShapeFromName(const std::string& name);

struct ProfileOptions {
  ProfileShape shape = ProfileShape::kHorseshoe;
  double width_m = 5.5;
  double height_m = 4.8;
  double arch_rise_m = 1.5;  // arched only

  bool Check(std::string* why) const;
};

struct ProfilePiece {
  enum class Kind { kLine, kArc };
  Kind kind = Kind::kLine;
  bool floor = false;
  // Line: from a to b. Arc: centre, radius, counterclockwise from angle0 to angle1 (rad).
  Eigen::Vector2d a = Eigen::Vector2d::Zero();
  Eigen::Vector2d b = Eigen::Vector2d::Zero();
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  double radius = 0.0;
  double angle0 = 0.0;
  double angle1 = 0.0;
  double u0 = 0.0;      // arc length at the piece start
  double length = 0.0;  // arc length of the piece
};

struct ProfilePoint {
  Eigen::Vector2d point = Eigen::Vector2d::Zero();
  Eigen::Vector2d tangent = Eigen::Vector2d::UnitX();
  Eigen::Vector2d inward = Eigen::Vector2d::UnitY();
  int piece = 0;
  bool floor = false;
};

struct ProfileClosest {
  double u = 0.0;
  double signed_distance = 0.0;  // > 0 outside the design section (in the rock)
  bool floor = false;
};

class DesignProfile {
 public:
  // Throws tk::UsageError when options.Check fails.
  explicit DesignProfile(const ProfileOptions& options);

  const ProfileOptions& options() const { return options_; }
  const std::vector<ProfilePiece>& pieces() const { return pieces_; }
  double perimeter() const { return perimeter_; }
  // The section centre used for polar profiles: (0, H/2).
  Eigen::Vector2d centre() const { return {0.0, 0.5 * options_.height_m}; }
  // Arc-length positions where floor and wall meet (two of them).
  const std::vector<double>& floor_wall_junctions() const { return junctions_; }
  // Arc length of the floor (both halves).
  double floor_length() const { return floor_length_; }

  // Point of the boundary at arc length u (taken modulo the perimeter).
  ProfilePoint At(double u) const;
  // Closest boundary point of q and the signed distance (exact over the pieces).
  ProfileClosest Closest(const Eigen::Vector2d& q) const;
  // Arc length where the ray from centre() at polar angle `angle_rad` (0 = +h, counterclockwise)
  // meets the boundary. The shapes are convex, so there is exactly one such point.
  double RayHitU(double angle_rad) const;
  // Height of the design boundary above h (the roof over a point of the floor), and the wall's h
  // at height v on the right (side = +1) or left (side = -1). Used to place objects.
  double RoofHeightAt(double h) const;
  double WallOffsetAt(double v, int side) const;

 private:
  void AddLine(const Eigen::Vector2d& a, const Eigen::Vector2d& b, bool floor);
  void AddArc(const Eigen::Vector2d& centre, double radius, double angle0, double angle1);

  ProfileOptions options_;
  std::vector<ProfilePiece> pieces_;
  double perimeter_ = 0.0;
  double floor_length_ = 0.0;
  std::vector<double> junctions_;
};

}  // namespace tk::synth
