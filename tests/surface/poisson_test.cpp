// Screened Poisson reconstruction against analytic surfaces, mesh topology, trimming and normals.
#include "tk/surface/poisson.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include <Eigen/Geometry>

#include <algorithm>

#include "tk/core/error.hpp"
#include "tk/core/parallel.hpp"
#include "tk/geometry/point_index.hpp"
#include "tk/surface/normals.hpp"
#include "test_clouds.hpp"

namespace tk::surface {
namespace {

using testing::Cloud;

// Accuracy bars in units of the finest cell h. Marching cubes interpolates linearly along cell
// edges, which on a surface of curvature radius R errs by about h^2 / (8 R) (0.004 h for the
// unit sphere at depth 6), and the Galerkin solution of the B-spline basis is accurate to a
// small fraction of h: the mean must stay under a tenth of a cell, and no vertex may be half a
// cell off (it would then sit in the wrong cell).
constexpr double kMeanErrorCells = 0.1;
constexpr double kMaxErrorCells = 0.5;

struct Errors {
  double mean = 0, max = 0;
  std::size_t count = 0;
};
template <typename Dist, typename Keep>
Errors Measure(const io::TriangleMesh& mesh, Dist dist, Keep keep) {
  Errors e;
  for (const auto& v : mesh.vertices.positions) {
    if (!keep(v)) continue;
    const double d = dist(v);
    e.mean += d;
    e.max = std::max(e.max, d);
    ++e.count;
  }
  if (e.count) e.mean /= static_cast<double>(e.count);
  return e;
}

// Within the error bars of its finest cell, watertight, manifold, genus 0.
void ExpectAccurateClosedSphere(const PoissonResult& r) {
  const double h = r.finest_cell;
  const Errors e = Measure(r.mesh, testing::SphereDistance, [](const Eigen::Vector3d&) { return true; });
  EXPECT_GT(e.count, 1000u);
  EXPECT_LT(e.mean, kMeanErrorCells * h) << "mean " << e.mean << " cell " << h;
  EXPECT_LT(e.max, kMaxErrorCells * h) << "max " << e.max << " cell " << h;
  const MeshCheck m = CheckMesh(r.mesh);
  EXPECT_TRUE(m.watertight);
  EXPECT_TRUE(m.manifold);
  EXPECT_EQ(m.euler_characteristic, 2);
}

TEST(Poisson, SphereIsAccurateClosedAndManifold) {
  core::SetThreadCount(2);
  const Cloud c = testing::Sphere(20000, 1);
  PoissonOptions o;
  o.depth = 6;
  const PoissonResult r = ReconstructPoisson(c.points, c.normals, o, nullptr);
  ExpectAccurateClosedSphere(r);
  EXPECT_EQ(CheckMesh(r.mesh).components, 1u);
  // Faces counter-clockwise seen from outside: the signed volume is the ball's.
  double volume = 0;
  const auto& P = r.mesh.vertices.positions;
  for (const auto& f : r.mesh.faces) volume += P[f[0]].dot(P[f[1]].cross(P[f[2]])) / 6;
  EXPECT_NEAR(volume, 4.0 / 3.0 * M_PI, 0.01 * 4.0 / 3.0 * M_PI);
  // Octree: every depth reports its nodes, and the solve converged at every depth.
  ASSERT_EQ(r.levels.size(), 5u);
  for (const auto& l : r.levels) {
    EXPECT_GT(l.nodes, 0u);
    EXPECT_LE(l.final_residual, o.tolerance * l.initial_residual * 1.0000001 + 1e-300)
        << "depth " << l.depth;
  }
}

TEST(Poisson, FinestDepthFollowsTheSamplingDensity) {
  core::SetThreadCount(2);
  // 3000 samples on the unit sphere: sigma = 3000 / (4 pi) per unit area. On a uniformly
  // sampled surface the kernel density of a sample is ~0.55 sigma h^2 at a kernel cell h, so the
  // normals are splatted at depth log4(0.55 sigma S^2 / samples_per_node) for a cube of side S,
  // 4.4 here (the deepest sample up to half a depth more, by the fluctuation of the random
  // sampling): the tree stops at depth 5 whatever finer depth is asked for.
  const Cloud c = testing::Sphere(3000, 3);
  PoissonOptions o;
  o.depth = 9;
  const PoissonResult fine = ReconstructPoisson(c.points, c.normals, o, nullptr);
  const double sigma = 3000 / (4 * M_PI);
  const double splat = std::log(0.55 * sigma * fine.cube_side * fine.cube_side / o.samples_per_node) / std::log(4.0);
  ASSERT_GT(splat, 4.0);
  ASSERT_LT(splat, 4.5);
  EXPECT_EQ(fine.depth, 5);
  EXPECT_EQ(fine.levels.size(), 4u);  // depths 2..5
  EXPECT_DOUBLE_EQ(fine.finest_cell, fine.cube_side / 32);
  // The same mesh as asking for depth 5 (the samples are in the same order).
  o.depth = 5;
  const PoissonResult at5 = ReconstructPoisson(c.points, c.normals, o, nullptr);
  EXPECT_EQ(at5.depth, 5);
  ASSERT_EQ(fine.mesh.faces, at5.mesh.faces);
  ASSERT_EQ(fine.mesh.vertices.positions, at5.mesh.vertices.positions);
  ExpectAccurateClosedSphere(fine);
  // A depth the data support is kept: 20000 samples splat at 5.7 (6 when rounded up).
  const Cloud dense = testing::Sphere(20000, 1);
  o.depth = 6;
  EXPECT_EQ(ReconstructPoisson(dense.points, dense.normals, o, nullptr).depth, 6);
}

TEST(Poisson, BumpyHeightFieldIsAccurate) {
  core::SetThreadCount(2);
  const Cloud c = testing::HeightField(120, 2);
  PoissonOptions o;
  o.depth = 6;
  const PoissonResult r = ReconstructPoisson(c.points, c.normals, o, nullptr);
  const double h = r.finest_cell;
  // Inside the sampled square, away from its rim (where the open sheet runs on to the cube).
  const Errors e = Measure(r.mesh, testing::HeightFieldDistance, [](const Eigen::Vector3d& p) {
    return p.x() > 0.1 && p.x() < 0.9 && p.y() > 0.1 && p.y() < 0.9;
  });
  EXPECT_GT(e.count, 1000u);
  EXPECT_LT(e.mean, kMeanErrorCells * h) << "mean " << e.mean << " cell " << h;
  EXPECT_LT(e.max, kMaxErrorCells * h) << "max " << e.max << " cell " << h;
  EXPECT_TRUE(CheckMesh(r.mesh).manifold);
}

TEST(Poisson, TrimmingRemovesTheSurfaceFarFromAnOpenCloud) {
  core::SetThreadCount(2);
  // The upper half of the unit sphere: the reconstruction closes the opening with a surface
  // far from every sample, which the density trimming must remove.
  Cloud c;
  const Cloud full = testing::Sphere(12000, 9);
  for (std::size_t i = 0; i < full.points.size(); ++i)
    if (full.points[i].z() > 0) {
      c.points.push_back(full.points[i]);
      c.normals.push_back(full.normals[i]);
    }
  PoissonOptions o;
  o.depth = 6;
  PoissonResult r = ReconstructPoisson(c.points, c.normals, o, nullptr);
  const double h = r.finest_cell;
  const geometry::PointIndex index(c.points);
  auto distance_to_samples = [&](const Eigen::Vector3d& p) {
    std::vector<int> nn;
    std::vector<double> d2;
    index.Nearest(p, 1, &nn, &d2);
    return std::sqrt(d2[0]);
  };
  // The density is splatted and evaluated with kernel-depth B-splines (cells of 4 h, support
  // 1.5 cells each way, twice): it reaches about 2 kernel cells past the data before falling
  // under a tenth of its value inside. "Far" is beyond that.
  const double far = 8 * h;
  std::size_t far_before = 0;
  for (const auto& v : r.mesh.vertices.positions) far_before += distance_to_samples(v) > far;
  EXPECT_GT(far_before, 100u);
  // Untrimmed, the surface runs from the rim down to the bounding cube (the Neumann condition
  // lets it meet the cube at right angles): open there, a manifold everywhere.
  const MeshCheck before = CheckMesh(r.mesh);
  EXPECT_TRUE(before.manifold);
  TrimOptions t;
  t.min_density = 0.1 * r.sample_density_median;
  t.min_island_ratio = 0.001;
  const TrimStats ts = TrimMesh(t, &r.mesh);
  EXPECT_GT(ts.faces_removed_density, 0u);
  EXPECT_EQ(ts.components_kept, 1u);
  std::size_t far_after = 0;
  double farthest = 0;
  for (const auto& v : r.mesh.vertices.positions) {
    far_after += distance_to_samples(v) > far;
    farthest = std::max(farthest, distance_to_samples(v));
  }
  EXPECT_EQ(far_after, 0u) << "farthest " << farthest / h << " cells";
  // What is left is the open cap: one boundary loop (Euler characteristic 1), and it still
  // covers the data: its area is at least 95 % of the hemisphere's 2 pi.
  const MeshCheck after = CheckMesh(r.mesh);
  EXPECT_EQ(after.euler_characteristic, 1);
  EXPECT_TRUE(after.manifold);
  double area = 0;
  const auto& P = r.mesh.vertices.positions;
  for (const auto& f : r.mesh.faces) area += 0.5 * (P[f[1]] - P[f[0]]).cross(P[f[2]] - P[f[0]]).norm();
  EXPECT_GT(area, 0.95 * 2 * M_PI);
}

// The face workflow trims at half the median sample density: on a uniformly sampled open sheet
// the density estimate falls to about half its inside value at the edge of the data, so the cut
// runs along the edge: it keeps the sampled surface but for a rim narrower than half a kernel
// cell (2 h) and leaves next to nothing beyond the data (at most 1 % of the sampled area),
// where a tenth of the median leaves a band of more than 2 %.
TEST(Poisson, HalfTheMedianDensityCutsAtTheEdgeOfTheData) {
  core::SetThreadCount(2);
  const Cloud c = testing::HeightField(120, 2);
  PoissonOptions o;
  o.depth = 6;
  const PoissonResult r = ReconstructPoisson(c.points, c.normals, o, nullptr);
  // Area of the faces whose centroid lies over the sampled square, and of the others.
  auto areas = [](const io::TriangleMesh& m) {
    const auto& P = m.vertices.positions;
    std::pair<double, double> a{0, 0};
    for (const auto& f : m.faces) {
      const Eigen::Vector3d g = (P[f[0]] + P[f[1]] + P[f[2]]) / 3;
      const double t = 0.5 * (P[f[1]] - P[f[0]]).cross(P[f[2]] - P[f[0]]).norm();
      (g.x() >= 0 && g.x() <= 1 && g.y() >= 0 && g.y() <= 1 ? a.first : a.second) += t;
    }
    return a;
  };
  const auto [inside, outside] = areas(r.mesh);
  ASSERT_GT(outside, 0.05 * inside);  // untrimmed, the sheet runs on to the cube
  auto trimmed = [&](double share) {
    io::TriangleMesh m = r.mesh;
    TrimOptions t;
    t.min_density = share * r.sample_density_median;
    t.min_island_ratio = 0.001;
    TrimMesh(t, &m);
    return areas(m);
  };
  const auto half = trimmed(0.5);
  const double rim = 2 * r.finest_cell;
  EXPECT_GT(half.first, (1 - 2 * rim) * (1 - 2 * rim) * inside);
  EXPECT_LT(half.second, 0.01 * inside);
  const auto tenth = trimmed(0.1);
  EXPECT_GT(tenth.second, 0.02 * inside);
  std::printf("sampled area %.4f; trimmed at 0.5: kept %.4f, beyond the data %.4f; at 0.1: %.4f, %.4f\n",
              inside, half.first, half.second, tenth.first, tenth.second);
}

TEST(Poisson, SameResultAtOneAndTwoThreads) {
  const Cloud c = testing::Sphere(5000, 3);
  PoissonOptions o;
  o.depth = 5;
  core::SetThreadCount(1);
  const PoissonResult a = ReconstructPoisson(c.points, c.normals, o, nullptr);
  core::SetThreadCount(2);
  const PoissonResult b = ReconstructPoisson(c.points, c.normals, o, nullptr);
  ASSERT_EQ(a.mesh.vertices.positions.size(), b.mesh.vertices.positions.size());
  ASSERT_EQ(a.mesh.faces, b.mesh.faces);
  for (std::size_t i = 0; i < a.mesh.vertices.positions.size(); ++i)
    ASSERT_EQ(a.mesh.vertices.positions[i], b.mesh.vertices.positions[i]) << i;
  EXPECT_EQ(a.iso_value, b.iso_value);
}

TEST(Poisson, BoundaryTypesAllReconstructTheSphere) {
  core::SetThreadCount(2);
  const Cloud c = testing::Sphere(5000, 4);
  for (BoundaryType bt : {BoundaryType::kNeumann, BoundaryType::kDirichlet, BoundaryType::kFree}) {
    PoissonOptions o;
    o.depth = 5;
    o.boundary = bt;
    const PoissonResult r = ReconstructPoisson(c.points, c.normals, o, nullptr);
    const Errors e = Measure(r.mesh, testing::SphereDistance, [](const Eigen::Vector3d&) { return true; });
    EXPECT_LT(e.mean, kMeanErrorCells * r.finest_cell) << BoundaryTypeName(bt);
    EXPECT_TRUE(CheckMesh(r.mesh).watertight) << BoundaryTypeName(bt);
  }
}

TEST(Poisson, RejectsUnusableInput) {
  std::vector<Eigen::Vector3d> p = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  std::vector<Eigen::Vector3f> n(3, Eigen::Vector3f(0, 0, 1));
  EXPECT_THROW(ReconstructPoisson(p, n, {}, nullptr), Error);
  p.assign(10, Eigen::Vector3d(1, 2, 3));
  n.assign(10, Eigen::Vector3f(0, 0, 1));
  EXPECT_THROW(ReconstructPoisson(p, n, {}, nullptr), Error);  // all coincide
  PoissonOptions bad;
  bad.depth = 20;
  EXPECT_THROW(ReconstructPoisson(p, n, bad, nullptr), UsageError);
}

TEST(Normals, PcaWithMstAndViewpointOrientation) {
  core::SetThreadCount(2);
  // Sphere: the spanning tree from the top point orients every normal outwards.
  const Cloud s = testing::Sphere(4000, 5);
  auto normals = EstimateNormalsPca(s.points, 12);
  OrientByMst(s.points, 12, &normals);
  std::size_t outward = 0;
  double worst = 1;
  for (std::size_t i = 0; i < normals.size(); ++i) {
    const double d = normals[i].cast<double>().dot(s.points[i]);
    outward += d > 0;
    worst = std::min(worst, d);
  }
  EXPECT_EQ(outward, normals.size());
  EXPECT_GT(worst, 0.95);  // PCA on 12 neighbours of a unit sphere sampled this densely
  // Height field seen from a camera above: every normal up.
  const Cloud hf = testing::HeightField(60, 6);
  auto hn = EstimateNormalsPca(hf.points, 12);
  OrientTowardsViewpoints(hf.points, {Eigen::Vector3d(0.5, 0.5, 2)}, &hn);
  std::size_t up = 0;
  for (std::size_t i = 0; i < hn.size(); ++i) up += hn[i].cast<double>().dot(hf.normals[i].cast<double>()) > 0.9;
  EXPECT_EQ(up, hn.size());
}

}  // namespace
}  // namespace tk::surface
