// Unit tests of tk_tunnel on swept synthetic tunnels with known truth.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <memory>
#include <numeric>

#include "test_tunnels.hpp"
#include "tk/core/error.hpp"
#include "tk/core/random.hpp"
#include "tk/geometry/point_index.hpp"
#include "tk/testing/run_tool.hpp"
#include "tk/testing/temp_dir.hpp"
#include "tk/tunnel/centreline.hpp"
#include "tk/tunnel/design.hpp"
#include "tk/tunnel/profiles_run.hpp"
#include "tk/tunnel/spline.hpp"

namespace {

using namespace tk::tunnel;
using tk::tunnel::testing::Alignment;
using tk::tunnel::testing::CircleProfile;
using tk::tunnel::testing::SweepOptions;
using tk::tunnel::testing::SweepTunnel;

constexpr double kPi = 3.14159265358979323846;
// Acceptance bars of the issue: centreline within 2 cm (median), fit within 2 cm of the true wall
// at 1 cm noise, measures within 1 %, over/under-break areas within 5 %, convergence 0.5 cm.
constexpr double kCentrelineTolerance = 0.02;
constexpr double kFitTolerance = 0.02;
constexpr double kMeasureRelTolerance = 0.01;
constexpr double kBreakRelTolerance = 0.05;
constexpr double kConvergenceTolerance = 0.005;
// Width/height change from the extents of two fitted curves: each extent rests on the few points
// at one extreme (1 cm noise), so their difference scatters more than the chord convergence.
constexpr double kExtentChangeTolerance = 0.01;

double Median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// Median distance of the centreline to the true axis, over its inner part.
double CentrelineError(const Centreline& line, const Alignment& al, const Eigen::Vector3d& shift) {
  std::vector<Eigen::Vector3d> truth;
  for (double s = 0; s <= al.length(); s += 0.01) truth.push_back(al.Point(s));
  tk::geometry::PointIndex index(truth);
  std::vector<double> d;
  std::vector<int> idx;
  std::vector<double> d2;
  for (double s = 2.0; s < line.length() - 2.0; s += 0.25) {
    index.Nearest(line.Point(s) + shift, 1, &idx, &d2);
    d.push_back(std::sqrt(d2[0]));
  }
  return Median(d);
}

ProfilesOptions FastOptions() {
  ProfilesOptions o;
  o.preprocess.sor_k = 8;
  return o;
}

TEST(CubicBSpline, PeriodicCircleWithinNoise) {
  tk::core::Rng rng(3);
  std::vector<double> t;
  Eigen::MatrixXd v(2000, 2);
  for (int i = 0; i < 2000; ++i) {
    const double a = rng.Uniform(0, 2 * kPi);
    const double r = 3.0 + rng.Normal(0, 0.01);
    t.push_back(a / (2 * kPi));
    v.row(i) << r * std::cos(a), r * std::sin(a);
  }
  const auto s = CubicBSpline::Fit(t, v, 60, 0.05 * 2000, true);
  double worst = 0;
  for (int i = 0; i < 360; ++i) worst = std::max(worst, std::abs(s.Evaluate(i / 360.0).norm() - 3.0));
  EXPECT_LT(worst, 0.005);
  // Closure: the periodic curve has the same value and tangent at 0 and 1.
  EXPECT_LT((s.Evaluate(0.0) - s.Evaluate(1.0 - 1e-12)).norm(), 1e-9);
  EXPECT_LT((s.Evaluate(0.0, 1) - s.Evaluate(1.0 - 1e-12, 1)).norm(), 1e-6);
}

TEST(CubicBSpline, OpenLineIsReproduced) {
  std::vector<double> t;
  Eigen::MatrixXd v(50, 3);
  for (int i = 0; i < 50; ++i) {
    t.push_back(i / 49.0);
    v.row(i) << 10.0 * i / 49.0, 2.0, -1.0;
  }
  const auto s = CubicBSpline::Fit(t, v, 10, 5.0, false);
  // The second-difference penalty does not bend a straight line.
  EXPECT_NEAR(s.Evaluate(0.5)(0), 5.0, 1e-6);
  EXPECT_NEAR(s.Evaluate(0.0)(0), 0.0, 1e-6);
  EXPECT_NEAR(s.Evaluate(1.0)(1), 2.0, 1e-6);
}

// A closed profile whose points just outside the curve at its seam (polar angle 0) have their
// foot at the very end of the last curve segment (parameter m of m samples): the arc-length lookup
// of the second pass must wrap there (it read one past the arc table before).
TEST(FitProfile, FootAtTheSeamOfAClosedProfileWraps) {
  SectionFrame frame;
  frame.origin = Eigen::Vector3d::Zero();
  frame.normal = Eigen::Vector3d::UnitX();
  frame.right = Eigen::Vector3d::UnitY();
  frame.up = Eigen::Vector3d::UnitZ();
  std::vector<Eigen::Vector2d> pts;
  const double r = 3.0;
  for (int i = 0; i < 2000; ++i) {
    const double a = 2 * kPi * (i + 0.5) / 2000;
    pts.push_back({r * std::cos(a), r * std::sin(a)});
  }
  // Points on the ray through the seam, a few millimetres outside, on both sides of angle 0.
  for (int i = -5; i <= 5; ++i) {
    const double a = i * 1e-6;
    const double rr = r + 0.002 + 0.0002 * std::abs(i);
    double aa = a < 0 ? a + 2 * kPi : a;
    pts.push_back({rr * std::cos(aa), rr * std::sin(aa)});
  }
  ProfileFitOptions o;
  const auto p = FitProfile(frame, pts, o, false);
  EXPECT_TRUE(p.closed);
  ASSERT_EQ(p.curve.size(), static_cast<std::size_t>(o.curve_samples));
  EXPECT_NEAR(p.area_m2, kPi * r * r, 0.002 * kPi * r * r);
  EXPECT_LT(p.rmse_raw_m, 0.002);
  // The curve stays closed and round through the seam.
  for (const auto& q : p.curve) EXPECT_NEAR(q.norm(), r, 0.003);
}

// A circle of radius 3 m with 1 cm range noise, one point every `spacing` metres of wall, the
// wall between 45 and 55 deg left out when `hole` (0.524 m of arc): the hole is reported as one
// unseen arc, whose bounding points lie within one spacing outside it, so its ends within one
// spacing of the hole's edges (in angle: spacing / r) and its length within two; without the hole nothing is
// reported. The break against a design circle 5 cm outside splits by the arc (the totals are
// those of a fit without the report). Measured: 44.996-55.124 deg, 0.5315 m; under-break inside
// the arc 0.0227 of 0.9385 m^2 (the ring's share of the arc 0.0264: the bridge runs about 7 mm
// outside the circle).
TEST(FitProfile, UnseenArcIsReportedWhereNoPointSeesTheWall) {
  SectionFrame frame;
  frame.right = Eigen::Vector3d::UnitY();
  frame.up = Eigen::Vector3d::UnitZ();
  const double r = 3.0, spacing = 0.01, from = 45.0, to = 55.0;
  const double arc_m = (to - from) * kPi / 180 * r;
  const double angle_tol_deg = spacing / r * 180 / kPi;
  const int count = static_cast<int>(std::round(2 * kPi * r / spacing));
  const auto design = MakeDesignShape("circle", 2 * (r + 0.05), 2 * (r + 0.05));
  const Eigen::Vector2d design_origin(0, -(r + 0.05));
  const double ring_m2 = 0.5 * ((r + 0.05) * (r + 0.05) - r * r) * 2 * kPi;
  for (const bool hole : {true, false}) {
    SCOPED_TRACE(hole ? "with the hole" : "without it");
    tk::core::Rng rng(7);
    std::vector<Eigen::Vector2d> pts;
    for (int i = 0; i < count; ++i) {
      const double a = 360.0 * (i + 0.5) / count;
      const double rr = r + rng.Normal(0, 0.01);
      if (hole && a > from && a < to) continue;
      pts.push_back(rr * Eigen::Vector2d(std::cos(a * kPi / 180), std::sin(a * kPi / 180)));
    }
    ProfileFitOptions o;
    const Profile p = FitProfile(frame, pts, o);
    ASSERT_TRUE(p.closed);
    ProfileFitOptions off = o;
    off.unseen_gap_m = 0;
    const Profile q = FitProfile(frame, pts, off);
    EXPECT_TRUE(q.unseen.empty());
    const BreakResult b = CompareWithDesign(p, design, design_origin, 12);
    const BreakResult bq = CompareWithDesign(q, design, design_origin, 12);
    EXPECT_EQ(b.under_area_m2, bq.under_area_m2);
    EXPECT_EQ(b.over_area_m2, bq.over_area_m2);
    EXPECT_EQ(bq.under_area_unseen_m2, 0.0);
    EXPECT_EQ(b.over_area_unseen_m2, 0.0);
    if (!hole) {
      EXPECT_TRUE(p.unseen.empty());
      EXPECT_EQ(p.unseen_share, 0.0);
      EXPECT_EQ(b.under_area_unseen_m2, 0.0);
      continue;
    }
    ASSERT_EQ(p.unseen.size(), 1u);
    const UnseenArc& u = p.unseen.front();
    std::printf("unseen arc %.3f-%.3f deg, %.4f m (truth %.1f-%.1f deg, %.4f m); under-break in it "
                "%.5f m^2 of %.5f\n",
                u.from_deg, u.to_deg, u.length_m, from, to, arc_m, b.under_area_unseen_m2, b.under_area_m2);
    EXPECT_NEAR(u.from_deg, from, angle_tol_deg);
    EXPECT_NEAR(u.to_deg, to, angle_tol_deg);
    EXPECT_NEAR(u.length_m, arc_m, 2 * spacing);
    EXPECT_NEAR(p.unseen_share, u.length_m / p.perimeter_m, 1e-12);
    // Seen: measured, the break bar. Unseen: the ring's share of the arc, within what the arc's
    // ends (two spacings of angle) and a bridge within the fit's bar of the circle change.
    const double seen = ring_m2 * (1 - (to - from) / 360.0);
    EXPECT_NEAR(b.under_area_m2 - b.under_area_unseen_m2, seen, kBreakRelTolerance * seen);
    const double unseen = ring_m2 * (to - from) / 360.0;
    const double tol = ring_m2 / (2 * kPi) * 2 * spacing / r + r * (to - from) * kPi / 180 * kFitTolerance;
    EXPECT_NEAR(b.under_area_unseen_m2, unseen, tol);
  }
}

TEST(Centreline, CurvedCircularTunnelWithinTwoCentimetres) {
  Alignment al{20.0, 30.0, 60.0, 10.0};
  SweepOptions so;
  so.along_step_m = 0.1;
  so.around_step_m = 0.1;
  const auto cloud = SweepTunnel(al, CircleProfile(2.5), so);
  auto opts = FastOptions();
  const auto prepared = Preprocess(cloud, opts.preprocess, "curved");
  const auto res = ExtractCentreline(prepared.points, opts.centreline);
  EXPECT_EQ(res.method_used, CentrelineMethod::kDistance);
  EXPECT_FALSE(res.fold_detected);
  const double err = CentrelineError(res.centreline, al, prepared.origin);
  EXPECT_LT(err, kCentrelineTolerance) << "median centreline error " << err;
  EXPECT_NEAR(res.centreline.length(), al.length(), 1.5);
}

TEST(Centreline, UTurnTunnelSwitchesToTheGraphOrdering) {
  Alignment al{25.0, 9.0, 180.0, 25.0};
  SweepOptions so;
  so.along_step_m = 0.1;
  so.around_step_m = 0.1;
  const auto cloud = SweepTunnel(al, CircleProfile(2.0), so);
  auto opts = FastOptions();
  const auto prepared = Preprocess(cloud, opts.preprocess, "uturn");
  const auto res = ExtractCentreline(prepared.points, opts.centreline);
  EXPECT_TRUE(res.fold_detected);
  EXPECT_EQ(res.method_used, CentrelineMethod::kGraph);
  // The paper's ordering alone folds the two legs together.
  opts.centreline.method = CentrelineMethod::kDistance;
  // (It either fails with an error or lands far from the axis.)
  try {
    const auto folded = ExtractCentreline(prepared.points, opts.centreline);
    EXPECT_GT(CentrelineError(folded.centreline, al, prepared.origin), 0.5);
  } catch (const tk::Error&) {
    SUCCEED();
  }
}

// The 2 cm bar on the U-turn (radius 9 m, 4 m tube): the bend is where a smoothing spline cuts
// inside (by about smoothing / R^3), and where its penalty once grew with the tunnel's length.
TEST(Centreline, UTurnTunnelWithinTwoCentimetres) {
  Alignment al{25.0, 9.0, 180.0, 25.0};
  SweepOptions so;
  so.along_step_m = 0.1;
  so.around_step_m = 0.1;
  const auto cloud = SweepTunnel(al, CircleProfile(2.0), so);
  auto opts = FastOptions();
  const auto prepared = Preprocess(cloud, opts.preprocess, "uturn");
  const auto res = ExtractCentreline(prepared.points, opts.centreline);
  const double err = CentrelineError(res.centreline, al, prepared.origin);
  std::cerr << "U-turn: median centreline error " << err * 1000 << " mm\n";
  EXPECT_LT(err, kCentrelineTolerance) << "median centreline error " << err;
}

TEST(Profiles, HorseshoeFitMeasuresWithinTolerance) {
  // The design's floor sits 2 m below the axis, so the axis is inside the section.
  const auto design = MakeDesignShape("horseshoe", 5.5, 4.8);
  const double axis_height = 2.0;
  std::vector<Eigen::Vector2d> profile;
  for (const auto& p : design.polygon) profile.push_back(p - Eigen::Vector2d(0, axis_height));
  Alignment al{30.0, 40.0, 0.0, 0.0};
  SweepOptions so;  // 1 cm noise
  so.offset = Eigen::Vector3d(500000.0, 4000000.0, 300.0);  // UTM-size coordinates
  const auto cloud = SweepTunnel(al, profile, so);
  auto opts = FastOptions();
  opts.sections.mode = SpacingMode::kFixed;
  opts.sections.spacing_m = 5.0;
  opts.design = design;
  // The design placed by the truth: its floor axis_height below the true axis.
  opts.design_alignment = {so.offset + al.Point(0.0), so.offset + al.Point(al.length())};
  opts.design_alignment_height_m = axis_height;
  const auto res = RunProfiles(cloud, "horseshoe", opts);
  ASSERT_GE(res.sections.size(), 5u);
  const double true_area = PolygonArea(design.polygon);
  for (const auto& s : res.sections) {
    const auto& p = s.profile;
    if (p.frame.s_m < 3 || p.frame.s_m > res.centreline.centreline.length() - 3) continue;
    EXPECT_TRUE(p.closed);
    EXPECT_NEAR(p.width_m, 5.5, 5.5 * kMeasureRelTolerance);
    EXPECT_NEAR(p.height_m, 4.8, 4.8 * kMeasureRelTolerance);
    EXPECT_NEAR(p.area_m2, true_area, true_area * kMeasureRelTolerance);
    // Fit vs truth: each curve point in global coordinates against the true wall, in the true
    // section frame (the alignment runs along +x: right is -y, up is z).
    double sum = 0;
    for (const auto& q : p.curve) {
      const Eigen::Vector3d g = p.frame.ToLocal(q) + res.cloud.origin - so.offset;
      const Eigen::Vector2d hv(-g.y(), g.z() + axis_height);
      const double d = DistanceToPolyline(design.polygon, true, hv);
      sum += d * d;
    }
    EXPECT_LT(std::sqrt(sum / p.curve.size()), kFitTolerance);
    EXPECT_LT(p.rmse_raw_m, 0.015);  // 1 cm noise
    EXPECT_LE(p.rmse_filtered_m, p.rmse_raw_m);
    // No over/under-break beyond noise against its own design.
    ASSERT_TRUE(s.design.has_value());
    EXPECT_LT(s.design->over_area_m2 + s.design->under_area_m2, 0.03 * p.perimeter_m);
  }
  // The global coordinates were restored: the centreline (the profiles' bounding-box centres,
  // mid-height of the section: 0.4 m above this axis) lies on the true one in global coordinates
  // within the centreline bar.
  double vmin = 1e300, vmax = -1e300;
  for (const auto& q : design.polygon) vmin = std::min(vmin, q.y()), vmax = std::max(vmax, q.y());
  const Eigen::Vector3d box_centre(0, 0, 0.5 * (vmin + vmax) - axis_height);
  const double err = CentrelineError(res.centreline.centreline, al, res.cloud.origin - so.offset - box_centre);
  EXPECT_LT(err, kCentrelineTolerance) << "median global centreline error " << err;
}

// Once disabled: one of the three sections measured 0.2966 m^2 of under-break against the true
// 0.2785 (+6.5 %, bar 5 %) while the centreline's smoothing grew with the tunnel's length; the
// sections now stand normal to a line within millimetres of the axis.
TEST(Profiles, OverAndUnderBreakAreasWithinFivePercent) {
  const double r = 3.0, a_over = 0.25, a_under = 0.12;
  const double w_over = kPi / 3, w_under = kPi / 2;
  const double o0 = kPi / 3, u0 = 7 * kPi / 6;
  auto bump = [&](double a) {
    auto s2 = [](double x) { return std::sin(x) * std::sin(x); };
    if (a >= o0 && a <= o0 + w_over) return a_over * s2(kPi * (a - o0) / w_over);
    if (a >= u0 && a <= u0 + w_under) return -a_under * s2(kPi * (a - u0) / w_under);
    return 0.0;
  };
  // Truth: integral of (R delta + delta^2 / 2) over each bump; int sin^2 = w/2, int sin^4 = 3w/8.
  const double true_over = r * a_over * w_over / 2 + a_over * a_over * 3 * w_over / 16;
  const double true_under = r * a_under * w_under / 2 - a_under * a_under * 3 * w_under / 16;
  Alignment al{24.0, 40.0, 0.0, 0.0};
  SweepOptions so;
  const auto cloud = SweepTunnel(al, CircleProfile(r, bump), so);
  auto opts = FastOptions();
  opts.sections.mode = SpacingMode::kList;
  opts.sections.chainages = {8.0, 12.0, 16.0};
  opts.design = MakeDesignShape("circle", 2 * r, 2 * r);
  opts.design_alignment = {Eigen::Vector3d(0, 0, -r), Eigen::Vector3d(24, 0, -r)};
  const auto res = RunProfiles(cloud, "bumps", opts);
  ASSERT_EQ(res.sections.size(), 3u);
  for (const auto& s : res.sections) {
    ASSERT_TRUE(s.design.has_value());
    std::cerr << "section at " << s.profile.frame.s_m << " m: over " << s.design->over_area_m2 / true_over - 1
              << ", under " << s.design->under_area_m2 / true_under - 1 << " (relative)\n";
    EXPECT_NEAR(s.design->over_area_m2, true_over, kBreakRelTolerance * true_over);
    EXPECT_NEAR(s.design->under_area_m2, true_under, kBreakRelTolerance * true_under);
    EXPECT_NEAR(s.design->max_over_m, a_over, 0.02);
    EXPECT_NEAR(s.design->max_under_m, a_under, 0.02);
    EXPECT_NEAR(s.design->max_over_deg, (o0 + w_over / 2) * 180 / kPi, 5.0);
  }
}

TEST(Profiles, ConvergenceBetweenEpochsWithinHalfACentimetre) {
  const double r = 2.5, squeeze = 0.03;
  Alignment al{24.0, 40.0, 0.0, 0.0};
  SweepOptions so;
  const auto a = SweepTunnel(al, CircleProfile(r), so);
  // Epoch B: the walls moved in by 1.5 cm each (width -3 cm), the crown is unchanged.
  std::vector<Eigen::Vector2d> squeezed;
  for (const auto& q : CircleProfile(r)) squeezed.push_back({q.x() * (2 * r - squeeze) / (2 * r), q.y()});
  so.seed = 99;
  const auto b = SweepTunnel(al, squeezed, so);
  auto opts = FastOptions();
  opts.sections.mode = SpacingMode::kFixed;
  opts.sections.spacing_m = 4.0;
  const auto res = RunProfiles(a, "a", opts, &b, "b");
  ASSERT_GE(res.sections.size(), 4u);
  for (const auto& s : res.sections) {
    ASSERT_TRUE(s.deformation.has_value());
    // The convergence (chords through the centre, +-0.5 m): an x-scaled circle's horizontal
    // chords shrink by squeeze * chord / (2 r), on average 0.993 squeeze over the band.
    EXPECT_NEAR(s.deformation->horizontal_convergence_m, -0.993 * squeeze, kConvergenceTolerance);
    EXPECT_NEAR(s.deformation->vertical_convergence_m, 0.0, kConvergenceTolerance);
    // The extents follow one local extreme of each fitted curve each (measured up to 5.3 mm off).
    EXPECT_NEAR(s.deformation->width_change_m, -squeeze, kExtentChangeTolerance);
    EXPECT_NEAR(s.deformation->height_change_m, 0.0, kExtentChangeTolerance);
    // Sector 0 (0-30 deg, right wall) moved in by about 1.5 cm.
    EXPECT_NEAR(s.deformation->sector_radial_m[0], -squeeze / 2, kConvergenceTolerance);
  }
}

TEST(Profiles, OpenFloorIsReportedNotBridged) {
  const auto design = MakeDesignShape("arch", 5.0, 4.0, 2.5);
  std::vector<Eigen::Vector2d> profile;
  for (const auto& p : design.polygon) profile.push_back(p - Eigen::Vector2d(0, 2.0));
  Alignment al{20.0, 40.0, 0.0, 0.0};
  SweepOptions so;
  so.drop_below_v = -1.6;  // floor and the lowest 0.4 m of the walls missing
  const auto cloud = SweepTunnel(al, profile, so);
  auto opts = FastOptions();
  opts.sections.mode = SpacingMode::kList;
  opts.sections.chainages = {10.0};
  const auto res = RunProfiles(cloud, "open", opts);
  ASSERT_EQ(res.sections.size(), 1u);
  const auto& p = res.sections[0].profile;
  EXPECT_FALSE(p.closed);
  EXPECT_NEAR(p.gap_chord_m, 5.0, 0.1);
  // The gap is around the floor (270 deg).
  const double mid = 0.5 * (p.gap_from_deg + p.gap_to_deg + (p.gap_to_deg < p.gap_from_deg ? 360 : 0));
  EXPECT_NEAR(std::fmod(mid, 360.0), 270.0, 10.0);
  EXPECT_NEAR(p.width_m, 5.0, 0.05);
}

TEST(Profiles, AdaptiveSpacingIsDenserOnTheBend) {
  Alignment al{30.0, 15.0, 90.0, 30.0};
  SweepOptions so;
  so.along_step_m = 0.1;
  so.around_step_m = 0.1;
  const auto cloud = SweepTunnel(al, CircleProfile(2.0), so);
  auto opts = FastOptions();
  opts.sections.spacing_m = 2.0;
  const auto prepared = Preprocess(cloud, opts.preprocess, "bend");
  const auto cl = ExtractCentreline(prepared.points, opts.centreline);
  const auto frames = PlaceSections(cl.centreline, opts.sections);
  int straight = 0, bend = 0;
  for (const auto& f : frames) {
    if (f.s_m > 5 && f.s_m < 25) ++straight;                    // 20 m of straight
    if (f.s_m > 32 && f.s_m < 30 + 15 * kPi / 2 - 2) ++bend;   // ~19.6 m of arc
  }
  EXPECT_GT(bend, 2 * straight) << bend << " on the bend, " << straight << " on the straight";
}

TEST(Profiles, SparseSectionIsSkippedWithAWarning) {
  Alignment al{30.0, 40.0, 0.0, 0.0};
  SweepOptions so;
  // 10 cm sampling: a 0.3 m slab still holds ~470 points, the thinned one ~8.
  so.along_step_m = 0.1;
  so.around_step_m = 0.1;
  auto cloud = SweepTunnel(al, CircleProfile(2.5), so);
  // Thin the points between 14 and 16 m to 1 in 400.
  tk::io::PointCloud thin;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const double x = cloud.positions[i].x();
    if (x > 14 && x < 16 && i % 400 != 0) continue;
    thin.positions.push_back(cloud.positions[i]);
  }
  auto opts = FastOptions();
  opts.sections.mode = SpacingMode::kList;
  opts.sections.chainages = {8.0, 15.0, 22.0};
  const auto res = RunProfiles(thin, "thin.ply", opts);
  EXPECT_EQ(res.sections.size(), 2u);
  EXPECT_EQ(res.skipped_sections, 1u);
  ASSERT_FALSE(res.warnings.empty());
  EXPECT_NE(res.warnings[0].find("15.00"), std::string::npos) << res.warnings[0];
}

