// match on the real image pairs with ground truth that Debian's opencv-doc ships: verified
// inliers within 2 px of the truth, against the counts COLMAP 3.8 (CPU, default options)
// verifies on the same pairs (measured by scripts/bench-match-real, which runs both side by
// side: docs/match.md "Real photographs"). The bar is at least COLMAP's true inliers.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "tk/io/colmap_database.hpp"
#include "tk/testing/run_tool.hpp"
#include "tk/testing/temp_dir.hpp"

namespace {

namespace fs = std::filesystem;
using tk::testing::RunTool;
using tk::testing::TempDir;

constexpr double kTruthPx = 2.0;

fs::path DataDir() {
  const char* env = std::getenv("OPENCV_DATA");
  return env ? fs::path(env) : fs::path("/usr/share/doc/opencv-doc/examples/data");
}

struct PairMatches {
  std::vector<tk::io::ColmapKeypoint> a, b;
  std::vector<tk::io::ColmapMatch> inliers;
};

// Runs match with its defaults on the two images; keypoints in OpenCV's convention (the centre
// of the top-left pixel at 0, as the truths use) and the verified matches, a -> b.
PairMatches MatchPair(const TempDir& dir, const std::string& a, const std::string& b) {
  const fs::path images = dir / "images";
  fs::create_directories(images);
  fs::copy_file(DataDir() / a, images / a);
  fs::copy_file(DataDir() / b, images / b);
  const fs::path db_path = dir / "pair.db";
  const auto r = RunTool("match", {images.string(), "-o", db_path.string(), "-q"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  PairMatches out;
  if (r.exit_code != 0) return out;
  const tk::io::ColmapDatabase db(db_path, tk::io::ColmapDatabaseMode::kReadOnly);
  const auto ia = db.FindImage(a)->image_id, ib = db.FindImage(b)->image_id;
  out.a = db.ReadKeypoints(ia);
  out.b = db.ReadKeypoints(ib);
  for (auto* k : {&out.a, &out.b}) {
    for (auto& p : *k) {
      p.x -= 0.5f;
      p.y -= 0.5f;
    }
  }
  if (const auto g = db.ReadTwoViewGeometry(ia, ib)) out.inliers = g->inlier_matches;
  return out;
}

#define SKIP_WITHOUT(file)                                                                     \
  if (!fs::exists(DataDir() / (file))) GTEST_SKIP() << (DataDir() / (file)).string()           \
                                                    << " is absent (Debian's opencv-doc): no real pair to test"

// graf1 -> graf3: a planar wall seen about 40 deg apart; truth the homography H1to3p.xml.
// COLMAP verifies 724-728 inliers there, 501-506 of them within 2 px (the rest are repeated
// letters that pass an epipolar check on a plane).
TEST(MatchOnRealPairs, GrafVerifiesAtLeastColmapsTrueInliers) {
  SKIP_WITHOUT("graf1.png");
  TempDir dir;
  const auto m = MatchPair(dir, "graf1.png", "graf3.png");
  cv::Mat h;
  cv::FileStorage(DataDir() / "H1to3p.xml", cv::FileStorage::READ)["H13"] >> h;
  ASSERT_EQ(h.rows, 3);
  int good = 0;
  for (const auto& x : m.inliers) {
    const auto& p = m.a[x.point2D_idx1];
    const auto& q = m.b[x.point2D_idx2];
    const double w = h.at<double>(2, 0) * p.x + h.at<double>(2, 1) * p.y + h.at<double>(2, 2);
    const double u = (h.at<double>(0, 0) * p.x + h.at<double>(0, 1) * p.y + h.at<double>(0, 2)) / w;
    const double v = (h.at<double>(1, 0) * p.x + h.at<double>(1, 1) * p.y + h.at<double>(1, 2)) / w;
    good += std::hypot(u - q.x, v - q.y) <= kTruthPx;
  }
  std::printf("graf: %zu verified, %d within %.0f px of the homography\n", m.inliers.size(), good, kTruthPx);
  constexpr int kColmapTrue = 506;
  EXPECT_GE(good, kColmapTrue);
}

// aloeL -> aloeR: a rectified Middlebury pair; truth the same row and the disparity aloeGT.png
// (0: unknown, not counted). COLMAP verifies 6,481-6,490 inliers, 6,343-6,352 of them true.
TEST(MatchOnRealPairs, AloeVerifiesAtLeastColmapsTrueInliers) {
  SKIP_WITHOUT("aloeGT.png");
  TempDir dir;
  const auto m = MatchPair(dir, "aloeL.jpg", "aloeR.jpg");
  const cv::Mat gt = cv::imread((DataDir() / "aloeGT.png").string(), cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(gt.empty());
  int good = 0, checked = 0;
  for (const auto& x : m.inliers) {
    const auto& p = m.a[x.point2D_idx1];
    const auto& q = m.b[x.point2D_idx2];
    const int xi = static_cast<int>(std::lround(p.x)), yi = static_cast<int>(std::lround(p.y));
    if (xi < 0 || yi < 0 || xi >= gt.cols || yi >= gt.rows || gt.at<std::uint8_t>(yi, xi) == 0) continue;
    ++checked;
    good += std::abs(p.y - q.y) <= kTruthPx && std::abs((p.x - q.x) - gt.at<std::uint8_t>(yi, xi)) <= kTruthPx;
  }
  std::printf("aloe: %zu verified, %d checked, %d true\n", m.inliers.size(), checked, good);
  constexpr int kColmapTrue = 6352;
  EXPECT_GE(good, kColmapTrue);
  // COLMAP's true share there is 99.4 %, ours 99.2 % (pooling took it from 99.4 %): the wrong
  // matches stay under 1 %.
  EXPECT_GE(static_cast<double>(good) / checked, 0.99);
}

}  // namespace
