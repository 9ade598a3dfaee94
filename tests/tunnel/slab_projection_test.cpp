// ProjectSlab: a slab's points moved to the section plane along the wall's gradient.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "tk/core/error.hpp"
#include "tk/core/random.hpp"
#include "tk/tunnel/slab_projection.hpp"

namespace {

using tk::tunnel::AlongAxis;
using tk::tunnel::ProjectSlab;
using tk::tunnel::SectionFrame;

constexpr double kPi = 3.14159265358979323846;
constexpr double kRadius = 2.5;

// A circular wall about the axis (x along the tunnel, so the section frame's normal), sampled at
// random over a 0.3 m slab with 1 cm of radial noise; `extra(s)` is added to the radius at the
// signed distance s from the plane.
template <class F>
std::vector<Eigen::Vector3d> Slab(F extra, std::uint64_t seed, int count = 6000,
                                  double noise_m = 0.01) {
  tk::core::Rng rng(seed);
  std::vector<Eigen::Vector3d> out;
  for (int i = 0; i < count; ++i) {
    const double s = rng.Uniform(-0.15, 0.15), a = rng.Uniform(0, 2 * kPi);
    const double r = kRadius + extra(s) + rng.Normal(0, noise_m);
    out.push_back({s, -r * std::cos(a), r * std::sin(a)});  // right = -y, up = z
  }
  return out;
}

SectionFrame Frame() {
  SectionFrame f;
  f.normal = Eigen::Vector3d::UnitX();
  f.right = -Eigen::Vector3d::UnitY();
  f.up = Eigen::Vector3d::UnitZ();
  return f;
}

double MeanRadius(const std::vector<Eigen::Vector2d>& points) {
  double sum = 0;
  for (const auto& p : points) sum += p.norm();
  return sum / static_cast<double>(points.size());
}

// The lookout step of a drill-and-blast round on the station: behind the plane the wall comes
// back from 5 cm outside over 0.2 m (slope 0.25), ahead of it the new round starts on the line.
TEST(SlabProjection, HingeUndoesAStepAtTheStation) {
  const auto slab = Slab([](double s) { return s < 0 ? std::min(0.05, -0.25 * s) : 0.0; }, 3);
  const double plain = MeanRadius(ProjectSlab(Frame(), slab, AlongAxis::kNone).points) - kRadius;
  const double hinge = MeanRadius(ProjectSlab(Frame(), slab, AlongAxis::kHinge).points) - kRadius;
  EXPECT_GT(plain, 0.008);  // the plain slab sees the step: ~1.4 cm outside
  EXPECT_LT(std::abs(hinge), 0.001);
}

// The same step on a slab of 1000 points (12 sectors of 80), the density of a section subsampled
// at 5 cm: the kink, pooled over the sectors within 30 deg, still takes the step out.
TEST(SlabProjection, HingeUndoesAStepOnASparseSlab) {
  const auto slab = Slab([](double s) { return s < 0 ? std::min(0.05, -0.25 * s) : 0.0; }, 6, 1000);
  const double plain = MeanRadius(ProjectSlab(Frame(), slab, AlongAxis::kNone).points) - kRadius;
  const double hinge = MeanRadius(ProjectSlab(Frame(), slab, AlongAxis::kHinge).points) - kRadius;
  EXPECT_GT(plain, 0.008);
  EXPECT_LT(std::abs(hinge), 0.002);
}

// A wall curved along the axis (r = R + c s^2, c = 2 per metre, as the decimetre roughness of a
// blasted wall): the slab's plain mean lies c h^2 / 3 = 1.5 cm outside the wall at the plane
// (h = 0.15 m), the triangle weights 1 - |s| / h halve that (c h^2 / 6 = 7.5 mm).
TEST(SlabProjection, TriangleWeightsHalveTheAveragingOfACurvedWall) {
  const auto slab = Slab([](double s) { return 2.0 * s * s; }, 7);
  const auto projected = ProjectSlab(Frame(), slab, AlongAxis::kNone);
  tk::tunnel::ProfileFitOptions o;
  auto mean_radius = [&](tk::tunnel::AlongWeight w) {
    o.along_weight = w;
    const auto p = tk::tunnel::FitProfile(Frame(), projected.points, o, false, projected.along_m);
    double sum = 0;
    for (const auto& q : p.curve) sum += q.norm();
    return sum / static_cast<double>(p.curve.size()) - kRadius;
  };
  EXPECT_NEAR(mean_radius(tk::tunnel::AlongWeight::kUniform), 0.015, 0.001);
  EXPECT_NEAR(mean_radius(tk::tunnel::AlongWeight::kTriangle), 0.0075, 0.001);
}

double RadiusSpread(const std::vector<Eigen::Vector2d>& points) {
  const double mean = MeanRadius(points);
  double sum = 0;
  for (const auto& p : points) sum += (p.norm() - mean) * (p.norm() - mean);
  return std::sqrt(sum / static_cast<double>(points.size()));
}

// A ramp through the whole slab at the lookout's slope (0.25): both put the profile at the wall
// on the plane (the slab is symmetric about it), the hinge also takes the ramp out of the spread
// (0.25 x 0.3 m / sqrt(12) = 2.2 cm on top of the 1 cm noise). A gentler ramp, 0.1, stands less
// than 4 standard errors out of the noise in sectors of 80 points and is left in.
TEST(SlabProjection, HingeTakesARampOutOfTheSpread) {
  const auto slab = Slab([](double s) { return 0.25 * (s + 0.15); }, 4);
  const auto plain = ProjectSlab(Frame(), slab, AlongAxis::kNone).points;
  const auto hinge = ProjectSlab(Frame(), slab, AlongAxis::kHinge).points;
  EXPECT_NEAR(MeanRadius(plain) - kRadius, 0.0375, 0.001);
  EXPECT_NEAR(MeanRadius(hinge) - kRadius, 0.0375, 0.001);
  EXPECT_GT(RadiusSpread(plain), 0.02);
  EXPECT_LT(RadiusSpread(hinge), 0.0105);
}

// A wall that does not change along the axis: every fitted slope is noise, none is significant,
// so the points are those of the plain projection.
TEST(SlabProjection, WallWithoutGradientIsLeftAsItIs) {
  const auto slab = Slab([](double) { return 0.0; }, 5);
  const auto plain = ProjectSlab(Frame(), slab, AlongAxis::kNone).points;
  const auto hinge = ProjectSlab(Frame(), slab, AlongAxis::kHinge).points;
  ASSERT_EQ(plain.size(), hinge.size());
  double worst = 0;
  for (std::size_t i = 0; i < plain.size(); ++i) worst = std::max(worst, (plain[i] - hinge[i]).norm());
  EXPECT_LT(worst, 1e-12);
}

TEST(SlabProjection, NamesRoundTripAndUnknownIsAUsageError) {
  EXPECT_EQ(tk::tunnel::AlongWeightFromName("triangle"), tk::tunnel::AlongWeight::kTriangle);
  EXPECT_EQ(tk::tunnel::AlongWeightFromName("uniform"), tk::tunnel::AlongWeight::kUniform);
  EXPECT_STREQ(tk::tunnel::AlongWeightName(tk::tunnel::AlongWeight::kTriangle), "triangle");
  EXPECT_THROW(tk::tunnel::AlongWeightFromName("box"), tk::UsageError);
  EXPECT_EQ(tk::tunnel::AlongAxisFromName("hinge"), AlongAxis::kHinge);
  EXPECT_EQ(tk::tunnel::AlongAxisFromName("none"), AlongAxis::kNone);
  EXPECT_STREQ(tk::tunnel::AlongAxisName(AlongAxis::kHinge), "hinge");
  EXPECT_THROW(tk::tunnel::AlongAxisFromName("linear"), tk::UsageError);
}

}  // namespace
