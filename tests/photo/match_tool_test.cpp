// End-to-end tests of `match` on a rendered 3D scene with exact truth (wedge_scene.hpp), and
// `colmap mapper` on the database it writes (when colmap is installed).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <map>
#include <set>
#include <tuple>

#include "tk/io/camera_yaml.hpp"
#include "tk/io/colmap_database.hpp"
#include "tk/io/colmap_model.hpp"
#include "tk/testing/json.hpp"
#include "tk/testing/run_tool.hpp"
#include "tk/testing/temp_dir.hpp"
#include "wedge_scene.hpp"

namespace {

using tk::testing::RunTool;
using tk::testing::TempDir;

// The bars: >= 95 % of verified inliers within 2 px of the true transfer, >= 100 inliers
// between adjacent views.
constexpr double kTrueCorrespondencePx = 2.0;
constexpr double kMinTrueShare = 0.95;
constexpr int kMinAdjacentInliers = 100;
// SIFT localises an isolated Gaussian blob to a few hundredths of a pixel: a wrong pixel
// convention (0.5 px) cannot hide under this.
constexpr double kBlobCentreTolPx = 0.1;
// Randomized kd-trees with 128 checks find the exact nearest neighbour for most queries; the
// ratio test keeps a similar number of matches.
constexpr double kBbfShareOfExact = 0.85;

using tk::testing::ReadJson;

const tk::photo::testing::WedgeScene& Scene() {
  static const tk::photo::testing::WedgeScene scene;
  return scene;
}

// Shares of inliers of each pair that are true correspondences.
struct PairCheck {
  int inliers = 0;
  double true_share = 0;
};

PairCheck CheckPair(const tk::io::ColmapDatabase& db, std::uint32_t id1, std::uint32_t id2) {
  const auto kp1 = db.ReadKeypoints(id1), kp2 = db.ReadKeypoints(id2);
  const auto g = db.ReadTwoViewGeometry(id1, id2);
  PairCheck c;
  if (!g) return c;
  int good = 0;
  for (const auto& m : g->inlier_matches) {
    const auto& a = kp1[m.point2D_idx1];
    const auto& b = kp2[m.point2D_idx2];
    // Database keypoints are COLMAP pixels: OpenCV = COLMAP - 0.5.
    const auto hit = Scene().Cast(static_cast<int>(id1) - 1, {a.x - 0.5, a.y - 0.5});
    if (!hit) continue;
    const Eigen::Vector2d q = Scene().Project(static_cast<int>(id2) - 1, *hit);
    good += (q - Eigen::Vector2d(b.x - 0.5, b.y - 0.5)).norm() <= kTrueCorrespondencePx;
  }
  c.inliers = static_cast<int>(g->inlier_matches.size());
  c.true_share = c.inliers ? static_cast<double>(good) / c.inliers : 0.0;
  return c;
}

class MatchTool : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    std::filesystem::create_directories(*dir_ / "images");
    Scene().Render(*dir_ / "images");
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static std::filesystem::path Images() { return *dir_ / "images"; }
  static TempDir* dir_;
};
TempDir* MatchTool::dir_ = nullptr;

