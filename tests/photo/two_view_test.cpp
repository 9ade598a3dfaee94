// Unit tests of the two-view verification used by `match` (tk/photo/match.hpp
// VerifyCorrespondences): the essential matrix refined on its inliers, and seeded RANSAC.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "tk/core/error.hpp"
#include "tk/core/random.hpp"
#include "tk/photo/match.hpp"

namespace {

constexpr double kFocalPx = 800.0;
constexpr int kWidthPx = 800, kHeightPx = 600;
constexpr double kNoisePx = 0.5;
// The bar: refined on ~300 inliers at 0.5 px noise the rotation is within 0.1 deg
// (measured 0.02-0.055 deg; an unrefined 5-point solution of a minimal sample was off by up to
// about 1 deg).
constexpr double kMaxRotationErrorDeg = 0.1;
// The translation direction is weaker (1 m baseline at 3-7 m depth): a few tenths of a degree.
constexpr double kMaxTranslationErrorDeg = 1.0;

struct Scene {
  std::vector<Eigen::Vector2d> p1, p2;  // OpenCV pixel convention
  std::vector<char> truth_inlier;
  Eigen::Matrix3d R;  // cam2_from_cam1
  Eigen::Vector3d t;
};

tk::io::CameraIntrinsicsFile Camera() {
  tk::io::CameraIntrinsicsFile c;
  c.image_width = kWidthPx;
  c.image_height = kHeightPx;
  c.camera_matrix << kFocalPx, 0, 400, 0, kFocalPx, 300, 0, 0, 1;
  c.distortion_coefficients = Eigen::VectorXd::Zero(5);
  return c;
}

Scene MakeScene(std::uint64_t seed, int inliers, int outliers) {
  tk::core::Rng rng(seed);
  Scene s;
  s.R = (Eigen::AngleAxisd(0.15, Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(-0.05, Eigen::Vector3d::UnitX()) *
         Eigen::AngleAxisd(0.03, Eigen::Vector3d::UnitZ()))
            .toRotationMatrix();
  s.t = Eigen::Vector3d(-1.0, 0.1, 0.05);
  const Eigen::Matrix3d K = Camera().camera_matrix;
  auto project = [&](const Eigen::Vector3d& x) -> Eigen::Vector2d {
    return (K * x).hnormalized();
  };
  auto inside = [](const Eigen::Vector2d& p) {
    return p.x() >= 0 && p.y() >= 0 && p.x() < kWidthPx && p.y() < kHeightPx;
  };
  while (static_cast<int>(s.p1.size()) < inliers) {
    const Eigen::Vector3d x(rng.Uniform(-2.5, 2.5), rng.Uniform(-2, 2), rng.Uniform(3, 7));
    const Eigen::Vector3d y = s.R * x + s.t;
    if (y.z() <= 0) continue;
    const Eigen::Vector2d a = project(x) + kNoisePx * Eigen::Vector2d(rng.Normal(), rng.Normal());
    const Eigen::Vector2d b = project(y) + kNoisePx * Eigen::Vector2d(rng.Normal(), rng.Normal());
    if (!inside(a) || !inside(b)) continue;
    s.p1.push_back(a);
    s.p2.push_back(b);
    s.truth_inlier.push_back(1);
  }
  for (int k = 0; k < outliers; ++k) {
    s.p1.emplace_back(rng.Uniform(0, kWidthPx), rng.Uniform(0, kHeightPx));
    s.p2.emplace_back(rng.Uniform(0, kWidthPx), rng.Uniform(0, kHeightPx));
    s.truth_inlier.push_back(0);
  }
  return s;
}

double AngleDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a * b.transpose()).angle() * 180.0 / M_PI;
}

TEST(TwoViewVerification, EssentialMatrixRefinedOnInliers) {
  const auto camera = Camera();
  tk::photo::VerifyOptions options;
  for (std::uint64_t scene_seed : {1u, 2u, 3u}) {
    const Scene s = MakeScene(scene_seed, 300, 75);
    const auto v = tk::photo::VerifyCorrespondences(s.p1, s.p2, options, &camera, 11);
    ASSERT_EQ(v.model, "E") << scene_seed;
    const Eigen::Matrix3d R = v.geometry.cam2_from_cam1.rotation.toRotationMatrix();
    const double rotation_error = AngleDeg(R, s.R);
    const Eigen::Vector3d t = v.geometry.cam2_from_cam1.translation.normalized();
    const double translation_error =
        std::acos(std::clamp(t.dot(s.t.normalized()), -1.0, 1.0)) * 180.0 / M_PI;
    int true_positive = 0, false_positive = 0;
    for (std::size_t k = 0; k < s.p1.size(); ++k) {
      if (v.inlier[k]) (s.truth_inlier[k] ? true_positive : false_positive)++;
    }
    std::printf("scene %d: rotation error %.4f deg, translation %.3f deg, %d true + %d false "
                "inliers\n",
                static_cast<int>(scene_seed), rotation_error, translation_error, true_positive,
                false_positive);
    EXPECT_LT(rotation_error, kMaxRotationErrorDeg) << scene_seed;
    EXPECT_LT(translation_error, kMaxTranslationErrorDeg) << scene_seed;
    // All true correspondences (0.5 px noise, 4 px threshold) are kept; a random pair passes the
    // epipolar test only when it happens to lie within 4 px of its epipolar line (~2 % of them).
    EXPECT_GE(true_positive, 297) << scene_seed;
    EXPECT_LE(false_positive, 8) << scene_seed;
    // E = [t]x R with unit t, as the refinement writes it.
    EXPECT_NEAR(v.geometry.E.norm(), std::sqrt(2.0), 1e-6);
  }
}

TEST(TwoViewVerification, SameSeedSameResult) {
  const auto camera = Camera();
  const Scene s = MakeScene(4, 200, 100);
  tk::photo::VerifyOptions options;
  const std::vector<const tk::io::CameraIntrinsicsFile*> cameras = {&camera, nullptr};
  for (const auto* cam : cameras) {
    const auto a = tk::photo::VerifyCorrespondences(s.p1, s.p2, options, cam, 5);
    const auto b = tk::photo::VerifyCorrespondences(s.p1, s.p2, options, cam, 5);
    EXPECT_EQ(a.inlier, b.inlier);
    EXPECT_EQ(a.geometry.F, b.geometry.F);
    EXPECT_EQ(a.geometry.E, b.geometry.E);
    EXPECT_EQ(a.geometry.H, b.geometry.H);
  }
  EXPECT_NE(tk::photo::PairSeed(1, 1, 2), tk::photo::PairSeed(1, 1, 3));
  EXPECT_NE(tk::photo::PairSeed(1, 1, 2), tk::photo::PairSeed(2, 1, 2));
}

TEST(TwoViewVerification, TooFewOrMismatchedPoints) {
  tk::photo::VerifyOptions options;
  const Scene s = MakeScene(5, 10, 0);
  const auto v = tk::photo::VerifyCorrespondences(s.p1, s.p2, options, nullptr, 1);
  EXPECT_EQ(v.model, "");
  EXPECT_TRUE(v.geometry.inlier_matches.empty());
  std::vector<Eigen::Vector2d> shorter(s.p2.begin(), s.p2.end() - 1);
  EXPECT_THROW(tk::photo::VerifyCorrespondences(s.p1, shorter, options, nullptr, 1), tk::Error);
}

}  // namespace
