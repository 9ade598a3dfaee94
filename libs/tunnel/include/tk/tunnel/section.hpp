// Cross-sections ([tunnel-pointnet] §2.3.3-2.3.5, §3.6.2): placement along the centreline, slab
// extraction, the periodic smoothing B-spline profile fit, its accuracy and its measures.
//
// Section frame at chainage s: origin c = centreline(s), normal t = tangent(s), right axis
// r = t x up (level), up axis u = r x t. A point p has section coordinates (h, v) =
// ((p - c).r, (p - c).u). Polar angles are measured about the profile centre from the right
// axis, counterclockwise (0 = right wall, 90 = crown, 180 = left wall, 270 = floor).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "tk/tunnel/centreline.hpp"

namespace tk::tunnel {

enum class SpacingMode { kAdaptive, kFixed, kList };

struct SectionPlacementOptions {
  SpacingMode mode = SpacingMode::kAdaptive;
  double spacing_m = 1.0;       // fixed spacing, and the base spacing ds0 of adaptive
  double min_spacing_m = 0.25;  // adaptive: never denser than this
  // Adaptive ([tunnel-pointnet] §2.3.3): ds = ds0 / (1 + alpha * min(1, kappa * reference_radius)).
  double curvature_alpha = 3.0;
  double curvature_reference_radius_m = 20.0;
  std::vector<double> chainages;  // kList: chainages (with start_chainage_m added)
  double start_chainage_m = 0.0;  // chainage of the centreline start
  double end_margin_m = 0.5;      // no sections this close to the ends of the centreline

  bool Check(std::string* why) const;
};

struct SectionFrame {
  double chainage_m = 0.0;  // start_chainage + arc length
  double s_m = 0.0;         // arc length on the centreline
  double curvature = 0.0;   // 1/m
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // local coordinates
  Eigen::Vector3d normal = Eigen::Vector3d::UnitX();
  Eigen::Vector3d right = -Eigen::Vector3d::UnitY();
  Eigen::Vector3d up = Eigen::Vector3d::UnitZ();

  Eigen::Vector2d ToSection(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d d = p - origin;
    return {d.dot(right), d.dot(up)};
  }
  Eigen::Vector3d ToLocal(const Eigen::Vector2d& q) const {
    return origin + q.x() * right + q.y() * up;
  }
};

SectionFrame FrameAt(const Centreline& line, double s, double start_chainage_m);
std::vector<SectionFrame> PlaceSections(const Centreline& line,
                                        const SectionPlacementOptions& options);

// How the slab's points reach the section plane (tk/tunnel/slab_projection.hpp): moved along the
// wall's change on each side of the plane (kHinge), or projected as they are (kNone).
enum class AlongAxis { kNone, kHinge };
// Weight of a slab point in the profile fit by its distance s from the plane: kUniform 1;
// kTriangle 1 - |s| / (thickness / 2), which halves what the slab's mean takes from a wall
// curved along the axis (its second moment is h^2 / 6 against h^2 / 3 for h the half-thickness)
// for a 15 % larger noise (effective points 3/4 of the slab's).
enum class AlongWeight { kUniform, kTriangle };

struct ProfileFitOptions {
  double thickness_m = 0.3;        // slab thickness ([tunnel-pointnet] §2.3.4)
  double search_radius_m = 15.0;   // candidate radius about the section origin (§2.3.4)
  int min_points = 100;            // fewer points in the slab: the section is skipped
  double control_spacing_m = 0.07;  // spline control points every so many metres of perimeter
  double smoothing = 0.002;         // lambda = smoothing * number of points
  double max_gap_deg = 30.0;       // a wider angular gap makes the profile open (not bridged)
  // Arcs of the fitted curve longer than this between consecutive slab points are reported as
  // unseen (the spline interpolates there); 0: none reported.
  double unseen_gap_m = 0.2;
  double rmse_threshold_m = 0.05;  // §3.6.2: roughness vs structural backbone
  int sectors = 12;                // clock-position sectors for the sector RMSE
  int curve_samples = 720;         // samples of the fitted curve
  AlongAxis along_axis = AlongAxis::kHinge;  // slab points to the plane
  AlongWeight along_weight = AlongWeight::kTriangle;  // slab points' weights in the fit

