// HomographyDlt against OpenCV's findHomography, and its failure modes.
#include <gtest/gtest.h>

#include <algorithm>
#include <opencv2/calib3d.hpp>

#include "tk/core/error.hpp"
#include "tk/core/random.hpp"
#include "tk/fusion/orthoview.hpp"

namespace tk::fusion {
namespace {

constexpr double kTruthAgreement = 1e-6;  // exact points: the true H within 1e-6 after normalisation
constexpr double kExactFitPx = 1e-9;      // four exact correspondences: H maps them exactly (double precision)
constexpr double kCornerPx = 1e-6;         // warped corners land on the target rectangle

Eigen::Matrix3d OpenCVHomography(const std::vector<Eigen::Vector2d>& a, const std::vector<Eigen::Vector2d>& b) {
  std::vector<cv::Point2d> pa, pb;
  for (const auto& p : a) pa.emplace_back(p.x(), p.y());
  for (const auto& p : b) pb.emplace_back(p.x(), p.y());
  const cv::Mat h = cv::findHomography(pa, pb, 0);
  Eigen::Matrix3d m;
  for (int r = 0; r < 3; ++r) for (int c = 0; c < 3; ++c) m(r, c) = h.at<double>(r, c);
  return m / m(2, 2);
}

TEST(HomographyDlt, ExactOnFourPointsAndAtLeastAsExactAsOpenCV) {
  core::Rng rng(11);
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::Matrix3d truth;
    truth << rng.Uniform(0.5, 1.5), rng.Uniform(-0.3, 0.3), rng.Uniform(-200, 200), rng.Uniform(-0.3, 0.3),
        rng.Uniform(0.5, 1.5), rng.Uniform(-200, 200), rng.Uniform(-1e-4, 1e-4), rng.Uniform(-1e-4, 1e-4), 1.0;  // w in [0.7, 1.3]: no point near the horizon
    const int n = 4;  // the four region corners of the views (with more, OpenCV's geometric refinement differs)
    std::vector<Eigen::Vector2d> from, to;
    for (int i = 0; i < n; ++i) {
      // findHomography works in float: give both solvers float-exact coordinates.
      const Eigen::Vector2d p = Eigen::Vector2f(rng.Uniform(0, 1920), rng.Uniform(0, 1080)).cast<double>();
      from.push_back(p);
      to.push_back(ApplyHomography(truth, p).cast<float>().cast<double>());
    }
    const Eigen::Matrix3d ours = HomographyDlt(from, to);
    const Eigen::Matrix3d theirs = OpenCVHomography(from, to);
    EXPECT_DOUBLE_EQ(ours(2, 2), 1.0);
    // Four points determine H exactly. Entry by entry, OpenCV 4.6 misses the 1e-6 requirement by
    // itself: its solve runs partly in float and maps these exact points with 2e-5 to 1.5e-4 px
    // of error (measured), where ours maps them to 1e-12 px. So: ours exact, and at least as exact
    // as OpenCV. (Extrapolated to the image corners the two differ by up to ~1e-2 px.)
    double ours_px = 0, theirs_px = 0;
    for (int i = 0; i < n; ++i) {
      ours_px = std::max(ours_px, (ApplyHomography(ours, from[i]) - to[i]).norm());
      theirs_px = std::max(theirs_px, (ApplyHomography(theirs, from[i]) - to[i]).norm());
    }
    EXPECT_LT(ours_px, kExactFitPx) << trial;
    // At least as exact as OpenCV on the same points; below 1e-11 px both are exact and which is
    // smaller is rounding (at -O1 OpenCV maps one trial with 6e-13 px, ours with 1e-12).
    constexpr double kRoundingPx = 1e-11;
    EXPECT_LE(ours_px, std::max(theirs_px, kRoundingPx)) << trial;
  }
}

TEST(HomographyDlt, RecoversTheTruthFromTwelveExactPoints) {
  core::Rng rng(12);
  Eigen::Matrix3d truth;
  truth << 1.1, -0.2, 150.0, 0.15, 0.9, -80.0, 8e-5, -6e-5, 1.0;
  std::vector<Eigen::Vector2d> from, to;
  for (int i = 0; i < 12; ++i) {
    const Eigen::Vector2d p(rng.Uniform(0, 1920), rng.Uniform(0, 1080));
    from.push_back(p);
    to.push_back(ApplyHomography(truth, p));
  }
  const Eigen::Matrix3d h = HomographyDlt(from, to);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(h(r, c), truth(r, c), kTruthAgreement * std::max(1.0, std::abs(truth(r, c))));
  }
}

TEST(HomographyDlt, WarpedCornersLandOnTheTargetRectangle) {
  const std::vector<Eigen::Vector2d> quad = {{212.3, 80.1}, {455.9, 95.4}, {470.2, 301.7}, {190.8, 280.0}};
  const std::vector<Eigen::Vector2d> rect = {{0, 0}, {240, 0}, {240, 140}, {0, 140}};
  const Eigen::Matrix3d h = HomographyDlt(quad, rect);
  for (int i = 0; i < 4; ++i) EXPECT_LT((ApplyHomography(h, quad[i]) - rect[i]).norm(), kCornerPx) << i;
}

TEST(HomographyDlt, DegenerateInputsThrow) {
  const std::vector<Eigen::Vector2d> rect = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  EXPECT_THROW(HomographyDlt({{0, 0}, {1, 0}, {1, 1}}, {{0, 0}, {1, 0}, {1, 1}}), Error);
  EXPECT_THROW(HomographyDlt({{0, 0}, {1, 1}, {2, 2}, {0, 1}}, rect), Error);  // collinear
  EXPECT_THROW(HomographyDlt({{0, 0}, {1, 0}, {1, 1}, {0, std::nan("")}}, rect), Error);
  EXPECT_THROW(HomographyDlt(rect, {{0, 0}, {1, 0}}), Error);
}

}  // namespace
}  // namespace tk::fusion