TEST_F(MatchTool, InliersAreTrueCorrespondences) {
  TempDir dir;
  const auto res = RunTool("match", {Images().string(), "-o", (dir / "db.db").string(), "--report",
                                     (dir / "r.json").string(), "--csv", (dir / "p.csv").string(),
                                     "--draw-pair", "view_01.png,view_02.png", "-q"});
  ASSERT_EQ(res.exit_code, 0) << res.err;
  tk::io::ColmapDatabase db(dir / "db.db", tk::io::ColmapDatabaseMode::kReadOnly);
  ASSERT_EQ(db.NumImages(), 5u);
  const auto images = db.ReadImages();
  EXPECT_EQ(images[0].name, "view_00.png");
  const auto report = ReadJson(dir / "r.json")["results"];
  ASSERT_EQ(report["pairs"].size(), 10u);  // exhaustive
  for (std::uint32_t i = 1; i <= 5; ++i) {
    for (std::uint32_t j = i + 1; j <= 5; ++j) {
      const PairCheck c = CheckPair(db, i, j);
      std::printf("pair %u-%u: %d inliers, %.1f %% true\n", i, j, c.inliers, 100 * c.true_share);
      if (j == i + 1) {
        EXPECT_GE(c.inliers, kMinAdjacentInliers) << i << "-" << j;
      }
      if (c.inliers > 0) {
        EXPECT_GE(c.true_share, kMinTrueShare) << i << "-" << j;
      }
    }
  }
  // Table 2 fields and their consistency.
  for (const auto& p : report["pairs"]) {
    const int tentative = p["tentative"], inliers = p["inliers"];
    EXPECT_LE(inliers, tentative);
    if (tentative > 0) {
      EXPECT_NEAR(p["inlier_ratio"].get<double>(), double(inliers) / tentative, 1e-12);
    }
    if (inliers > 0) {
      // OpenCV's F-RANSAC scores epipolar distance, the report Sampson distance, and the final F
      // is refit on the inliers: the residuals stay near, not strictly under, the threshold.
      EXPECT_LE(p["residual_px"]["max"].get<double>(), 2 * 4.0);
      EXPECT_LT(p["residual_px"]["median"].get<double>(), 1.0);
      EXPECT_LT(p["ratio_after"]["mean"].get<double>(), 0.8);
    }
  }
  std::ifstream csv(dir / "p.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header.rfind("image1,image2,tentative,inliers,inlier_ratio", 0), 0u);
  EXPECT_TRUE(std::filesystem::exists(dir / "db.view_01-view_02.png"));
}

TEST_F(MatchTool, ExactSearchesAgreeAndBbfIsClose) {
  TempDir dir;
  const std::vector<std::string> common = {(Images() / "view_01.png").string(),
                                           (Images() / "view_02.png").string(), "-q",
                                           "--max-features", "2000"};
  std::map<std::string, long> tentative;
  std::map<std::string, std::vector<tk::io::ColmapMatch>> matches;
  for (const std::string search : {"brute", "kdtree", "bbf"}) {
    auto args = common;
    for (const std::string& a : {std::string("--search"), search, std::string("-o"),
                                 (dir / (search + ".db")).string(), std::string("--report"),
                                 (dir / (search + ".json")).string()}) {
      args.push_back(a);
    }
    const auto res = RunTool("match", args);
    ASSERT_EQ(res.exit_code, 0) << res.err;
    tentative[search] = ReadJson(dir / (search + ".json"))["results"]["tentative_total"];
    tk::io::ColmapDatabase db(dir / (search + ".db"), tk::io::ColmapDatabaseMode::kReadOnly);
    matches[search] = db.ReadMatches(1, 2);
  }
  EXPECT_EQ(matches["brute"], matches["kdtree"]);  // both exact
  EXPECT_GE(tentative["bbf"], kBbfShareOfExact * tentative["brute"]);
  EXPECT_GT(tentative["brute"], 200);
}

TEST_F(MatchTool, KeypointsUseColmapPixelConvention) {
  TempDir dir;
  // Isolated Gaussian blobs at known OpenCV pixel centres on a flat background.
  const std::vector<cv::Point2d> centres = {{60, 50}, {150.25, 70.5}, {90.5, 140}};
  for (const char* name : {"a.png", "b.png"}) {
    cv::Mat img(200, 220, CV_32F, cv::Scalar(40));
    for (int y = 0; y < img.rows; ++y) {
      for (int x = 0; x < img.cols; ++x) {
        for (const auto& c : centres) {
          img.at<float>(y, x) += static_cast<float>(
              180 * std::exp(-((x - c.x) * (x - c.x) + (y - c.y) * (y - c.y)) / (2 * 4.0 * 4.0)));
        }
      }
    }
    cv::Mat u8;
    img.convertTo(u8, CV_8U);
    cv::imwrite((dir / name).string(), u8);
  }
  const auto res = RunTool("match", {(dir / "a.png").string(), (dir / "b.png").string(), "-o",
                                     (dir / "db.db").string(), "-q"});
  ASSERT_EQ(res.exit_code, 0) << res.err;
  tk::io::ColmapDatabase db(dir / "db.db", tk::io::ColmapDatabaseMode::kReadOnly);
  const auto kps = db.ReadKeypoints(1);
  for (const auto& c : centres) {
    double best = 1e9;
    for (const auto& k : kps) best = std::min(best, std::hypot(k.x - (c.x + 0.5), k.y - (c.y + 0.5)));
    EXPECT_LT(best, kBlobCentreTolPx) << c;

  }
}

// --max-features counts detections (a location and scale), each kept with up to
// --max-orientations of its orientations; --select picks the strongest or the largest scales.
// Checked against a run that keeps every detection of the same images.
TEST_F(MatchTool, BudgetCountsDetectionsWithTheirOrientations) {
  TempDir dir;
  // x, y and the scale in thousandths of a pixel (the scale read back from the affine shape
  // differs in the last bits between the orientations of one detection).
  using Detection = std::tuple<float, float, long>;
  const auto run = [&](const std::string& name, std::vector<std::string> extra) {
    std::vector<std::string> args = {Images().string(), "-o", (dir / name).string(), "-q"};
    args.insert(args.end(), extra.begin(), extra.end());
    const auto res = RunTool("match", args);
    EXPECT_EQ(res.exit_code, 0) << res.err;
    tk::io::ColmapDatabase db(dir / name, tk::io::ColmapDatabaseMode::kReadOnly);
    std::map<Detection, int> orientations;
    for (const auto& k : db.ReadKeypoints(1)) ++orientations[{k.x, k.y, std::lround(1000.0 * k.ComputeScale())}];
    return orientations;
  };
  const auto all = run("all.db", {"--max-features", "1000000", "--weak-budget", "1000000",
                                  "--max-orientations", "16"});
  constexpr int kBudget = 300;
  ASSERT_GT(all.size(), 2u * kBudget);
  int with_several = 0;
  for (const auto& [d, n] : all) with_several += n > 1;
  ASSERT_GT(with_several, 0) << "no detection with several orientations: the test proves nothing";
  for (const std::string select : {"strongest", "largest-scale"}) {
    SCOPED_TRACE(select);
    const auto kept = run(select + ".db", {"--max-features", std::to_string(kBudget), "--select", select});
    EXPECT_EQ(kept.size(), static_cast<std::size_t>(kBudget));
    long smallest_kept = 1L << 40;
    for (const auto& [d, n] : kept) {
      const auto it = all.find(d);
      ASSERT_NE(it, all.end()) << "a kept detection is not one of all";
      EXPECT_EQ(n, std::min(it->second, 4));  // the default --max-orientations
      smallest_kept = std::min(smallest_kept, std::get<2>(d));
    }
    if (select == "largest-scale") {
      for (const auto& [d, n] : all) {
        if (!kept.count(d)) {
          EXPECT_LE(std::get<2>(d), smallest_kept) << "a larger detection was dropped";
        }
      }
    }
  }
  // One orientation each; and 0, the budget over keypoints.
  const auto one = run("one.db", {"--max-features", std::to_string(kBudget), "--max-orientations", "1"});
  EXPECT_EQ(one.size(), static_cast<std::size_t>(kBudget));
  for (const auto& [d, n] : one) EXPECT_EQ(n, 1);
  const auto keypoints = run("keypoints.db", {"--max-features", std::to_string(kBudget), "--max-orientations", "0"});
  int total = 0;
  for (const auto& [d, n] : keypoints) total += n;
  EXPECT_EQ(total, kBudget);
}

// The two tiers: detections weaker than --strong-contrast are kept only while the image's total
// stays within --weak-budget; the strong ones all (within --max-features).
TEST_F(MatchTool, WeakDetectionsFillOnlyTheWeakBudget) {
  TempDir dir;
  const auto run = [&](const std::string& name, std::vector<std::string> extra) {
    // The test images' texture is crisp: at 0.01 every detection is strong, at 0.03 not.
    std::vector<std::string> args = {Images().string(), "-o", (dir / name).string(), "-q",
                                     "--max-features", "1000000", "--strong-contrast", "0.03"};
    args.insert(args.end(), extra.begin(), extra.end());
    const auto res = RunTool("match", args);
    EXPECT_EQ(res.exit_code, 0) << res.err;
    tk::io::ColmapDatabase db(dir / name, tk::io::ColmapDatabaseMode::kReadOnly);
    std::set<std::pair<float, float>> at;
    for (const auto& k : db.ReadKeypoints(1)) at.insert({k.x, k.y});
    return at;
  };
  const auto all = run("all.db", {"--weak-budget", "1000000"});
  const auto strong = run("strong.db", {"--weak-budget", "0"});
  // The strong tier is what a detector at that threshold finds (cv::SIFT's candidates below
  // half its threshold are not even interpolated, so a few may differ).
  const auto at_strong_threshold = run("threshold.db", {"--contrast-threshold", "0.03", "--weak-budget", "0"});
  ASSERT_GT(all.size(), strong.size() + 200) << "too few weak detections: the test proves nothing";
  EXPECT_NEAR(static_cast<double>(strong.size()), static_cast<double>(at_strong_threshold.size()),
              0.02 * static_cast<double>(strong.size()));
  for (const auto& p : strong) EXPECT_TRUE(all.count(p));
  // A weak budget of the strong count + 100 adds 100 weak detections' locations at most, and
  // keeps every strong one.
  const int budget = static_cast<int>(strong.size()) + 100;
  const auto tiered = run("tiered.db", {"--weak-budget", std::to_string(budget)});
  EXPECT_GT(tiered.size(), strong.size());
  EXPECT_LE(tiered.size(), static_cast<std::size_t>(budget));
  for (const auto& p : strong) EXPECT_TRUE(tiered.count(p));
}

TEST_F(MatchTool, SequentialAndListPairs) {
  TempDir dir;
  auto res = RunTool("match", {Images().string(), "-o", (dir / "s.db").string(), "--sequential",
                               "1", "--report", (dir / "s.json").string(), "-q",
                               "--max-features", "1000"});
  ASSERT_EQ(res.exit_code, 0) << res.err;
  EXPECT_EQ(ReadJson(dir / "s.json")["results"]["pairs"].size(), 4u);
  tk::testing::WriteBytes(dir / "pairs.txt", "# stations\nview_00.png view_02.png\n\nview_03.png view_01.png\n");
  res = RunTool("match", {Images().string(), "-o", (dir / "l.db").string(), "--pairs",
                          (dir / "pairs.txt").string(), "--report", (dir / "l.json").string(), "-q",
                          "--max-features", "1000"});
  ASSERT_EQ(res.exit_code, 0) << res.err;
  const auto pairs = ReadJson(dir / "l.json")["results"]["pairs"];
  ASSERT_EQ(pairs.size(), 2u);
  EXPECT_EQ(pairs[1]["image1"], "view_01.png");
  EXPECT_EQ(pairs[1]["image2"], "view_03.png");
}

TEST_F(MatchTool, CalibratedPairsGetEssentialMatrixAndPose) {
  TempDir dir;
  tk::io::CameraIntrinsicsFile cam;
  cam.image_width = Scene().width_px;
  cam.image_height = Scene().height_px;
  cam.camera_matrix << Scene().f_px, 0, Scene().cx_px, 0, Scene().f_px, Scene().cy_px, 0, 0, 1;
  tk::io::WriteCameraYaml(dir / "camera.yml", cam);
  const auto res = RunTool("match", {(Images() / "view_01.png").string(),
                                     (Images() / "view_02.png").string(), "-o",
                                     (dir / "db.db").string(), "--camera",
                                     (dir / "camera.yml").string(), "-q"});
  ASSERT_EQ(res.exit_code, 0) << res.err;
  tk::io::ColmapDatabase db(dir / "db.db", tk::io::ColmapDatabaseMode::kReadOnly);
  EXPECT_EQ(db.NumCameras(), 1u);
  const auto g = db.ReadTwoViewGeometry(1, 2);
  ASSERT_TRUE(g);
  EXPECT_EQ(g->config, tk::io::ColmapTwoViewConfig::kCalibrated);
  // Camera 2 sits 0.6 m to the right of camera 1: cam2_from_cam1 translates by -x (unit length).
  const Eigen::Vector3d t = g->cam2_from_cam1.translation.normalized();
  EXPECT_GT(-t.x(), 0.99) << t.transpose();
  // The cameras do not rotate. E is refined on its inliers: before that (a 5-point model of a
  // minimal sample) this short baseline (0.6 m at 4-5.8 m) left ~1 deg.
  constexpr double kRotationTolDeg = 0.1;
  const double rotation_deg = Eigen::AngleAxisd(g->cam2_from_cam1.rotation).angle() * 180 / M_PI;
  std::printf("calibrated pair: rotation error %.4f deg\n", rotation_deg);
  EXPECT_LT(rotation_deg, kRotationTolDeg);
}

// Same --seed, any --threads: identical databases (RANSAC is seeded per pair from the seed and
// the image ids; OpenCV's own RANSAC generator is not used). Calibrated, so E's path runs too.
TEST_F(MatchTool, SameSeedWritesIdenticalDatabasesAtAnyThreadCount) {
  TempDir dir;
  tk::io::CameraIntrinsicsFile cam;
  cam.image_width = Scene().width_px;
  cam.image_height = Scene().height_px;
  cam.camera_matrix << Scene().f_px, 0, Scene().cx_px, 0, Scene().f_px, Scene().cy_px, 0, 0, 1;
  tk::io::WriteCameraYaml(dir / "camera.yml", cam);
  auto run = [&](const std::string& name, const std::string& threads, const std::string& seed) {
    const auto res = RunTool("match", {Images().string(), "-o", (dir / name).string(), "--camera",
                                       (dir / "camera.yml").string(), "--max-features", "1500",
                                       "--threads", threads, "--seed", seed, "-q"});
    EXPECT_EQ(res.exit_code, 0) << res.err;
    std::ifstream in(dir / name, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  };
  const std::string a = run("a.db", "1", "7"), b = run("b.db", "2", "7"), c = run("c.db", "2", "7");
  ASSERT_FALSE(a.empty());
  EXPECT_TRUE(a == b) << "--threads 1 and 2 gave different databases";
  EXPECT_TRUE(b == c) << "two runs with --threads 2 gave different databases";
  tk::io::ColmapDatabase da(dir / "a.db", tk::io::ColmapDatabaseMode::kReadOnly);
  const auto ga = da.ReadAllTwoViewGeometries();
  EXPECT_EQ(ga.size(), 10u);  // 5 images, exhaustive
}

TEST_F(MatchTool, BadInputs) {
  TempDir dir;
  // Unreadable image: exit 1, names the file, no database left behind.
  tk::testing::WriteBytes(dir / "broken.png", "not a png");
  auto res = RunTool("match", {(Images() / "view_00.png").string(), (dir / "broken.png").string(),
                               "-o", (dir / "db.db").string(), "-q"});
  EXPECT_EQ(res.exit_code, 1);
  EXPECT_NE(res.err.find("broken.png"), std::string::npos) << res.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "db.db"));
  // Pair list naming an unknown image.
  tk::testing::WriteBytes(dir / "pairs.txt", "view_00.png nope.png\n");
  res = RunTool("match", {Images().string(), "-o", (dir / "db.db").string(), "--pairs",
                          (dir / "pairs.txt").string(), "-q"});
  EXPECT_EQ(res.exit_code, 1);
  EXPECT_NE(res.err.find("pairs.txt:1"), std::string::npos) << res.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "db.db"));
  // Empty folder, missing file.
  std::filesystem::create_directories(dir / "empty");
  res = RunTool("match", {(dir / "empty").string(), "-o", (dir / "db.db").string(), "-q"});
  EXPECT_EQ(res.exit_code, 1);
  EXPECT_NE(res.err.find("empty"), std::string::npos) << res.err;
  // Camera file for another image size.
  tk::io::CameraIntrinsicsFile cam;
  cam.image_width = 640;
  cam.image_height = 480;
  cam.camera_matrix << 500, 0, 320, 0, 500, 240, 0, 0, 1;
  tk::io::WriteCameraYaml(dir / "camera.yml", cam);
  res = RunTool("match", {Images().string(), "-o", (dir / "db.db").string(), "--camera",
                          (dir / "camera.yml").string(), "-q"});
  EXPECT_EQ(res.exit_code, 1);
  EXPECT_NE(res.err.find("view_00.png"), std::string::npos) << res.err;
  // Usage errors.
  res = RunTool("match", {Images().string(), "-o", (dir / "db.db").string(), "--ratio", "1.5"});
  EXPECT_EQ(res.exit_code, 2);
  EXPECT_FALSE(std::filesystem::exists(dir / "db.db"));
  res = RunTool("match", {Images().string(), "-o", (dir / "db.db").string(), "--max-orientations", "-1"});
  EXPECT_EQ(res.exit_code, 2);
  EXPECT_NE(res.err.find("--max-orientations must be >= 0"), std::string::npos) << res.err;
  res = RunTool("match", {Images().string(), "-o", (dir / "db.db").string(), "--weak-budget", "-1"});
  EXPECT_EQ(res.exit_code, 2);
  EXPECT_NE(res.err.find("--weak-budget must be >= 0"), std::string::npos) << res.err;
  res = RunTool("match", {Images().string(), "-o", (dir / "db.db").string(), "--strong-contrast", "-0.1"});
  EXPECT_EQ(res.exit_code, 2);
  EXPECT_NE(res.err.find("--strong-contrast must be >= 0"), std::string::npos) << res.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "db.db"));
  res = RunTool("match", {Images().string(), "-o", (dir / "db.db").string(), "--pooling-sizes", "1.4", "0.7"});
  EXPECT_EQ(res.exit_code, 2);
  EXPECT_NE(res.err.find("--pooling-sizes: the smallest must be > 0 and at most the largest"), std::string::npos)
      << res.err;
  res = RunTool("match", {Images().string(), "-o", (dir / "db.db").string(), "--pooling-sizes", "0.7", "6"});
  EXPECT_EQ(res.exit_code, 2);
  EXPECT_NE(res.err.find("--pooling-sizes: the largest must be at most 4"), std::string::npos) << res.err;
  res = RunTool("match", {Images().string(), "-o", (dir / "db.db").string(), "--select", "biggest"});
  EXPECT_EQ(res.exit_code, 2);
  EXPECT_FALSE(std::filesystem::exists(dir / "db.db"));
}

