// 2D shapes in section coordinates (h to the right, v up; metres) that, swept along the tunnel
// alignment over a chainage interval, make the interfering objects of a synthetic tunnel: circles
// (ducts, pipes, cables), convex polygons (rails, sleepers, carts, straight parts of steel arches)
// and annular sectors (curved parts of steel arches).
//
// All queries are exact up to floating-point rounding: SegmentHits collects every crossing of the
// segment with the shape's boundary and tests the midpoint of each piece between crossings.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace tk::synth {

struct BoundaryPoint {
  Eigen::Vector2d point = Eigen::Vector2d::Zero();
  Eigen::Vector2d outward = Eigen::Vector2d::UnitX();
};

class SectionShape {
 public:
  enum class Kind { kCircle, kPolygon, kAnnularSector };

  static SectionShape Circle(const Eigen::Vector2d& centre, double radius);
  // Vertices counterclockwise; the polygon must be convex. An axis-aligned box by its corners:
  static SectionShape Box(double h0, double v0, double h1, double v1);
  static SectionShape Polygon(std::vector<Eigen::Vector2d> vertices_ccw);
  // Between radii inner < outer, counterclockwise from angle0 to angle1 (rad, span < 2 pi).
  static SectionShape AnnularSector(const Eigen::Vector2d& centre, double inner, double outer,
                                    double angle0, double angle1);

  Kind kind() const { return kind_; }
  const Eigen::Vector2d& centre() const { return centre_; }
  double radius() const { return radius_; }
  const std::vector<Eigen::Vector2d>& vertices() const { return vertices_; }

  // Strictly inside.
  bool Contains(const Eigen::Vector2d& q) const;
  // Distance to the boundary, negative inside.
  double SignedDistance(const Eigen::Vector2d& q) const;
  // True when the open segment (a, b) passes through the interior.
  bool SegmentHits(const Eigen::Vector2d& a, const Eigen::Vector2d& b) const {
    return FirstEntry(a, b) >= 0.0;
  }
  // Parameter t in [0, 1) where the segment a + t (b - a) first enters the interior, or -1 when it
  // never does.
  double FirstEntry(const Eigen::Vector2d& a, const Eigen::Vector2d& b) const;

  // The boundary by arc length t in [0, perimeter()).
  double perimeter() const { return perimeter_; }
  BoundaryPoint BoundaryAt(double t) const;

  // Axis-aligned bounds and a bounding circle (for quick rejection).
  Eigen::Vector2d lower() const { return lower_; }
  Eigen::Vector2d upper() const { return upper_; }
  double bound_radius() const { return bound_radius_; }
  Eigen::Vector2d bound_centre() const { return 0.5 * (lower_ + upper_); }

 private:
  void Finish();

  Kind kind_ = Kind::kCircle;
  Eigen::Vector2d centre_ = Eigen::Vector2d::Zero();
  double radius_ = 0.0;        // circle radius; sector outer radius
  double inner_radius_ = 0.0;  // sector
  double angle0_ = 0.0;
  double angle1_ = 0.0;
  std::vector<Eigen::Vector2d> vertices_;
  double perimeter_ = 0.0;
  Eigen::Vector2d lower_ = Eigen::Vector2d::Zero();
  Eigen::Vector2d upper_ = Eigen::Vector2d::Zero();
  double bound_radius_ = 0.0;
};

}  // namespace tk::synth
