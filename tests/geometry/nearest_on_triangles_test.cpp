#include "tk/geometry/nearest_on_triangles.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

namespace tk::geometry {
namespace {

// Each of the triangle's seven regions: inside, the three edges, the three corners.
TEST(NearestOnTriangle, EveryRegionOfTheTriangle) {
  const Eigen::Vector3d a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  EXPECT_LT((NearestOnTriangle({0.2, 0.3, 0.5}, a, b, c) - Eigen::Vector3d(0.2, 0.3, 0)).norm(), 1e-15);
  EXPECT_LT((NearestOnTriangle({0.5, -1, 0.2}, a, b, c) - Eigen::Vector3d(0.5, 0, 0)).norm(), 1e-15);
  EXPECT_LT((NearestOnTriangle({-1, 0.5, 0}, a, b, c) - Eigen::Vector3d(0, 0.5, 0)).norm(), 1e-15);
  EXPECT_LT((NearestOnTriangle({1, 1, 3}, a, b, c) - Eigen::Vector3d(0.5, 0.5, 0)).norm(), 1e-15);
  EXPECT_LT((NearestOnTriangle({-1, -1, 1}, a, b, c) - a).norm(), 1e-15);
  EXPECT_LT((NearestOnTriangle({2, -0.5, 0}, a, b, c) - b).norm(), 1e-15);
  EXPECT_LT((NearestOnTriangle({-0.5, 2, 0}, a, b, c) - c).norm(), 1e-15);
}

// The indexed search finds the same nearest distance as trying every triangle, on a bumpy sheet
// of small triangles with one large triangle among them (the search radius grows with it).
TEST(NearestOnTriangles, AgreesWithEveryTriangleTried) {
  std::vector<Eigen::Vector3d> v;
  std::vector<Eigen::Vector3i> t;
  const int n = 30;
  for (int i = 0; i <= n; ++i) {
    for (int j = 0; j <= n; ++j) {
      v.emplace_back(i * 0.1, j * 0.1, 0.05 * std::sin(i * 0.7) * std::cos(j * 0.5));
    }
  }
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      const int p = i * (n + 1) + j;
      t.emplace_back(p, p + n + 1, p + n + 2);
      t.emplace_back(p, p + n + 2, p + 1);
    }
  }
  v.emplace_back(-5, -5, 2);
  v.emplace_back(8, -5, 2);
  v.emplace_back(-5, 8, 2);
  t.emplace_back(static_cast<int>(v.size()) - 3, static_cast<int>(v.size()) - 2,
                 static_cast<int>(v.size()) - 1);
  const NearestOnTriangles nearest(v, t);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 4.0);
  for (int k = 0; k < 500; ++k) {
    const Eigen::Vector3d p(u(rng), u(rng), 0.5 * u(rng));
    double brute = 1e300;
    for (const Eigen::Vector3i& f : t) {
      brute = std::min(brute, (p - NearestOnTriangle(p, v[f[0]], v[f[1]], v[f[2]])).norm());
    }
    EXPECT_NEAR((p - nearest.Nearest(p)).norm(), brute, 1e-12) << k;
  }
  EXPECT_THROW(NearestOnTriangles(v, {}), std::exception);
}

}  // namespace
}  // namespace tk::geometry