TEST(Profiles, BadInputsAreClearErrors) {
  ProfilesOptions opts = FastOptions();
  tk::io::PointCloud empty;
  try {
    RunProfiles(empty, "empty.ply", opts);
    FAIL();
  } catch (const tk::Error& e) {
    EXPECT_NE(std::string(e.what()).find("empty.ply"), std::string::npos) << e.what();
  }
  // A blob (points in a ball) is not a tunnel.
  tk::core::Rng rng(5);
  tk::io::PointCloud blob;
  for (int i = 0; i < 20000; ++i) {
    Eigen::Vector3d v(rng.Normal(), rng.Normal(), rng.Normal());
    blob.positions.push_back(3.0 * v.normalized());
  }
  try {
    RunProfiles(blob, "blob.ply", opts);
    FAIL();
  } catch (const tk::Error& e) {
    EXPECT_NE(std::string(e.what()).find("not a tunnel"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("blob.ply"), std::string::npos) << e.what();
  }
  tk::io::PointCloud nan = blob;
  nan.positions[17].y() = std::nan("");
  try {
    RunProfiles(nan, "nan.ply", opts);
    FAIL();
  } catch (const tk::Error& e) {
    EXPECT_NE(std::string(e.what()).find("nan.ply"), std::string::npos) << e.what();
  }
}

TEST(Design, ShapesHaveTheirAnalyticAreas) {
  EXPECT_NEAR(PolygonArea(MakeDesignShape("rectangle", 4, 3).polygon), 12.0, 1e-9);
  EXPECT_NEAR(PolygonArea(MakeDesignShape("circle", 4, 4).polygon), kPi * 4, 2e-3);
  // Arch, semicircular: rectangle W x (H - W/2) plus a half disc.
  EXPECT_NEAR(PolygonArea(MakeDesignShape("arch", 4, 5, 2).polygon), 4 * 3 + kPi * 2, 2e-3);
  // Horseshoe: width at the springline is W, height H.
  const auto h = MakeDesignShape("horseshoe", 5.5, 4.8);
  double hmin = 1e9, hmax = -1e9, vmax = -1e9, vmin = 1e9;
  for (const auto& p : h.polygon) {
    hmin = std::min(hmin, p.x());
    hmax = std::max(hmax, p.x());
    vmin = std::min(vmin, p.y());
    vmax = std::max(vmax, p.y());
  }
  EXPECT_NEAR(hmax - hmin, 5.5, 1e-3);
  EXPECT_NEAR(vmax, 4.8, 1e-3);
  EXPECT_NEAR(vmin, 0.0, 1e-9);
  EXPECT_THROW(MakeDesignShape("oval", 4, 3), tk::UsageError);
}

TEST(Design, RealDesignProfileReadsAsAPolyline) {
  const auto root = tk::testing::SharedDatasetsDir();
  const auto file = root / "tunnel-design-profile" / "Examples" / "ExamplesOne" /
                    "design curve data for tunnel after first lining.txt";
  if (root.empty() || !std::filesystem::exists(file)) GTEST_SKIP() << "shared dataset absent";
  const auto d = ReadDesignPolyline(file);
  double hmin = 1e9, hmax = -1e9, vmax = -1e9, vmin = 1e9;
  for (const auto& p : d.polygon) {
    hmin = std::min(hmin, p.x());
    hmax = std::max(hmax, p.x());
    vmin = std::min(vmin, p.y());
    vmax = std::max(vmax, p.y());
  }
  // The file: x 2.83..19.15, y 0.52..10.74 (a 16.3 x 10.2 m section), origin at mid-width floor.
  EXPECT_NEAR(hmax - hmin, 16.32, 0.01);
  EXPECT_NEAR(vmax - vmin, 10.22, 0.01);
  EXPECT_NEAR(vmin, 0.0, 1e-9);
  EXPECT_NEAR(hmin, -8.16, 0.01);
  // Polar order makes a simple polygon: its perimeter is close to a smooth 16 x 10 section's.
  const double per = PolylineLength(d.polygon, true);
  EXPECT_GT(per, 38.0);
  EXPECT_LT(per, 48.0);
  EXPECT_GT(PolygonArea(d.polygon), 120.0);
}

// A strip of crown that no point sees (a duct's shadow, 0.7 m of a 2 m-radius tube) is drawn in
// the DXF over each profile as a dashed polyline on layer UNSEEN: one piece per reported arc,
// as long as the arc along the curve.
TEST(Outputs, DxfDrawsTheUnseenArcsDashed) {
  tk::testing::TempDir dir;
  Alignment al{20.0, 40.0, 0.0, 0.0};
  SweepOptions so;
  so.along_step_m = 0.1;
  auto cloud = SweepTunnel(al, CircleProfile(2.0), so);
  constexpr double kHalfStrip_m = 0.35;
  tk::io::PointCloud shadowed;
  shadowed.origin = cloud.origin;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3d p = cloud.positions[i] + cloud.origin;
    if (std::abs(p.y()) < kHalfStrip_m && p.z() > 1.0) continue;
    shadowed.positions.push_back(cloud.positions[i]);
  }
  auto opts = FastOptions();
  opts.sections.mode = SpacingMode::kFixed;
  opts.sections.spacing_m = 5.0;
  const auto res = RunProfiles(shadowed, "shadowed", opts);
  ASSERT_FALSE(res.sections.empty());
  WriteProfilesDxf(dir / "p.dxf", res);
  // The DXF as (group code, value) pairs, then its polylines: layer and vertices.
  std::ifstream in(dir / "p.dxf");
  std::vector<std::pair<int, std::string>> groups;
  for (std::string code, value; std::getline(in, code) && std::getline(in, value);) groups.emplace_back(std::stoi(code), value);
  struct Line {
    std::string layer;
    std::vector<Eigen::Vector3d> vertices;
  };
  std::vector<Line> lines;
  bool dashed_type = false, unseen_layer_dashed = false;
  for (std::size_t k = 0; k + 1 < groups.size(); ++k) {
    if (groups[k] == std::make_pair(0, std::string("LTYPE")) && groups[k + 1].second == "DASHED") dashed_type = true;
    if (groups[k] == std::make_pair(0, std::string("LAYER")) && groups[k + 1].second == "UNSEEN") {
      for (std::size_t j = k + 2; j < groups.size() && groups[j].first != 0; ++j) {
        unseen_layer_dashed |= groups[j] == std::make_pair(6, std::string("DASHED"));
      }
    }
    if (groups[k] == std::make_pair(0, std::string("POLYLINE"))) lines.push_back({groups[k + 1].second, {}});
    if (groups[k] == std::make_pair(0, std::string("VERTEX"))) {
      Eigen::Vector3d v;
      for (std::size_t j = k + 2; j < groups.size() && groups[j].first != 0; ++j) {
        if (groups[j].first >= 10 && groups[j].first <= 30 && groups[j].first % 10 == 0) v[groups[j].first / 10 - 1] = std::stod(groups[j].second);
      }
      lines.back().vertices.push_back(v);
    }
  }
  EXPECT_TRUE(dashed_type);
  EXPECT_TRUE(unseen_layer_dashed);
  std::vector<const Line*> unseen;
  for (const auto& l : lines) if (l.layer == "UNSEEN") unseen.push_back(&l);
  std::size_t arcs = 0;
  for (const auto& s : res.sections) arcs += s.profile.unseen.size();
  EXPECT_EQ(arcs, res.sections.size());  // the strip, at every section
  ASSERT_EQ(unseen.size(), arcs);
  std::size_t k = 0;
  for (const auto& s : res.sections) {
    for (const auto& u : s.profile.unseen) {
      const Line& l = *unseen[k++];
      ASSERT_GE(l.vertices.size(), 3u);
      double length = 0;
      for (std::size_t v = 1; v < l.vertices.size(); ++v) length += (l.vertices[v] - l.vertices[v - 1]).norm();
      // The piece runs from the sample before the arc to the one after it: up to one sample
      // spacing longer at each end.
      const double sample_m = s.profile.perimeter_m / static_cast<double>(s.profile.curve.size());
      EXPECT_GE(length, u.length_m - 1e-6);
      EXPECT_LE(length, u.length_m + 2 * sample_m);
      for (const auto& v : l.vertices) EXPECT_LT(std::abs(v.y()), kHalfStrip_m + 2 * sample_m);
    }
  }
}