  bool Check(std::string* why) const;
};

// An arc of the fitted curve that no slab point sees: from_deg to to_deg counterclockwise (polar
// angles about the profile centre of the feet of the two points that bound it), its length along
// the curve.
struct UnseenArc {
  double from_deg = 0.0, to_deg = 0.0, length_m = 0.0;
};

struct Profile {
  SectionFrame frame;
  int point_count = 0;
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();  // polar centre, section coordinates
  bool closed = true;
  // Open profiles: the gap (no data) from gap_from_deg to gap_to_deg counterclockwise, its chord.
  double gap_from_deg = 0.0, gap_to_deg = 0.0, gap_chord_m = 0.0;
  std::vector<Eigen::Vector2d> curve;  // the fitted curve, section coordinates, in order
  // Arcs longer than unseen_gap_m between consecutive slab points along the curve (an open
  // profile's gap is not one of them), and their share of the perimeter.
  std::vector<UnseenArc> unseen;
  double unseen_share = 0.0;
  // Measures of the fitted curve (area and perimeter of an open profile: closed by the chord).
  double width_m = 0.0, height_m = 0.0, area_m2 = 0.0, perimeter_m = 0.0;
  // Accuracy (§3.6.2): distances of the slab points to the curve in the section plane.
  double rmse_raw_m = 0.0;
  double rmse_filtered_m = 0.0;  // points within rmse_threshold_m
  double outlier_share = 0.0;    // share beyond it
  std::vector<double> sector_rmse_m;  // per sector (NaN when the sector has no points)
  std::vector<int> sector_count;
  std::vector<Eigen::Vector2d> points;  // the slab points (section coordinates), kept on request
  // What the break areas' standard errors need (BreakResult): the weighted RMS distance of the
  // slab points to the curve; per curve sample, the sum of the fit weights of the points whose
  // foot lies nearest it, and of their squares; the spline's knot spacing in curve samples.
  double noise_sigma_m = 0.0;
  std::vector<double> foot_weight, foot_weight2;
  double knot_spacing_samples = 1.0;
};

// A section's slab points in section coordinates (h, v) and their signed distances from the
// plane along its normal (m), in the same order.
struct ProjectedSlab {
  std::vector<Eigen::Vector2d> points;
  std::vector<double> along_m;
};

// The slab points of a section: |(p - c).t| < thickness / 2 and |p - c| < search radius.
ProjectedSlab SlabPoints(const std::vector<Eigen::Vector3d>& points,
                         const geometry::PointIndex& index, const SectionFrame& frame,
                         const ProfileFitOptions& options);

// The profile's polar centre: the middle of the 2-98 % box of the points (robust to a few
// points far off the wall). `points` must not be empty.
Eigen::Vector2d PolarCentre(const std::vector<Eigen::Vector2d>& points);

// Fits the profile to section points; `along_m` (empty, or one per point: the distance from the
// plane) weighs them as options.along_weight says. Throws tk::Error when there are fewer than
// min_points.
Profile FitProfile(const SectionFrame& frame, const std::vector<Eigen::Vector2d>& points,
                   const ProfileFitOptions& options, bool keep_points = false,
                   const std::vector<double>& along_m = {});

// Polar angle in degrees [0, 360) of q about c.
double PolarDeg(const Eigen::Vector2d& q, const Eigen::Vector2d& c);
// Whether the polar angle `deg` lies on the arc from `from_deg` counterclockwise to `to_deg`.
bool OnArc(double deg, double from_deg, double to_deg);

// Area (shoelace, absolute) and perimeter of a closed polygon.
double PolygonArea(const std::vector<Eigen::Vector2d>& poly);
Eigen::Vector2d PolygonCentroid(const std::vector<Eigen::Vector2d>& poly);  // area centroid
double PolylineLength(const std::vector<Eigen::Vector2d>& poly, bool closed);
// Farthest intersection of the ray c + r (cos a, sin a), r > 0, with the polygon (closed) or
// polyline; NaN when it misses.
double RayRadius(const std::vector<Eigen::Vector2d>& poly, bool closed, const Eigen::Vector2d& c,
                 double angle_rad);
// Distance from q to the polyline.
double DistanceToPolyline(const std::vector<Eigen::Vector2d>& poly, bool closed,
                          const Eigen::Vector2d& q);

}  // namespace tk::tunnel
