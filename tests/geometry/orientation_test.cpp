#include "tk/geometry/orientation.hpp"

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>

#include "tk/core/error.hpp"
#include "tk/core/random.hpp"

namespace tk::geometry {
namespace {

constexpr double kAngleTolerance = 1e-9;  // degrees; exact formulas

TEST(Orientation, KnownPlanes) {
  // A plane dipping 30 degrees towards the east: its upward normal leans east.
  const double s = std::sin(30 * M_PI / 180), c = std::cos(30 * M_PI / 180);
  auto o = OrientationFromNormal({s, 0, c});
  EXPECT_NEAR(o.dip_deg, 30, kAngleTolerance);
  EXPECT_NEAR(o.dip_direction_deg, 90, kAngleTolerance);
  o = OrientationFromNormal({-s, 0, -c});  // the same plane, the other normal
  EXPECT_NEAR(o.dip_deg, 30, kAngleTolerance);
  EXPECT_NEAR(o.dip_direction_deg, 90, kAngleTolerance);
  o = OrientationFromNormal({0, -1, 0});  // vertical plane striking east-west
  EXPECT_NEAR(o.dip_deg, 90, kAngleTolerance);
  EXPECT_NEAR(o.dip_direction_deg, 180, kAngleTolerance);
  o = OrientationFromNormal({0, 0, 5});
  EXPECT_NEAR(o.dip_deg, 0, kAngleTolerance);
}

TEST(Orientation, RoundTripAndQuadrantRuleAgreeWithAtan2) {
  core::Rng rng(11);
  for (int i = 0; i < 10000; ++i) {
    const Orientation o{rng.Uniform(0.5, 89.5), rng.Uniform(0, 360)};
    const Eigen::Vector3d n = NormalFromOrientation(o);
    const Orientation back = OrientationFromNormal(n);
    EXPECT_NEAR(back.dip_deg, o.dip_deg, 1e-9);
    EXPECT_NEAR(back.dip_direction_deg, o.dip_direction_deg, 1e-8);
    EXPECT_NEAR(DipDirectionByQuadrantRule(n.x(), n.y()), o.dip_direction_deg, 1e-8);
  }
}

TEST(LevelFrame, UpNorthAndAzimuth) {
  // A model with y up and -z north (a common SfM outcome).
  const auto f = FrameFromUpNorth({0, 1, 0}, {0, 0.1, -1});
  EXPECT_TRUE((f.enu_from_model * Eigen::Vector3d(0, 1, 0)).isApprox(Eigen::Vector3d::UnitZ()));
  EXPECT_TRUE((f.enu_from_model * Eigen::Vector3d(0, 0, -1)).isApprox(Eigen::Vector3d::UnitY()));
  EXPECT_NEAR(f.enu_from_model.determinant(), 1.0, 1e-12);
  // Drive direction at azimuth 90 (east): model y is east, model x (right) is south.
  const auto t = FrameFromTunnelAzimuth(90);
  EXPECT_TRUE((t.enu_from_model * Eigen::Vector3d::UnitY()).isApprox(Eigen::Vector3d::UnitX()));
  EXPECT_TRUE(
      (t.enu_from_model * Eigen::Vector3d::UnitX()).isApprox(Eigen::Vector3d(0, -1, 0), 1e-12));
  EXPECT_THROW(FrameFromUpNorth({0, 0, 1}, {0, 0, 2}), tk::UsageError);
  EXPECT_FALSE(ModelFrame().georeferenced);
}

}  // namespace
}  // namespace tk::geometry