// The preflight check (docs/cli.md "Memory"): two 12 MP photos on 2 threads need two SIFT scale
// spaces, about 5.9 GB; under a 2 GB address-space limit match stops before the extraction with one
// line naming the first photo, and leaves no database. With --max-image-size 800 the same photos
// pass the check.
TEST_F(MatchTool, RefusesPhotosWhoseScaleSpacesDoNotFitTheMemoryLimit) {
  TempDir dir;
  cv::Mat big(3000, 4000, CV_8UC1);
  cv::randu(big, 0, 255);
  std::filesystem::create_directories(dir / "big");
  cv::imwrite((dir / "big/a.png").string(), big);
  cv::imwrite((dir / "big/b.png").string(), big);
  constexpr std::uint64_t kLimit = 2'000'000'000;
  auto r = tk::testing::RunToolWithAddressLimit(
      "match", {(dir / "big").string(), "-o", (dir / "db.db").string(), "--threads", "2", "-q"}, kLimit);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_EQ(r.err.rfind("match: error: " + (dir / "big/a.png").string() + ": needs about ", 0), 0u) << r.err;
  EXPECT_NE(r.err.find("2 images of 4000 x 3000 px on 2 threads"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << r.err;  // one line
  EXPECT_FALSE(std::filesystem::exists(dir / "db.db"));
  r = tk::testing::RunToolWithAddressLimit("match", {(dir / "big").string(), "-o", (dir / "db.db").string(),
                                                     "--threads", "2", "--max-image-size", "800", "-q"},
                                           kLimit);
  EXPECT_EQ(r.err.find("needs about"), std::string::npos) << r.err;
}

bool HaveColmap() { return std::system("command -v colmap > /dev/null 2>&1") == 0; }

TEST_F(MatchTool, ColmapMapperReconstructsFromOurDatabase) {
  if (!HaveColmap()) GTEST_SKIP() << "colmap is not installed (scripts/setup installs it)";
  TempDir dir;
  auto res = RunTool("match", {Images().string(), "-o", (dir / "db.db").string(), "-q",
                               "--max-features", "3000"});
  ASSERT_EQ(res.exit_code, 0) << res.err;
  std::filesystem::create_directories(dir / "sparse");
  const std::string cmd = "QT_QPA_PLATFORM=offscreen colmap mapper --database_path '" +
                          (dir / "db.db").string() + "' --image_path '" + Images().string() +
                          "' --output_path '" + (dir / "sparse").string() +
                          "' --Mapper.num_threads 2 > '" + (dir / "mapper.log").string() +
                          "' 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << tk::testing::ReadBytes(dir / "mapper.log");
  ASSERT_TRUE(std::filesystem::exists(dir / "sparse" / "0"))
      << tk::testing::ReadBytes(dir / "mapper.log");
  const auto model = tk::io::ReadColmapModel(dir / "sparse" / "0");
  EXPECT_EQ(model.images.size(), 5u);
  EXPECT_GT(model.points3D.size(), 200u);
}

}  // namespace
