// Normals, entropy threshold, region growing and region entropy on a plane with a pipe above it.
#include <gtest/gtest.h>

#include <cmath>

#include "tk/core/random.hpp"
#include "tk/fusion/regiongrow.hpp"

namespace tk::fusion {
namespace {

constexpr double kPi = 3.14159265358979323846;

// A 3 m x 3 m floor (5 cm grid, 3 mm noise) and a half pipe of radius 0.3 m at 1 m height.
std::vector<Eigen::Vector3d> PlaneAndPipe(std::size_t* plane_points) {
  core::Rng rng(4);
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < 60; ++i) {
    for (int j = 0; j < 60; ++j) pts.emplace_back(i * 0.05, j * 0.05, rng.Normal(0.0, 0.003));
  }
  *plane_points = pts.size();
  for (int i = 0; i < 60; ++i) {
    for (int k = 0; k < 40; ++k) {
      const double a = kPi * (k + 0.5) / 40.0;  // the lower half, seen from the floor
      const double r = 0.3 + rng.Normal(0.0, 0.003);
      pts.emplace_back(i * 0.05, 1.5 + r * std::cos(a), 1.0 - r * std::sin(a));
    }
  }
  return pts;
}

// Growing at the entropy threshold alone breaks the pipe into strips of nearly one normal (none a
// feature); the plane merging then groups what is off the plane into one object.
TEST(RegionGrow, PlaneIsFlatAndThePipeIsAFeature) {
  std::size_t n_plane = 0;
  const auto pts = PlaneAndPipe(&n_plane);
  RegionGrowOptions o;
  const NormalField f = EstimateNormals(pts, o.normal_neighbours, o.grow_neighbours);
  double worst = 0.0;
  for (std::size_t i = 0; i < n_plane; ++i) {
    const int x = static_cast<int>(i / 60), y = static_cast<int>(i % 60);
    if (x < 5 || x > 54 || y < 5 || y > 54) continue;  // away from the border
    worst = std::max(worst, std::acos(std::min(1.0f, std::abs(f.normals[i].z()))) * 180.0 / kPi);
  }
  EXPECT_LT(worst, 3.0);
  const EntropyCurve curve = EntropyThreshold(f, o);
  ASSERT_FALSE(curve.h_total.empty());
  EXPECT_GT(curve.best_deg, o.min_angle_deg);
  EXPECT_LT(curve.best_deg, o.max_angle_deg);
  const Regions r = MergeIntoPlanes(pts, f, GrowRegions(f, curve.best_deg, o), o);
  // Most plane points in one region of entropy < 0.3; most pipe points in feature regions.
  std::size_t plane_feature = 0, pipe_feature = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const bool feat = r.label[i] >= 0 && r.feature[static_cast<std::size_t>(r.label[i])];
    (i < n_plane ? plane_feature : pipe_feature) += feat;
  }
  EXPECT_LT(plane_feature, n_plane / 20) << "threshold " << curve.best_deg;
  EXPECT_GT(pipe_feature, 9 * (pts.size() - n_plane) / 10) << "threshold " << curve.best_deg;
}

TEST(RegionGrow, RegionEntropyOfAPlaneIsZeroAndOfAHalfPipeHigh) {
  std::vector<Eigen::Vector3f> plane(500, Eigen::Vector3f::UnitZ());
  EXPECT_NEAR(RegionEntropy(plane, 10.0), 0.0, 1e-12);
  std::vector<Eigen::Vector3f> pipe;
  for (int k = 0; k < 180; ++k) pipe.emplace_back(std::cos(k * kPi / 180.0), 0.0f, std::sin(k * kPi / 180.0));
  EXPECT_GT(RegionEntropy(pipe, 10.0), 2.5);  // uniform over 9 bins: log2 9 = 3.17
}

TEST(RegionGrow, InterpolatedSurfaceFollowsThePoints) {
  std::size_t n_plane = 0;
  auto pts = PlaneAndPipe(&n_plane);
  std::vector<Eigen::Vector3d> pipe(pts.begin() + static_cast<std::ptrdiff_t>(n_plane), pts.end());
  const io::TriangleMesh m = InterpolateSurface(pipe, 0.05);
  ASSERT_GT(m.faces.size(), 500u);
  double worst = 0.0;
  for (const auto& v : m.vertices.positions) {
    const double r = std::hypot(v.y() - 1.5, v.z() - 1.0);
    worst = std::max(worst, std::abs(r - 0.3));
  }
  EXPECT_LT(worst, 0.06);  // a height field over the pipe's PCA plane, steep at its sides
}

}  // namespace
}  // namespace tk::fusion
