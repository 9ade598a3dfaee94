// Sampling, ball query, interpolation, metrics, blocks and the geometric baseline against
// brute-force references and hand-computed values.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "tk/core/error.hpp"
#include "tk/segmentation/blocks.hpp"
#include "tk/segmentation/classes.hpp"
#include "tk/segmentation/geometric.hpp"
#include "tk/segmentation/metrics.hpp"
#include "tk/segmentation/sampling.hpp"

namespace {

using namespace tk::segmentation;

std::vector<float> RandomPoints(int n, float scale, unsigned seed) {
  std::mt19937 g(seed);
  std::uniform_real_distribution<float> u(-scale, scale);
  std::vector<float> v(static_cast<std::size_t>(n) * 3);
  for (auto& x : v) x = u(g);
  return v;
}

float D2(const float* a, const float* b) {
  const float dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
  return dx * dx + dy * dy + dz * dz;
}

// The textbook definition: the next point maximises its distance to the chosen set, recomputed
// from scratch each time; ties to the lowest index.
std::vector<int> BruteFps(const std::vector<float>& p, int n, int m) {
  std::vector<int> chosen = {0};
  while (static_cast<int>(chosen.size()) < m) {
    int best = 0;
    float best_d = -1;
    for (int i = 0; i < n; ++i) {
      float d = std::numeric_limits<float>::infinity();
      for (int c : chosen) d = std::min(d, D2(&p[3 * i], &p[3 * c]));
      if (d > best_d) {
        best_d = d;
        best = i;
      }
    }
    chosen.push_back(best);
  }
  return chosen;
}

TEST(FarthestPointSample, EqualsBruteForceOnSmallInputs) {
  for (unsigned seed = 1; seed <= 6; ++seed) {
    const int n = 20 + 30 * static_cast<int>(seed);
    const auto p = RandomPoints(n, 5.0f, seed);
    for (int m : {1, 2, 7, n / 2, n}) {
      EXPECT_EQ(FarthestPointSample(p.data(), n, m, 0), BruteFps(p, n, m)) << "n " << n << " m " << m;
    }
  }
  const auto p = RandomPoints(10, 1.0f, 9);
  EXPECT_THROW(FarthestPointSample(p.data(), 10, 11, 0), std::invalid_argument);
}

TEST(BallQuery, ReturnsExactlyTheNeighboursWithinTheRadius) {
  for (unsigned seed = 1; seed <= 4; ++seed) {
    const int n = 400;
    const auto p = RandomPoints(n, 3.0f, seed);
    const auto c = RandomPoints(60, 3.5f, seed + 100);  // some centres outside the cloud
    for (float r : {0.3f, 1.0f, 2.5f, 10.0f}) {
      for (int k : {1, 8, 64, 400}) {
        std::vector<int> out(60 * static_cast<std::size_t>(k)), counts(60);
        BallQuery(p.data(), n, c.data(), 60, r, k, out.data(), counts.data());
        for (int j = 0; j < 60; ++j) {
          std::vector<int> truth;
          for (int i = 0; i < n; ++i) {
            if (D2(&p[3 * i], &c[3 * j]) <= r * r) truth.push_back(i);
          }
          const int take = std::min<int>(k, static_cast<int>(truth.size()));
          ASSERT_EQ(counts[static_cast<std::size_t>(j)], take);
          const int* row = &out[static_cast<std::size_t>(j) * k];
          if (truth.empty()) {
            // The nearest point pads the row.
            int nearest = 0;
            for (int i = 1; i < n; ++i) {
              if (D2(&p[3 * i], &c[3 * j]) < D2(&p[3 * nearest], &c[3 * j])) nearest = i;
            }
            for (int q = 0; q < k; ++q) ASSERT_EQ(row[q], nearest);
            continue;
          }
          for (int q = 0; q < take; ++q) ASSERT_EQ(row[q], truth[static_cast<std::size_t>(q)]);
          for (int q = take; q < k; ++q) ASSERT_EQ(row[q], truth[0]);
        }
      }
    }
  }
}

TEST(ThreeNearest, MatchesSortedDistancesAndWeightsSumToOne) {
  const auto fine = RandomPoints(200, 2.0f, 3), coarse = RandomPoints(40, 2.0f, 4);
  std::vector<int> idx(600);
  std::vector<float> w(600);
  ThreeNearest(fine.data(), 200, coarse.data(), 40, idx.data(), w.data());
  for (int i = 0; i < 200; ++i) {
    std::vector<std::pair<float, int>> d;
    for (int j = 0; j < 40; ++j) d.emplace_back(D2(&fine[3 * i], &coarse[3 * j]), j);
    std::sort(d.begin(), d.end());
    float sum = 0;
    for (int s = 0; s < 3; ++s) {
      EXPECT_EQ(idx[3 * static_cast<std::size_t>(i) + s], d[static_cast<std::size_t>(s)].second);
      sum += w[3 * static_cast<std::size_t>(i) + s];
    }
    EXPECT_NEAR(sum, 1.0f, 1e-5f);
    EXPECT_GE(w[3 * static_cast<std::size_t>(i)], w[3 * static_cast<std::size_t>(i) + 2]);
  }
}

TEST(Metrics, HandComputedConfusion) {
  // truth rows, predicted columns: wall 80 right, 5 as object; object 10 right, 5 as wall.
  ConfusionMatrix m(2);
  m.Add(0, 0, 80);
  m.Add(0, 1, 5);
  m.Add(1, 1, 10);
  m.Add(1, 0, 5);
  const auto s = Score(m);
  EXPECT_DOUBLE_EQ(s.oa, 0.9);
  EXPECT_DOUBLE_EQ(s.per_class[0].iou, 80.0 / 90.0);
  EXPECT_DOUBLE_EQ(s.per_class[1].iou, 10.0 / 20.0);
  EXPECT_DOUBLE_EQ(s.per_class[1].precision, 10.0 / 15.0);
  EXPECT_DOUBLE_EQ(s.per_class[1].recall, 10.0 / 15.0);
  EXPECT_DOUBLE_EQ(s.per_class[0].f1, 160.0 / 170.0);
  EXPECT_DOUBLE_EQ(s.miou, 0.5 * (80.0 / 90.0 + 0.5));
  // A class absent from truth and prediction is left out of the means.
  ConfusionMatrix m3(3);
  m3.Add(0, 0, 3);
  m3.Add(1, 1, 1);
  EXPECT_DOUBLE_EQ(Score(m3).miou, 1.0);
  EXPECT_TRUE(std::isnan(Score(m3).per_class[2].iou));
  const auto ms = Summarize({0.8, 0.9, 1.0});
  EXPECT_NEAR(ms.mean, 0.9, 1e-12);
  EXPECT_NEAR(ms.std, 0.1, 1e-12);
}

TEST(ClassTable, TunnelTableHasTheSynthIds) {
  const auto t = ClassTable::Tunnel();
  ASSERT_EQ(t.size(), 9);
  EXPECT_EQ(t.names[0], "wall");
  EXPECT_EQ(t.names[1], "floor");
  EXPECT_EQ(t.names[4], "duct");
  EXPECT_EQ(t.names[7], "cart");
  EXPECT_TRUE(t.wall[0] && t.wall[1] && !t.wall[2]);
  EXPECT_THROW(ClassTable::ForField("intensity"), tk::UsageError);
}

// A straight circular tunnel of radius 2.5 m, 40 m long, with a pipe of radius 0.2 m at the
// crown 0.3 m from the wall and a box on the floor: geometric baseline against the truth.
struct ToyTunnel {
  std::vector<Eigen::Vector3d> points;
  std::vector<int> label;
};

ToyTunnel MakeToyTunnel() {
  ToyTunnel t;
  std::mt19937 g(5);
  std::normal_distribution<double> noise(0.0, 0.005);
  const double kPi = 3.14159265358979323846;
  for (double x = 0; x < 40; x += 0.1) {
    for (double a = 0; a < 2 * kPi; a += 0.03) {
      const double r = 2.5 + noise(g);
      // The pipe shadows the wall behind it from the axis (12-deg sector at the crown).
      if (std::abs(a - kPi / 2) < 0.1 && x > 10 && x < 30) continue;
      t.points.emplace_back(x, r * std::cos(a), 2.5 + r * std::sin(a));
      t.label.push_back(0);
    }
    if (x > 10 && x < 30) {
      for (double a = 0; a < 2 * kPi; a += 0.15) {
        t.points.emplace_back(x, 0.2 * std::cos(a), 2.5 + 2.0 + 0.2 * std::sin(a));
        t.label.push_back(1);
      }
    }
  }
  return t;
}

TEST(Geometric, SeparatesAPipeFromTheWallOfAToyTunnel) {
  const ToyTunnel t = MakeToyTunnel();
  const TunnelCoordinates tc = ComputeTunnelCoordinates(t.points, "toy");
  EXPECT_NEAR(tc.length_m, 40.0, 2.0);
  const BinaryPrediction p = PredictGeometric(tc, GeometricOptions{});
  ConfusionMatrix m(2);
  for (std::size_t i = 0; i < t.points.size(); ++i) m.Add(t.label[i], p.label[i]);
  const auto s = Score(m);
  // The toy is easy (noise 5 mm, pipe 0.3 m inside): the baseline must be near perfect on it.
  EXPECT_GT(s.per_class[0].iou, 0.99);
  EXPECT_GT(s.per_class[1].iou, 0.9);
  // The residual behind the labels: the wall within its 5 mm noise of the fit, the pipe 0.3-0.7 m
  // inside it (its section spans radii 2.0 +- 0.2 m of the 2.5 m wall).
  ASSERT_EQ(p.residual_m.size(), t.points.size());
  std::vector<double> wall;
  int pipe_outside = 0, pipe_points = 0;
  for (std::size_t i = 0; i < t.points.size(); ++i) {
    EXPECT_EQ(p.label[i], p.residual_m[i] > GeometricOptions{}.threshold_m ? 1 : 0);
    if (t.label[i] == 0 && t.points[i].x() > 1 && t.points[i].x() < 39) wall.push_back(std::abs(p.residual_m[i]));
    if (t.label[i] == 1) {
      ++pipe_points;
      pipe_outside += p.residual_m[i] < 0.25 || p.residual_m[i] > 0.75;
    }
  }
  std::nth_element(wall.begin(), wall.begin() + static_cast<std::ptrdiff_t>(wall.size() / 2), wall.end());
  EXPECT_LT(wall[wall.size() / 2], 0.01);
  EXPECT_LT(pipe_outside, pipe_points / 20) << "of " << pipe_points;
  EXPECT_FLOAT_EQ(WallResidualChannel(0.03f), 0.3f);
  EXPECT_FLOAT_EQ(WallResidualChannel(4.0f), 15.0f);
  EXPECT_FLOAT_EQ(WallResidualChannel(-2.0f), -5.0f);
}

TEST(Blocks, CoverEveryPointAndFollowTheChainage) {
  const ToyTunnel t = MakeToyTunnel();
  const TunnelCoordinates tc = ComputeTunnelCoordinates(t.points, "toy");
  BlockOptions o;
  o.length_m = 12;
  o.stride_m = 6;
  const auto blocks = MakeBlocks(tc, o);
  ASSERT_GE(blocks.size(), 5u);
  std::vector<int> seen(t.points.size(), 0);
  for (const auto& b : blocks) {
    for (int i : b.indices) {
      ++seen[static_cast<std::size_t>(i)];
      ASSERT_LE(std::abs(tc.shv[static_cast<std::size_t>(i)].x() - b.s_mid), 0.5 * o.length_m + 1e-3);
    }
  }
  for (int c : seen) ASSERT_GE(c, 1);
  // Points of a circular section centred on the axis have |(h, v)| near the radius.
  double worst = 0;
  for (std::size_t i = 0; i < t.points.size(); ++i) {
    if (t.label[i] == 0 && tc.shv[i].x() > 2 && tc.shv[i].x() < 38) {
      worst = std::max(worst, std::abs(std::hypot(double(tc.shv[i].y()), double(tc.shv[i].z())) - 2.5));
    }
  }
  EXPECT_LT(worst, 0.1);
}

}  // namespace
