// Design profiles and the comparisons of a fitted profile with a design or with another epoch.
//
// A design is a closed polygon in design coordinates (h right, v up, metres) with its origin on
// the design floor at the tunnel axis (h = 0, v = 0), as in `synth tunnel`:
//   rectangle  floor, vertical walls, flat roof (W x H).
//   arch       vertical walls to the springline H - f, a circular arch of rise f (f = W/2:
//              semicircular).
//   horseshoe  crown semicircle of radius r = W/2 on the springline H - r, side walls of radius 2r
//              centred on the springline at the opposite side, down to a flat floor.
//   circle     a circle of diameter W, its bottom cut by a floor chord at v = 0 (centre H - W/2;
//              H = W: the whole circle touching v = 0).
//   polyline   a text file of "x y" lines ('#' comments, any encoding), ordered or not (points are
//              put in polar order about their centre); `origin` is the file point that becomes
//              (0, 0), by default (mid-width, lowest v).
// JSON parameters: {"shape": "horseshoe", "width_m": 5.5, "height_m": 4.8, "arch_rise_m": 1.5}
// or {"shape": "polyline", "file": "design.txt", "origin": [x, y], "scale": 1.0}.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "tk/tunnel/section.hpp"

namespace tk::tunnel {

struct DesignProfile {
  std::string name;                     // "horseshoe 5.5 x 4.8", or the file name
  std::vector<Eigen::Vector2d> polygon;  // closed, counterclockwise, design coordinates
};

DesignProfile MakeDesignShape(const std::string& shape, double width_m, double height_m,
                              double arch_rise_m = 0.0);  // throws tk::UsageError
DesignProfile ReadDesignPolyline(const std::filesystem::path& path,
                                 const std::optional<Eigen::Vector2d>& origin = std::nullopt,
                                 double scale = 1.0);  // throws tk::Error naming the file
// The JSON parameters above (file paths relative to the JSON's folder).
DesignProfile ReadDesignJson(const std::filesystem::path& path);
// `--design`: SHAPE:WIDTH:HEIGHT[:RISE] (throws tk::UsageError) or a .json file (ReadDesignJson).
DesignProfile DesignFromSpec(const std::string& spec);

// Over- and under-break of a measured profile against the design placed with its origin at
// `design_origin` (section coordinates). Radial along rays from the design centroid, `rays` over
// 360 degrees; rays that miss the measured curve (an open profile's gap) are not counted.
struct BreakResult {
  double over_area_m2 = 0.0;   // measured outside the design
  double under_area_m2 = 0.0;  // measured inside the design
  double max_over_m = 0.0;     // largest radial excess (>= 0)
  double max_under_m = 0.0;    // largest radial shortfall (>= 0)
  double max_over_deg = 0.0, max_under_deg = 0.0;
  double covered_share = 0.0;  // share of the rays that hit the measured curve
  // The parts of the two areas whose rays hit the measured curve on one of its unseen arcs
  // (Profile::unseen): interpolated by the spline, not measured.
  double over_area_unseen_m2 = 0.0;
  double under_area_unseen_m2 = 0.0;
  // Standard errors of the seen parts of the two areas (over_area_m2 - over_area_unseen_m2 and
  // the same for under) from the range noise: the fit's residuals averaged over the slab points
  // each run of rays stands on.
  double over_area_se_m2 = 0.0, under_area_se_m2 = 0.0;
  Eigen::Vector2d design_origin = Eigen::Vector2d::Zero();
  std::vector<Eigen::Vector2d> design_polygon;  // placed, section coordinates
  std::vector<double> sector_mean_m;            // mean radial deviation per sector (> 0 over)
};
BreakResult CompareWithDesign(const Profile& profile, const DesignProfile& design,
                              const Eigen::Vector2d& design_origin, int sectors, int rays = 1440);

// Where the design origin goes when no alignment is given: h at mid-width of the fitted curve,
// v at its lowest point (the floor).
Eigen::Vector2d FloorCentre(const Profile& profile);

// Deformation of epoch B against epoch A at the same section: radial difference B - A per sector
// about A's centre (> 0: B lies outside A), the change (B - A) of width and height (extents of the
// fitted curves, which follow their local extremes), and the convergence as a tape extensometer
// measures it: the change of the horizontal chord through A's centre and of the vertical chord
// (crown to floor), each the mean over chords within `chord_band_m` of the centre (NaN where a
// chord misses an open profile).
struct Deformation {
  double width_change_m = 0.0;
  double height_change_m = 0.0;
  double horizontal_convergence_m = 0.0;  // < 0: the walls came closer
  double vertical_convergence_m = 0.0;    // < 0: crown and floor came closer
  double area_change_m2 = 0.0;
  std::vector<double> sector_radial_m;  // NaN where a ray misses either curve
  double max_inward_m = 0.0;            // largest radial shortfall of B (>= 0)
  double max_outward_m = 0.0;
};
Deformation CompareEpochs(const Profile& a, const Profile& b, int sectors, int rays = 1440,
                          double chord_band_m = 0.5);

}  // namespace tk::tunnel
