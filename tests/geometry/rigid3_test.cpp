#include "tk/geometry/rigid3.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "tk/core/error.hpp"
#include "tk/core/random.hpp"

namespace tk::geometry {
namespace {

// Compositions of a few rotations and additions on unit-size values: rounding stays near 1e-15.
constexpr double kExactTolerance = 1e-12;
// Umeyama on noise-free points recovers the transform to rounding; the SVD costs a few digits.
constexpr double kFitTolerance = 1e-9;

Eigen::Quaterniond RandomRotation(tk::core::Rng& rng) {
  Eigen::Quaterniond q(rng.Normal(), rng.Normal(), rng.Normal(), rng.Normal());
  return q.normalized();
}

TEST(Rigid3d, InverseAndComposition) {
  tk::core::Rng rng(7);
  const Rigid3d b_from_a(RandomRotation(rng), Eigen::Vector3d(1, -2, 3));
  const Rigid3d c_from_b(RandomRotation(rng), Eigen::Vector3d(-0.5, 4, 0.25));
  const Eigen::Vector3d point_in_a(0.3, 0.7, -1.1);

  const Rigid3d c_from_a = c_from_b * b_from_a;
  EXPECT_LT((c_from_a * point_in_a - c_from_b * (b_from_a * point_in_a)).norm(), kExactTolerance);
  EXPECT_LT((b_from_a.Inverse() * (b_from_a * point_in_a) - point_in_a).norm(), kExactTolerance);
  const Rigid3d identity = b_from_a.Inverse() * b_from_a;
  EXPECT_LT(identity.translation.norm(), kExactTolerance);
  EXPECT_LT(identity.rotation.angularDistance(Eigen::Quaterniond::Identity()), kExactTolerance);

  const Matrix3x4d matrix = b_from_a.ToMatrix3x4();
  EXPECT_LT((matrix * point_in_a.homogeneous() - b_from_a * point_in_a).norm(), kExactTolerance);
  const Rigid3d from_matrix = Rigid3d::FromMatrix3x4(matrix);
  EXPECT_LT((from_matrix * point_in_a - b_from_a * point_in_a).norm(), kExactTolerance);

  // Camera centre: maps to the camera origin.
  EXPECT_LT((b_from_a * CameraCenterInWorld(b_from_a)).norm(), kExactTolerance);
}

TEST(Sim3d, InverseCompositionAndPoses) {
  tk::core::Rng rng(8);
  const Sim3d b_from_a(2.5, RandomRotation(rng), Eigen::Vector3d(1, 2, 3));
  const Sim3d c_from_b(0.3, RandomRotation(rng), Eigen::Vector3d(-1, 0, 2));
  const Eigen::Vector3d p(0.4, -0.2, 1.5);
  EXPECT_LT(((c_from_b * b_from_a) * p - c_from_b * (b_from_a * p)).norm(), kExactTolerance);
  EXPECT_LT((b_from_a.Inverse() * (b_from_a * p) - p).norm(), kExactTolerance);
  EXPECT_LT((b_from_a.ToMatrix3x4() * p.homogeneous() - b_from_a * p).norm(), kExactTolerance);

  // A camera pose after the world moves by b_from_a: the moved point projects the same way
  // (same direction in the camera, distance scaled).
  const Rigid3d cam_from_a(RandomRotation(rng), Eigen::Vector3d(0.1, 0.2, 4));
  const Rigid3d cam_from_b = b_from_a.TransformPose(cam_from_a);
  const Eigen::Vector3d in_cam_before = cam_from_a * p;
  const Eigen::Vector3d in_cam_after = cam_from_b * (b_from_a * p);
  EXPECT_LT((in_cam_after - b_from_a.scale * in_cam_before).norm(), kExactTolerance * 10);
}

TEST(EstimateSim3d, RecoversAKnownTransform) {
  tk::core::Rng rng(9);
  const Sim3d truth(1.7, RandomRotation(rng), Eigen::Vector3d(10, -5, 2));
  std::vector<Eigen::Vector3d> a, b;
  for (int i = 0; i < 20; ++i) {
    a.emplace_back(rng.Uniform(-3, 3), rng.Uniform(-3, 3), rng.Uniform(-3, 3));
    b.push_back(truth * a.back());
  }
  const Sim3d fit = EstimateSim3d(a, b);
  EXPECT_NEAR(fit.scale, truth.scale, kFitTolerance);
  EXPECT_LT(fit.rotation.angularDistance(truth.rotation), kFitTolerance);
  EXPECT_LT((fit.translation - truth.translation).norm(), kFitTolerance);

  // Rigid fit: scale fixed to 1.
  const Sim3d rigid_truth(1.0, truth.rotation, truth.translation);
  for (std::size_t i = 0; i < a.size(); ++i) b[i] = rigid_truth * a[i];
  const Sim3d rigid = EstimateSim3d(a, b, /*estimate_scale=*/false);
  EXPECT_NEAR(rigid.scale, 1.0, kFitTolerance);
  EXPECT_LT((rigid.translation - truth.translation).norm(), kFitTolerance);
}

TEST(EstimateSim3d, RejectsDegenerateInput) {
  const std::vector<Eigen::Vector3d> two = {{0, 0, 0}, {1, 0, 0}};
  EXPECT_THROW(EstimateSim3d(two, two), tk::Error);
  const std::vector<Eigen::Vector3d> collinear = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {3, 0, 0}};
  EXPECT_THROW(EstimateSim3d(collinear, collinear), tk::Error);
  std::vector<Eigen::Vector3d> good = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  EXPECT_NO_THROW(EstimateSim3d(good, good));
  std::vector<Eigen::Vector3d> shorter = good;
  shorter.pop_back();
  EXPECT_THROW(EstimateSim3d(good, shorter), tk::Error);
  std::vector<Eigen::Vector3d> nan = good;
  nan[2].y() = std::nan("");
  EXPECT_THROW(EstimateSim3d(good, nan), tk::Error);
}

}  // namespace
}  // namespace tk::geometry
