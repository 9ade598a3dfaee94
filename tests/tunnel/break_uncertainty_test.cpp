// The standard errors of the over- and under-break areas (BreakResult::*_area_se_m2) against the
// scatter of the areas over many noise draws of one wall.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "tk/core/random.hpp"
#include "tk/tunnel/design.hpp"
#include "tk/tunnel/section.hpp"

namespace {

using namespace tk::tunnel;

constexpr double kPi = 3.14159265358979323846;
constexpr double kRadius_m = 3.0;
constexpr double kNoise_m = 0.01;
constexpr int kDraws = 40;
// A standard error is right when the areas' scatter over the draws matches it. With 40 draws the
// sample standard deviation itself scatters by 1 / sqrt(2 * 39) = 11 %: 3 of that each way.
constexpr double kScatterRatioLow = 0.67, kScatterRatioHigh = 1.33;

// A rough round wall (two undulations of 2 and 1 cm), one point every `spacing_m` of it with
// Gaussian range noise; `along_m`: each point's distance from the section plane, spread evenly
// over a 0.3 m slab, for the triangle weights of the fit.
struct NoisyWall {
  std::vector<Eigen::Vector2d> points;
  std::vector<double> along_m;
};

double WallRadius(double a) { return kRadius_m + 0.02 * std::sin(7 * a) + 0.01 * std::sin(19 * a + 1); }

NoisyWall DrawWall(double spacing_m, std::uint64_t seed) {
  tk::core::Rng rng(seed);
  NoisyWall w;
  const int count = static_cast<int>(std::round(2 * kPi * kRadius_m / spacing_m));
  for (int i = 0; i < count; ++i) {
    const double a = 2 * kPi * (i + rng.Uniform(0.0, 1.0)) / count;
    const double r = WallRadius(a) + rng.Normal(0, kNoise_m);
    w.points.push_back(r * Eigen::Vector2d(std::cos(a), std::sin(a)));
    w.along_m.push_back(rng.Uniform(-0.15, 0.15));
  }
  return w;
}

struct Scatter {
  double over_sd = 0, under_sd = 0, over_se = 0, under_se = 0;
};

// Over the draws: the standard deviation of each area and the mean of its reported error.
Scatter MeasureScatter(double spacing_m, double design_radius_m, bool weighted) {
  SectionFrame frame;
  frame.right = Eigen::Vector3d::UnitY();
  frame.up = Eigen::Vector3d::UnitZ();
  const auto design = MakeDesignShape("circle", 2 * design_radius_m, 2 * design_radius_m);
  const Eigen::Vector2d origin(0, -design_radius_m);
  std::vector<double> over, under;
  Scatter s;
  for (int d = 0; d < kDraws; ++d) {
    const NoisyWall w = DrawWall(spacing_m, 100 + static_cast<std::uint64_t>(d));
    const Profile p = FitProfile(frame, w.points, ProfileFitOptions{}, false,
                                 weighted ? w.along_m : std::vector<double>{});
    const BreakResult b = CompareWithDesign(p, design, origin, 12);
    over.push_back(b.over_area_m2);
    under.push_back(b.under_area_m2);
    s.over_se += b.over_area_se_m2 / kDraws;
    s.under_se += b.under_area_se_m2 / kDraws;
  }
  auto sd = [](const std::vector<double>& v) {
    double mean = 0, sum2 = 0;
    for (double x : v) mean += x / static_cast<double>(v.size());
    for (double x : v) sum2 += (x - mean) * (x - mean);
    return std::sqrt(sum2 / static_cast<double>(v.size() - 1));
  };
  s.over_sd = sd(over);
  s.under_sd = sd(under);
  return s;
}

// Three walls: points every 1 cm against a design on the mean wall (over and under alternate in
// runs of 0.1-0.6 m), the same at 4 cm spacing with the triangle weights of a 0.3 m slab, and a
// design 2.5 cm outside (the over-break in caps of a few centimetres, shorter than the spline's
// knots: the widened window).
TEST(BreakUncertainty, StandardErrorsMatchTheScatterOverNoiseDraws) {
  struct Case {
    const char* name;
    double spacing_m, design_radius_m;
    bool weighted;
  };
  for (const Case& c : {Case{"1 cm, design on the wall", 0.01, kRadius_m, false},
                        Case{"4 cm, triangle weights", 0.04, kRadius_m, true},
                        Case{"1 cm, design 2.5 cm outside", 0.01, kRadius_m + 0.025, false}}) {
    SCOPED_TRACE(c.name);
    const Scatter s = MeasureScatter(c.spacing_m, c.design_radius_m, c.weighted);
    std::printf("%s: over sd %.5f se %.5f (%.2f), under sd %.5f se %.5f (%.2f) m^2\n", c.name, s.over_sd,
                s.over_se, s.over_sd / s.over_se, s.under_sd, s.under_se, s.under_sd / s.under_se);
    EXPECT_GT(s.over_sd / s.over_se, kScatterRatioLow);
    EXPECT_LT(s.over_sd / s.over_se, kScatterRatioHigh);
    EXPECT_GT(s.under_sd / s.under_se, kScatterRatioLow);
    EXPECT_LT(s.under_sd / s.under_se, kScatterRatioHigh);
  }
}

// No noise, no error: a wall sampled exactly gives a standard error near zero.
TEST(BreakUncertainty, ExactWallHasNoNoiseError) {
  SectionFrame frame;
  std::vector<Eigen::Vector2d> pts;
  for (int i = 0; i < 2000; ++i) {
    const double a = 2 * kPi * (i + 0.5) / 2000;
    pts.push_back(kRadius_m * Eigen::Vector2d(std::cos(a), std::sin(a)));
  }
  const Profile p = FitProfile(frame, pts, ProfileFitOptions{});
  const BreakResult b =
      CompareWithDesign(p, MakeDesignShape("circle", 6.1, 6.1), Eigen::Vector2d(0, -3.05), 12);
  EXPECT_GT(b.under_area_m2, 0.9);
  EXPECT_LT(b.under_area_se_m2, 1e-3 * b.under_area_m2);
  EXPECT_EQ(b.over_area_se_m2, 0.0);
}

}  // namespace
