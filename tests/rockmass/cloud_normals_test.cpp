// The normals of cloud elements at a sharp edge: two planes meeting along a line, sampled at
// random with a little noise. Robust normals keep each side's normal up to the edge; PCA normals
// of the same neighbourhood tilt towards the other side.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "tk/core/random.hpp"
#include "tk/rockmass/cloud_elements.hpp"

namespace tk::rockmass {
namespace {

constexpr double kSpacingM = 0.01;  // one point per square centimetre
constexpr double kNoiseM = 0.0005;  // 0.5 mm, a good scanner at short range
constexpr double kPi = 3.14159265358979323846;

struct EdgeCloud {
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector3d> true_normal;
  std::vector<double> edge_distance_m;
};

// Plane A (z = 0, x < 0) and plane B bent up by `bend_deg` about the y axis (x > 0), each 0.3 x
// 0.4 m, meeting along x = 0.
EdgeCloud TwoPlanes(double bend_deg, std::uint64_t seed) {
  const double b = bend_deg * kPi / 180.0;
  const Eigen::Vector3d along_b(std::cos(b), 0.0, std::sin(b));
  const Eigen::Vector3d normal_a = Eigen::Vector3d::UnitZ(), normal_b(-std::sin(b), 0.0, std::cos(b));
  EdgeCloud out;
  core::Rng rng(seed);
  const int per_side = static_cast<int>(0.3 * 0.4 / (kSpacingM * kSpacingM));
  for (int side = 0; side < 2; ++side) {
    for (int i = 0; i < per_side; ++i) {
      const double s = rng.Uniform(0.0, 0.3), y = rng.Uniform(0.0, 0.4);
      const Eigen::Vector3d noise = kNoiseM * Eigen::Vector3d(rng.Normal(), rng.Normal(), rng.Normal());
      out.points.push_back((side == 0 ? Eigen::Vector3d(-s, y, 0.0) : Eigen::Vector3d(s * along_b + y * Eigen::Vector3d::UnitY())) + noise);
      out.true_normal.push_back(side == 0 ? normal_a : normal_b);
      out.edge_distance_m.push_back(s);
    }
  }
  return out;
}

double AxialAngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::min(1.0, std::abs(a.normalized().dot(b.normalized())))) * 180.0 / kPi;
}

// The angles of the normals from their side's true normal, for points between `from` and `to`
// spacings of the edge (away from the cloud's outer border), sorted.
std::vector<double> ErrorsNearEdge(const EdgeCloud& cloud, const CloudElements& e, double from, double to) {
  std::vector<double> out;
  for (std::size_t i = 0; i < cloud.points.size(); ++i) {
    const double d = cloud.edge_distance_m[i] / kSpacingM, y = cloud.points[i].y();
    if (d < from || d > to || y < 0.05 || y > 0.35) continue;
    out.push_back(AxialAngleDeg(e.measures.face_normals[i], cloud.true_normal[i]));
  }
  std::sort(out.begin(), out.end());
  return out;
}

double Quantile(const std::vector<double>& sorted, double q) {
  return sorted[static_cast<std::size_t>(q * static_cast<double>(sorted.size() - 1))];
}

// Measured (seed 5, both with a 3-spacing radius), 90th percentile of the angle for points 1-2
// spacings from the edge: robust 3.2 deg (90 deg bend) and 1.5 deg (30 deg), PCA 27 and 7.4 deg;
// 2-3 spacings: robust 0.8 / 0.8 deg, PCA 12 / 1.8 deg. Within one spacing the sides hold about
// as many neighbours each and either normal can win.
constexpr double kRobustNearEdgeDeg = 4.0;   // 1-2 spacings: a few degrees
constexpr double kRobustFartherDeg = 1.5;    // 2-3 spacings: the noise alone (~0.5 deg median)
constexpr double kPcaTiltFactor = 2.0;       // PCA's 90th percentile at least twice the robust one

TEST(CloudNormals, RobustNormalsKeepTheirSideAtASharpEdge) {
  for (const double bend : {90.0, 30.0}) {
    SCOPED_TRACE("bend " + std::to_string(bend) + " deg");
    const auto cloud = TwoPlanes(bend, 5);
    CloudElementOptions options;
    options.radius_m = 3.0 * kSpacingM;  // both estimators on the same neighbourhoods
    options.estimator = NormalEstimator::kRobust;
    const auto robust = ComputeCloudElements(cloud.points, options, "edge");
    options.estimator = NormalEstimator::kPca;
    const auto pca = ComputeCloudElements(cloud.points, options, "edge");

    const auto near_robust = ErrorsNearEdge(cloud, robust, 1.0, 2.0);
    const auto near_pca = ErrorsNearEdge(cloud, pca, 1.0, 2.0);
    ASSERT_GT(near_robust.size(), 30u);
    EXPECT_LT(Quantile(near_robust, 0.9), kRobustNearEdgeDeg);
    EXPECT_GT(Quantile(near_pca, 0.9), kPcaTiltFactor * Quantile(near_robust, 0.9));
    EXPECT_GT(Quantile(near_pca, 0.9), kRobustNearEdgeDeg);

    const auto farther_robust = ErrorsNearEdge(cloud, robust, 2.0, 3.0);
    const auto farther_pca = ErrorsNearEdge(cloud, pca, 2.0, 3.0);
    EXPECT_LT(Quantile(farther_robust, 0.9), kRobustFartherDeg);
    EXPECT_GT(Quantile(farther_pca, 0.9), Quantile(farther_robust, 0.9));
  }
}

// Away from edges the robust normal is about as precise as PCA of the same points.
TEST(CloudNormals, RobustNormalsMatchPcaOnAPlane) {
  const auto cloud = TwoPlanes(0.0, 7);
  CloudElementOptions options;
  options.radius_m = 3.0 * kSpacingM;
  const auto robust = ComputeCloudElements(cloud.points, options, "plane");
  options.estimator = NormalEstimator::kPca;
  const auto pca = ComputeCloudElements(cloud.points, options, "plane");
  std::vector<double> robust_error, pca_error;
  for (std::size_t i = 0; i < cloud.points.size(); ++i) {
    robust_error.push_back(AxialAngleDeg(robust.measures.face_normals[i], Eigen::Vector3d::UnitZ()));
    pca_error.push_back(AxialAngleDeg(pca.measures.face_normals[i], Eigen::Vector3d::UnitZ()));
  }
  std::sort(robust_error.begin(), robust_error.end());
  std::sort(pca_error.begin(), pca_error.end());
  // Measured: median 0.51 against 0.48 deg, 90th percentile 1.00 against 0.93 (the inliers drop
  // the noise tails of the neighbourhood).
  constexpr double kNoiseRatio = 1.25;
  EXPECT_LT(Quantile(robust_error, 0.5), kNoiseRatio * Quantile(pca_error, 0.5));
  EXPECT_LT(Quantile(robust_error, 0.9), kNoiseRatio * Quantile(pca_error, 0.9));
}

}  // namespace
}  // namespace tk::rockmass