TEST(Outputs, DxfCsvAndCentrelineFiles) {
  tk::testing::TempDir dir;
  Alignment al{20.0, 40.0, 0.0, 0.0};
  SweepOptions so;
  so.along_step_m = 0.1;
  const auto cloud = SweepTunnel(al, CircleProfile(2.0), so);
  auto opts = FastOptions();
  opts.sections.mode = SpacingMode::kFixed;
  opts.sections.spacing_m = 5.0;
  opts.design = MakeDesignShape("circle", 4.0, 4.0);
  const auto res = RunProfiles(cloud, "c", opts);
  WriteProfilesDxf(dir / "p.dxf", res);
  WriteProfilesCsv(dir / "p.csv", res);
  WriteCentreline(dir / "c.csv", res);
  WriteCentreline(dir / "c.ply", res);
  WriteCentreline(dir / "c.dxf", res);
  const std::string dxf = tk::testing::ReadBytes(dir / "p.dxf");
  EXPECT_EQ(dxf.rfind("0\nSECTION\n2\nHEADER\n", 0), 0u);
  EXPECT_NE(dxf.find("AC1009"), std::string::npos);
  EXPECT_EQ(dxf.substr(dxf.size() - 6), "0\nEOF\n");
  std::size_t polylines = 0;
  for (std::size_t at = 0; (at = dxf.find("\nPOLYLINE\n", at)) != std::string::npos; ++at) ++polylines;
  EXPECT_EQ(polylines, 1 + 2 * res.sections.size());  // centreline, profiles, designs
  // The centreline CSV (s_m,x,y,z,curvature) reads back by its header names.
  const auto back = ReadPolyline3d(dir / "c.csv");
  ASSERT_GT(back.points.size(), 100u);
  const Eigen::Vector3d start = res.centreline.centreline.Point(0.0) + res.cloud.origin;
  EXPECT_LT((back.points.front() - start).norm(), 1e-3);
  ASSERT_EQ(back.chainages.size(), back.points.size());
  EXPECT_NEAR(back.chainages.back(), res.centreline.centreline.length(), 1e-3);
  EXPECT_EQ(ReadPolyline3d(dir / "c.ply").points.size(), back.points.size());
  // Headerless files are exactly x y z; a header must name x, y and z.
  {
    std::ofstream(dir / "four.csv") << "1 2 3 4\n5 6 7 8\n";
    std::ofstream(dir / "noz.csv") << "chainage_m,x,y,height_deg\n0,1,2,3\n1,2,3,4\n";
    std::ofstream(dir / "named.csv") << "chainage_m,x,y,z,heading_deg,curvature_1pm\n0,1,2,3,90,0\n1,2,3,4,90,0\n";
  }
  try {
    ReadPolyline3d(dir / "four.csv");
    FAIL();
  } catch (const tk::Error& e) {
    EXPECT_NE(std::string(e.what()).find("four.csv"), std::string::npos) << e.what();
  }
  try {
    ReadPolyline3d(dir / "noz.csv");
    FAIL();
  } catch (const tk::Error& e) {
    EXPECT_NE(std::string(e.what()).find("noz.csv"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("'z'"), std::string::npos) << e.what();
  }
  const auto named = ReadPolyline3d(dir / "named.csv");
  ASSERT_EQ(named.points.size(), 2u);
  EXPECT_EQ(named.points[1], Eigen::Vector3d(2, 3, 4));
  EXPECT_EQ(named.chainages[1], 1.0);
}

TEST(Design, SpecIsShapeWidthHeightOrAJsonFile) {
  const auto d = tk::tunnel::DesignFromSpec("horseshoe:5.5:4.8");
  double hmin = 1e9, hmax = -1e9, vmax = -1e9;
  for (const auto& p : d.polygon) {
    hmin = std::min(hmin, p.x());
    hmax = std::max(hmax, p.x());
    vmax = std::max(vmax, p.y());
  }
  EXPECT_NEAR(hmax - hmin, 5.5, 1e-6);
  EXPECT_NEAR(vmax, 4.8, 1e-6);
  EXPECT_THROW(tk::tunnel::DesignFromSpec("horseshoe:5.5"), tk::UsageError);
  EXPECT_THROW(tk::tunnel::DesignFromSpec("horseshoe:5.5:4.8m"), tk::UsageError);
  EXPECT_THROW(tk::tunnel::DesignFromSpec("horseshoe:5.5:4.8:0.5:1"), tk::UsageError);
  EXPECT_THROW(tk::tunnel::DesignFromSpec("missing.json"), tk::Error);
}

}  // namespace

