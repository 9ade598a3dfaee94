// PointIndex lifetime: the index must keep answering correctly when its owner moves, when the
// index itself moves, and when it owns the points (the source vector gone).
#include "tk/geometry/point_index.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <memory>
#include <random>
#include <utility>
#include <vector>

#include "tk/testing/random_points.hpp"

namespace {

using tk::geometry::PointIndex;

using tk::testing::RandomPointsInCube;

std::vector<int> BruteRadius(const std::vector<Eigen::Vector3d>& p, const Eigen::Vector3d& q, double r) {
  std::vector<int> out;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if ((p[i] - q).squaredNorm() <= r * r) out.push_back(static_cast<int>(i));
  }
  return out;
}

// Every query of `index` agrees with a brute-force search over `truth`.
void ExpectAnswersLike(const PointIndex& index, const std::vector<Eigen::Vector3d>& truth) {
  ASSERT_EQ(index.size(), truth.size());
  const auto queries = RandomPointsInCube(50, 99);
  std::vector<int> got, nn;
  std::vector<double> d2;
  for (const auto& q : queries) {
    index.Radius(q, 0.3, &got, PointIndex::Order::kAny);
    std::sort(got.begin(), got.end());
    EXPECT_EQ(got, BruteRadius(truth, q, 0.3));
    index.Nearest(q, 1, &nn, &d2);
    ASSERT_EQ(nn.size(), 1u);
    double best = 1e300;
    for (const auto& p : truth) best = std::min(best, (p - q).squaredNorm());
    EXPECT_DOUBLE_EQ(d2[0], best);
  }
}

// The pattern that used to break: an object holding the points and an index over them, moved.
struct Owner {
  explicit Owner(std::vector<Eigen::Vector3d> p) : points(std::move(p)), index(points) {}
  std::vector<Eigen::Vector3d> points;
  PointIndex index;
};

TEST(PointIndex, SurvivesAMoveOfItsOwner) {
  const auto truth = RandomPointsInCube(2000, 1);
  Owner a(truth);
  Owner b(std::move(a));  // a.points is now empty; b.index must use b.points' buffer
  ExpectAnswersLike(b.index, truth);
  std::vector<Owner> many;
  many.push_back(std::move(b));
  for (int i = 0; i < 20; ++i) many.emplace_back(RandomPointsInCube(10, static_cast<unsigned>(i + 10)));
  ExpectAnswersLike(many.front().index, truth);  // the vector reallocated and moved its Owners
}

TEST(PointIndex, SurvivesAMoveOfTheIndex) {
  const auto truth = RandomPointsInCube(500, 2);
  PointIndex a(truth);
  PointIndex b(std::move(a));
  ExpectAnswersLike(b, truth);
  PointIndex c(std::vector<Eigen::Vector3d>{});
  c = std::move(b);
  ExpectAnswersLike(c, truth);
}

TEST(PointIndex, OwnsPointsGivenAsAnRvalue) {
  const auto truth = RandomPointsInCube(1000, 3);
  auto source = std::make_unique<std::vector<Eigen::Vector3d>>(truth);
  PointIndex index(std::move(*source));
  source.reset();  // nothing outside the index is left
  EXPECT_EQ(index.owned_points(), truth);
  EXPECT_EQ(index.point(7), truth[7]);
  ExpectAnswersLike(index, truth);
}

TEST(PointIndex, EmptyIndexAnswersNothing) {
  const PointIndex index(std::vector<Eigen::Vector3d>{});
  std::vector<int> got{1, 2};
  std::vector<double> d2;
  index.Radius(Eigen::Vector3d::Zero(), 1.0, &got);
  EXPECT_TRUE(got.empty());
  index.Nearest(Eigen::Vector3d::Zero(), 3, &got, &d2);
  EXPECT_TRUE(got.empty());
}

}  // namespace
