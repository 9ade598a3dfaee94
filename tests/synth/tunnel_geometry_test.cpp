// Geometry of the synthetic tunnel: alignment, design profiles, section shapes, rough wall.
#include <gtest/gtest.h>

#include <cmath>

#include "tk/core/error.hpp"
#include "tk/core/random.hpp"
#include "tk/synth/section_shape.hpp"
#include "tk/synth/tunnel_centreline.hpp"
#include "tk/synth/tunnel_profile.hpp"
#include "tk/synth/tunnel_scene.hpp"

namespace tk::synth {
namespace {

constexpr double kPi = 3.14159265358979323846;
// Closed-form geometry is compared at rounding level.
constexpr double kExact = 1e-9;

Centreline TestAlignment() {
  return Centreline({CentrelineSegment::Parse("straight:10"), CentrelineSegment::Parse("left:20:90"),
                     CentrelineSegment::Parse("right:30:45"), CentrelineSegment::Parse("straight:5")},
                    Eigen::Vector3d(1.0, 2.0, 3.0), 0.0);
}

TEST(Centreline, ArcsEndWhereClosedFormSays) {
  const Centreline c = TestAlignment();
  EXPECT_NEAR(c.length(), 10.0 + 20.0 * kPi / 2.0 + 30.0 * kPi / 4.0 + 5.0, kExact);
  // After the straight and a 90 degree left turn of radius 20 the heading is north.
  const double s1 = 10.0 + 20.0 * kPi / 2.0;
  const AlignmentPose p = c.PoseAt(s1);
  EXPECT_NEAR(p.position.x(), 1.0 + 10.0 + 20.0, kExact);
  EXPECT_NEAR(p.position.y(), 2.0 + 20.0, kExact);
  EXPECT_NEAR(p.heading_rad, kPi / 2.0, kExact);
  EXPECT_NEAR(c.PoseAt(s1 + 1.0).curvature, -1.0 / 30.0, kExact);
  EXPECT_NEAR(c.PoseAt(c.length()).heading_rad, kPi / 4.0, kExact);
}

TEST(Centreline, CurvilinearRoundTrip) {
  const Centreline c = TestAlignment();
  core::Rng rng(5);
  for (int i = 0; i < 2000; ++i) {
    const double s = rng.Uniform(0.0, c.length());
    const double h = rng.Uniform(-4.0, 4.0);
    const double v = rng.Uniform(0.0, 5.0);
    const Eigen::Vector3d back = c.FromWorld(c.ToWorld(s, h, v));
    ASSERT_NEAR(back.x(), s, 1e-7) << "s=" << s << " h=" << h;
    ASSERT_NEAR(back.y(), h, 1e-7);
    ASSERT_NEAR(back.z(), v, kExact);
  }
}

TEST(Centreline, BadSegmentsAreUsageErrors) {
  EXPECT_THROW(CentrelineSegment::Parse("curve:10"), UsageError);
  EXPECT_THROW(CentrelineSegment::Parse("straight:-5"), UsageError);
  EXPECT_THROW(CentrelineSegment::Parse("left:20"), UsageError);
  EXPECT_THROW(CentrelineSegment::Parse("left:20:abc"), UsageError);
}

class ProfileTest : public ::testing::TestWithParam<ProfileOptions> {};

TEST_P(ProfileTest, BoundaryIsClosedConvexAndConsistent) {
  const DesignProfile profile(GetParam());
  // Closed and continuous: consecutive pieces meet.
  const auto& pieces = profile.pieces();
  for (std::size_t i = 0; i < pieces.size(); ++i) {
    const auto& next = pieces[(i + 1) % pieces.size()];
    EXPECT_NEAR((pieces[i].b - next.a).norm(), 0.0, 1e-9) << "piece " << i;
  }
  // The floor is at v = 0 and the crown at the height.
  double top = -1.0;
  for (int i = 0; i < 2000; ++i) {
    const ProfilePoint p = profile.At(profile.perimeter() * i / 2000.0);
    top = std::max(top, p.point.y());
    EXPECT_GE(p.point.y(), -kExact);
    if (p.floor) {
      EXPECT_NEAR(p.point.y(), 0.0, kExact);
    }
    // Convex: the centre lies on the inner side of every tangent.
    EXPECT_GT((profile.centre() - p.point).dot(p.inward), 0.0);
    // Closest() finds the point back with zero distance; offsets along the normal keep their sign.
    const ProfileClosest on = profile.Closest(p.point);
    EXPECT_NEAR(on.signed_distance, 0.0, 1e-9);
    EXPECT_NEAR(profile.Closest(p.point - 0.05 * p.inward).signed_distance, 0.05, 1e-9);
    // Inside, a corner's other side can be nearer than the offset.
    const double inside = profile.Closest(p.point + 0.05 * p.inward).signed_distance;
    EXPECT_LT(inside, 0.0);
    EXPECT_GE(inside, -0.05 - 1e-9);
  }
  EXPECT_NEAR(top, GetParam().height_m, 1e-5);
  // Polar rays hit the boundary at their own angle.
  for (int a = 0; a < 360; a += 7) {
    const double angle = a * kPi / 180.0;
    const Eigen::Vector2d d = profile.At(profile.RayHitU(angle)).point - profile.centre();
    EXPECT_NEAR(std::remainder(std::atan2(d.y(), d.x()) - angle, 2 * kPi), 0.0, 1e-9) << a;
  }
}

ProfileOptions Shape(ProfileShape shape, double w, double h, double rise = 1.5) {
  ProfileOptions o;
  o.shape = shape;
  o.width_m = w;
  o.height_m = h;
  o.arch_rise_m = rise;
  return o;
}

INSTANTIATE_TEST_SUITE_P(Shapes, ProfileTest,
                         ::testing::Values(Shape(ProfileShape::kHorseshoe, 5.5, 4.8),
                                           Shape(ProfileShape::kArched, 4.0, 3.8, 1.2),
                                           Shape(ProfileShape::kArched, 6.0, 5.0, 3.0),
                                           Shape(ProfileShape::kRectangular, 4.0, 3.5),
                                           Shape(ProfileShape::kCircular, 5.0, 4.2)));

TEST(Profile, PerimetersMatchClosedForms) {
  EXPECT_NEAR(DesignProfile(Shape(ProfileShape::kRectangular, 4.0, 3.5)).perimeter(), 15.0, kExact);
  // Semicircular arch on 2 m walls: 2 walls + floor + half circle.
  EXPECT_NEAR(DesignProfile(Shape(ProfileShape::kArched, 4.0, 4.0, 2.0)).perimeter(),
              2 * 2.0 + 4.0 + kPi * 2.0, kExact);
  // Circle of radius 2.5 cut by a chord 0.8 m below its centre.
  const double r = 2.5;
  const double c = 0.8;
  const double half = std::sqrt(r * r - c * c);
  const double missing = 2.0 * std::atan2(half, c) * r;
  EXPECT_NEAR(DesignProfile(Shape(ProfileShape::kCircular, 5.0, r + c)).perimeter(),
              2 * kPi * r - missing + 2 * half, kExact);
  EXPECT_THROW(DesignProfile(Shape(ProfileShape::kCircular, 5.0, 2.0)), UsageError);
  EXPECT_THROW(DesignProfile(Shape(ProfileShape::kHorseshoe, 5.0, 9.0)), UsageError);
}

// Brute force: does the segment pass through the interior, by dense sampling.
bool SampledHit(const SectionShape& shape, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  for (int i = 1; i < 4000; ++i) {
    if (shape.Contains(a + (b - a) * (i / 4000.0))) return true;
  }
  return false;
}

TEST(SectionShape, SegmentHitsAgreesWithSampling) {
  const std::vector<SectionShape> shapes = {
      SectionShape::Circle({0.3, 0.2}, 0.5),
      SectionShape::Box(-0.4, -0.2, 0.6, 0.3),
      SectionShape::Polygon({{0, 0}, {1, 0.2}, {0.8, 0.9}, {-0.1, 0.6}}),
      SectionShape::AnnularSector({0.0, 0.0}, 0.6, 0.9, 0.3, 2.4)};
  core::Rng rng(11);
  for (const auto& shape : shapes) {
    int hits = 0;
    int disagreements = 0;
    for (int i = 0; i < 3000; ++i) {
      const Eigen::Vector2d a(rng.Uniform(-1.5, 1.5), rng.Uniform(-1.5, 1.5));
      const Eigen::Vector2d b(rng.Uniform(-1.5, 1.5), rng.Uniform(-1.5, 1.5));
      const bool exact = shape.SegmentHits(a, b);
      const bool sampled = SampledHit(shape, a, b);
      // Sampling can only miss grazing chords shorter than its step.
      if (sampled) {
        ASSERT_TRUE(exact) << "kind " << static_cast<int>(shape.kind()) << " i " << i;
      }
      disagreements += exact != sampled;
      hits += exact;
    }
    EXPECT_GT(hits, 100);
    EXPECT_LE(disagreements, 3);
    // Boundary points: on the boundary (distance 0) with the outward normal pointing out.
    for (int i = 0; i < 200; ++i) {
      const BoundaryPoint p = shape.BoundaryAt(shape.perimeter() * (i + 0.5) / 200.0);
      EXPECT_NEAR(shape.SignedDistance(p.point), 0.0, 1e-9);
      EXPECT_FALSE(shape.Contains(p.point + 1e-4 * p.outward)) << i;
      EXPECT_TRUE(shape.Contains(p.point - 1e-4 * p.outward)) << i;
    }
  }
}

TEST(TunnelScene, RoughWallStatisticsAndProfiles) {
  TunnelOptions options;
  options.segments = {"straight:30", "left:25:40"};
  const TunnelScene scene(options, 3);
  // RMS of the roughness on the walls, away from lookouts and pockets, is the option value.
  TunnelOptions smooth = options;
  smooth.lookout_m = 0.0;
  smooth.overbreak_per_100m = 0.0;
  const TunnelScene plain(smooth, 3);
  const auto& j = plain.profile().floor_wall_junctions();
  double sum2 = 0.0;
  int n = 0;
  for (int i = 0; i < 200; ++i) {
    for (int k = 0; k < 50; ++k) {
      const double u = j[0] + 0.5 + (j[1] - j[0] - 1.0) * k / 50.0;
      const double rho = plain.Roughness(0.23 * i, u);
      sum2 += rho * rho;
      ++n;
    }
  }
  // The normalisation uses another grid: agree within 15 %.
  EXPECT_NEAR(std::sqrt(sum2 / n), options.roughness_m, 0.15 * options.roughness_m);
  // The wall profile point lies on the rough wall at the asked angle.
  for (double s : {0.0, 12.5, 41.0}) {
    for (int a = 0; a < 360; a += 10) {
      const double angle = a * kPi / 180.0;
      Eigen::Vector2d q;
      const double radius = scene.WallRadius(s, angle, &q);
      const Eigen::Vector2d d = q - scene.profile().centre();
      EXPECT_NEAR(d.norm(), radius, kExact);
      EXPECT_NEAR(std::remainder(std::atan2(d.y(), d.x()) - angle, 2 * kPi), 0.0, 1e-9);
      EXPECT_NEAR(scene.WallOffset(s, q), 0.0, 1e-6) << s << " " << a;
    }
  }
}

TEST(TunnelScene, BadOptionsAreUsageErrors) {
  TunnelOptions options;
  options.segments = {"straight:30", "left:3:40"};  // tighter than the section
  EXPECT_THROW(TunnelScene(options, 1), UsageError);
  options.segments = {"straight:30"};
  options.scanner_offset_m = 3.0;  // outside the section
  EXPECT_THROW(TunnelScene(options, 1), UsageError);
  options.scanner_offset_m = -1.0;  // straight into the cart on the track
  options.scanner_height_m = 1.0;
  options.scanner_meander_m = 0.0;
  EXPECT_THROW(TunnelScene(options, 1), UsageError);
}

}  // namespace
}  // namespace tk::synth
