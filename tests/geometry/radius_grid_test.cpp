// RadiusGrid: every point's neighbours within the radius, exactly the brute-force sets, on a
// volume, on a thin curved surface (the case it is built for) and far from the origin; the same
// lists in the same order at any thread count.
#include "tk/geometry/radius_grid.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "tk/core/error.hpp"
#include "tk/core/parallel.hpp"
#include "tk/testing/random_points.hpp"

namespace {

using tk::geometry::RadiusGrid;

using tk::testing::RandomPointsInCube;

// A wavy sheet with a little noise, offset to UTM-like coordinates.
std::vector<Eigen::Vector3d> Sheet(int n, unsigned seed, const Eigen::Vector3d& offset) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 2.0);
  std::normal_distribution<double> noise(0.0, 0.002);
  std::vector<Eigen::Vector3d> p(static_cast<std::size_t>(n));
  for (auto& q : p) {
    const double x = u(rng), y = u(rng);
    q = offset + Eigen::Vector3d(x, y, 0.1 * std::sin(3 * x) * std::cos(2 * y) + noise(rng));
  }
  return p;
}

// For every point (by original index), its neighbours' original indices, sorted.
std::vector<std::vector<int>> GridSets(const RadiusGrid& grid) {
  std::vector<std::vector<int>> sets(grid.size());
  grid.ForEach([&](std::size_t k, const std::vector<int>& nb) {
    auto& s = sets[static_cast<std::size_t>(grid.original_index(k))];
    for (int j : nb) s.push_back(grid.original_index(static_cast<std::size_t>(j)));
    std::sort(s.begin(), s.end());
  });
  return sets;
}

void ExpectBruteForce(const std::vector<Eigen::Vector3d>& p, double r) {
  const RadiusGrid grid(p, r);
  const auto sets = GridSets(grid);
  std::size_t total = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    std::vector<int> brute;
    for (std::size_t j = 0; j < p.size(); ++j) {
      if ((p[j] - p[i]).squaredNorm() <= r * r) brute.push_back(static_cast<int>(j));
    }
    ASSERT_EQ(sets[i], brute) << "point " << i;
    total += brute.size();
  }
  EXPECT_GT(total, 10 * p.size());  // the test asks for real neighbourhoods, not just the point itself
}

TEST(RadiusGrid, VolumeEqualsBruteForce) { ExpectBruteForce(RandomPointsInCube(3000, 1), 0.2); }

TEST(RadiusGrid, SheetFarFromTheOriginEqualsBruteForce) {
  ExpectBruteForce(Sheet(4000, 2, Eigen::Vector3d(512345.0, 4123456.0, 312.0)), 0.1);
}

TEST(RadiusGrid, SortedOrderIsAPermutation) {
  const auto p = RandomPointsInCube(500, 3);
  const RadiusGrid grid(p, 0.3);
  std::vector<int> order = grid.order();
  for (std::size_t k = 0; k < p.size(); ++k) EXPECT_EQ(grid.sorted_points()[k], p[static_cast<std::size_t>(order[k])]);
  std::sort(order.begin(), order.end());
  for (std::size_t i = 0; i < order.size(); ++i) EXPECT_EQ(order[i], static_cast<int>(i));
}

TEST(RadiusGrid, SameListsAtAnyThreadCount) {
  const auto p = Sheet(20000, 4, Eigen::Vector3d::Zero());
  const RadiusGrid grid(p, 0.05);
  const auto lists = [&](int threads) {
    tk::core::SetThreadCount(threads);
    std::vector<std::vector<int>> out(grid.size());
    grid.ForEach([&](std::size_t k, const std::vector<int>& nb) { out[k] = nb; });
    return out;
  };
  const auto one = lists(1);
  EXPECT_EQ(lists(2), one);
  EXPECT_EQ(lists(3), one);
  tk::core::SetThreadCount(0);
}

TEST(RadiusGrid, RefusesWhatItCannotIndex) {
  EXPECT_THROW(RadiusGrid(RandomPointsInCube(10, 5), 0.0), tk::Error);
  auto p = RandomPointsInCube(10, 6);
  p[3].x() = std::nan("");
  EXPECT_FALSE(RadiusGrid::Fits(p, 0.1));
  EXPECT_THROW(RadiusGrid(p, 0.1), tk::Error);
  const std::vector<Eigen::Vector3d> wide = {Eigen::Vector3d::Zero(), Eigen::Vector3d(1e4, 0, 0)};
  EXPECT_FALSE(RadiusGrid::Fits(wide, 1e-3));  // 2e7 cells of 0.5 mm along x
  EXPECT_TRUE(RadiusGrid::Fits(wide, 0.1));
}

}  // namespace