namespace {

// A centreline keeps its own samples and kd-tree: copies and moves answer like the original, and a
// copy outlives the original.
TEST(Centreline, CopiesAndMovesProjectLikeTheOriginal) {
  std::vector<Eigen::Vector3d> polyline;
  for (int i = 0; i <= 40; ++i) {
    polyline.emplace_back(i * 0.5, 3.0 * std::sin(i * 0.05), 0.1 * i);
  }
  auto original = std::make_unique<tk::tunnel::Centreline>(tk::tunnel::Centreline::FromPolyline(polyline));
  const std::vector<Eigen::Vector3d> queries = {{1.0, 2.0, 0.5}, {10.0, -1.0, 2.0}, {19.0, 1.5, 3.5}};
  std::vector<double> want, want_d;
  for (const auto& q : queries) {
    double d = 0;
    want.push_back(original->Project(q, &d));
    want_d.push_back(d);
  }
  tk::tunnel::Centreline copy = *original;
  tk::tunnel::Centreline assigned;
  assigned = copy;
  tk::tunnel::Centreline moved = std::move(*original);
  original.reset();
  for (const tk::tunnel::Centreline* line : {&copy, &assigned, &moved}) {
    ASSERT_EQ(line->samples().size(), line->sample_chainages().size());
    for (std::size_t i = 0; i < queries.size(); ++i) {
      double d = 0;
      EXPECT_DOUBLE_EQ(line->Project(queries[i], &d), want[i]);
      EXPECT_DOUBLE_EQ(d, want_d[i]);
    }
  }
}

}  // namespace
