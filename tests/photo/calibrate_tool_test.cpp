// End-to-end tests of `calibrate` on `synth chessboard` views with known intrinsics.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "tk/io/camera_yaml.hpp"
#include "tk/testing/json.hpp"
#include "tk/testing/run_tool.hpp"
#include "tk/testing/temp_dir.hpp"

namespace {

using tk::testing::RunTool;
using tk::testing::TempDir;

// The bar for fx, fy, cx, cy.
constexpr double kIntrinsicsTolRel = 0.005;
// Distortion: with 12 views of 640 x 480 px, 2 DN noise and 0.7 px blur, the corner noise
// (~0.03 px) leaves k1 determined to ~1e-3 and k2 to a few 1e-3 (k2 trades off against the focal
// length); p1, p2 to better than 1e-4 (seen: 3e-5 and 7e-5). Tolerances are ~3x what was seen,
// and the tangential one stays below half the true |p2| (5e-4), so p = 0 cannot pass.
constexpr double kK1Tol = 0.005;
constexpr double kK2Tol = 0.02;
constexpr double kPTol = 2e-4;
// The report's RMS recomputed from the written files agrees to float rounding of the corners.
constexpr double kRmsRecomputeTolPx = 1e-5;

using tk::testing::ReadJson;

std::vector<std::string> SynthArgs(const std::filesystem::path& out, const std::string& board,
                                   int views) {
  return {"--seed", "11", "-q", "chessboard", "-o", out.string(), "--board", board,
          "--views", std::to_string(views), "--width-px", "640", "--height-px", "480",
          "--fx-px", "560", "--fy-px", "565", "--cx-px", "330.5", "--cy-px", "236"};
}

TEST(CalibrateTool, RecoversSynthChessboardIntrinsics) {
  TempDir dir;
  auto res = RunTool("synth", SynthArgs(dir / "board", "chessboard", 12));
  ASSERT_EQ(res.exit_code, 0) << res.err;
  res = RunTool("calibrate", {(dir / "board" / "images").string(), "-o",
                              (dir / "camera.yml").string(), "--report", (dir / "r.json").string(),
                              "--errors-png", (dir / "errors.png").string(), "--poses-png",
                              (dir / "poses.png").string(), "-q"});
  ASSERT_EQ(res.exit_code, 0) << res.err;
  const auto truth = tk::io::ReadCameraYaml(dir / "board" / "camera.yml");
  const auto got = tk::io::ReadCameraYaml(dir / "camera.yml");
  const auto& Kt = truth.camera_matrix;
  const auto& K = got.camera_matrix;
  for (auto [r, c] : {std::pair{0, 0}, {1, 1}, {0, 2}, {1, 2}}) {
    EXPECT_NEAR(K(r, c), Kt(r, c), kIntrinsicsTolRel * Kt(r, c)) << r << "," << c;
  }
  const auto& d = got.distortion_coefficients;
  const auto& dt = truth.distortion_coefficients;
  EXPECT_NEAR(d(0), dt(0), kK1Tol);
  EXPECT_NEAR(d(1), dt(1), kK2Tol);
  EXPECT_NEAR(d(2), dt(2), kPTol);
  EXPECT_NEAR(d(3), dt(3), kPTol);
  EXPECT_EQ(d(4), 0.0);  // k3 fixed by default
  std::printf("fx %.3f/%.3f fy %.3f/%.3f cx %.3f/%.3f cy %.3f/%.3f k1 %.5f/%.5f k2 %.5f/%.5f "
              "p1 %.6f/%.6f p2 %.6f/%.6f rms %.4f\n",
              K(0, 0), Kt(0, 0), K(1, 1), Kt(1, 1), K(0, 2), Kt(0, 2), K(1, 2), Kt(1, 2), d(0),
              dt(0), d(1), dt(1), d(2), dt(2), d(3), dt(3), *got.avg_reprojection_error);

  // The RMS equals a reprojection with cv::projectPoints from the written YAML (K, distortion,
  // extrinsics) of the corners the report lists.
  const auto report = ReadJson(dir / "r.json")["results"];
  const auto& views = report["views"];
  ASSERT_EQ(static_cast<Eigen::Index>(views.size()), got.extrinsic_parameters.rows());
  ASSERT_EQ(views.size(), got.per_view_reprojection_errors.size());
  cv::Mat Kcv(3, 3, CV_64F), dcv(5, 1, CV_64F);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) Kcv.at<double>(r, c) = K(r, c);
  }
  for (int k = 0; k < 5; ++k) dcv.at<double>(k) = d(k);
  double sum_sq = 0;
  std::size_t n = 0;
  for (std::size_t v = 0; v < views.size(); ++v) {
    const int row = views[v]["extrinsics_row"];
    const auto& e = got.extrinsic_parameters;
    const cv::Vec3d rvec(e(row, 0), e(row, 1), e(row, 2)), tvec(e(row, 3), e(row, 4), e(row, 5));
    std::vector<cv::Point3d> board;
    std::vector<cv::Point2d> corners, projected;
    for (const auto& p : views[v]["board_points_m"]) board.emplace_back(p[0], p[1], p[2]);
    for (const auto& p : views[v]["corners_px_opencv"]) corners.emplace_back(p[0], p[1]);
    cv::projectPoints(board, rvec, tvec, Kcv, dcv, projected);
    double view_sq = 0;
    for (std::size_t k = 0; k < corners.size(); ++k) {
      view_sq += std::pow(cv::norm(projected[k] - corners[k]), 2);
    }
    EXPECT_NEAR(std::sqrt(view_sq / corners.size()), got.per_view_reprojection_errors[v],
                kRmsRecomputeTolPx);
    sum_sq += view_sq;
    n += corners.size();
  }
  EXPECT_NEAR(std::sqrt(sum_sq / n), *got.avg_reprojection_error, kRmsRecomputeTolPx);
  EXPECT_NEAR(report["rms_px"].get<double>(), *got.avg_reprojection_error, 1e-12);
  EXPECT_LT(*got.avg_reprojection_error, 0.1);
  EXPECT_TRUE(std::filesystem::file_size(dir / "errors.png") > 1000);
  EXPECT_TRUE(std::filesystem::file_size(dir / "poses.png") > 1000);

  // Undistortion: in the undistorted view the board's corners are a homography of the board
  // (pinhole camera, planar board); in the original they are not (the distortion bends them).
  res = RunTool("calibrate", {"--undistort", (dir / "camera.yml").string(),
                              (dir / "board" / "images" / "view_000.png").string(), "-o",
                              (dir / "undist").string(), "-q"});
  ASSERT_EQ(res.exit_code, 0) << res.err;
  EXPECT_TRUE(std::filesystem::exists(dir / "undist" / "camera.yml"));
  auto homography_residual = [](const std::filesystem::path& image) {
    const cv::Mat grey = cv::imread(image.string(), cv::IMREAD_GRAYSCALE);
    std::vector<cv::Point2f> found, board;
    if (grey.empty() || !cv::findChessboardCorners(grey, cv::Size(9, 6), found)) return 1e9;
    cv::cornerSubPix(grey, found, cv::Size(5, 5), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-4));
    for (int j = 0; j < 6; ++j) {
      for (int i = 0; i < 9; ++i) board.emplace_back(static_cast<float>(i), static_cast<float>(j));
    }
    const cv::Mat H = cv::findHomography(board, found, 0);
    std::vector<cv::Point2f> mapped;
    cv::perspectiveTransform(board, mapped, H);
    double worst = 0;
    for (std::size_t k = 0; k < found.size(); ++k) {
      worst = std::max(worst, static_cast<double>(cv::norm(mapped[k] - found[k])));
    }
    return worst;
  };
  const double distorted = homography_residual(dir / "board" / "images" / "view_000.png");
  const double undistorted = homography_residual(dir / "undist" / "view_000.png");
  std::printf("homography residual: original %.3f px, undistorted %.3f px\n", distorted,
              undistorted);
  // Seen: 0.81 px before, 0.12 px after (corner noise with a fixed 5 px window + resampling).
  constexpr double kPinholeResidualTolPx = 0.2;
  EXPECT_LT(undistorted, kPinholeResidualTolPx);
  EXPECT_LT(3 * undistorted, distorted);
}

TEST(CalibrateTool, CharucoBoard) {
  TempDir dir;
  auto args = SynthArgs(dir / "board", "charuco", 8);
  for (const char* a : {"--cols", "7", "--rows", "5"}) args.push_back(a);
  auto res = RunTool("synth", args);
  ASSERT_EQ(res.exit_code, 0) << res.err;
  res = RunTool("calibrate", {(dir / "board" / "images").string(), "-o",
                              (dir / "camera.yml").string(), "--board", "charuco", "--cols", "7",
                              "--rows", "5", "-q"});
  ASSERT_EQ(res.exit_code, 0) << res.err;
  const auto& Kt = tk::io::ReadCameraYaml(dir / "board" / "camera.yml").camera_matrix;
  const auto& K = tk::io::ReadCameraYaml(dir / "camera.yml").camera_matrix;
  constexpr double kCharucoTolRel = 0.01;  // fewer corners per view, 8 views
  for (auto [r, c] : {std::pair{0, 0}, {1, 1}, {0, 2}, {1, 2}}) {
    EXPECT_NEAR(K(r, c), Kt(r, c), kCharucoTolRel * Kt(r, c)) << r << "," << c;
  }
}

// OpenCV's sample chessboards (9 x 6 inner corners, 640 x 480 px webcam JPEGs, squares 20-45 px
// with strong foreshortening in some views): the default corner-window rule must do as well as
// the best fixed window, which a user could only find by trying. Bar: within 10 % of the best of
// the fixed half-windows 5..9 px (those an expert would try; 3 and 11 px are far worse), both
// sets. Seen: right 0.181 px (best fixed 0.189 at 7 px), left 0.176 px (0.180 at 8 px).
TEST(CalibrateTool, RealChessboardsWindowRuleMatchesBestFixedWindow) {
  const std::filesystem::path data = "/usr/share/doc/opencv-doc/examples/data";
  constexpr double kRmsBarFactor = 1.10;
  for (const std::string set : {"right", "left"}) {
    std::vector<std::string> images;
    for (const char* n : {"01", "02", "03", "04", "05", "06", "07", "08", "09", "11", "12", "13",
                          "14"}) {
      images.push_back((data / (set + n + ".jpg")).string());
    }
    for (const auto& im : images) {
      if (!std::filesystem::exists(im)) {
        GTEST_SKIP() << "opencv-doc sample chessboards are not installed (" << im
                     << "): scripts/setup installs opencv-doc";
      }
    }
    TempDir dir;
    auto rms = [&](const std::vector<std::string>& extra) {
      auto args = images;
      for (const char* a : {"-q", "-o"}) args.push_back(a);
      args.push_back((dir / "camera.yml").string());
      args.insert(args.end(), extra.begin(), extra.end());
      const auto res = RunTool("calibrate", args);
      EXPECT_EQ(res.exit_code, 0) << res.err;
      return res.exit_code == 0 ? *tk::io::ReadCameraYaml(dir / "camera.yml").avg_reprojection_error
                                : 1e9;
    };
    double best_fixed = 1e9;
    int best_px = 0;
    for (int px = 5; px <= 9; ++px) {
      const double r = rms({"--subpix-window-px", std::to_string(px)});
      if (r < best_fixed) best_fixed = r, best_px = px;
    }
    const double rule = rms({});
    std::printf("%s: default rule RMS %.4f px, best fixed half-window %d px RMS %.4f px\n",
                set.c_str(), rule, best_px, best_fixed);
    EXPECT_LT(rule, kRmsBarFactor * best_fixed) << set;
  }
}

// The same rule on synthetic boards, where the truth is known: four scenes (640 x 480 px twice,
// 1280 x 960 and 1600 x 1200 px, 12 views each), the error of fx, fy, cx, cy against the truth
// (RMS of the four, in px) averaged over the scenes. One scene alone does not rank the windows
// (corner noise moves the intrinsics by a few tenths of a pixel either way), four do. Bar: the
// rule's mean error within 10 % of the best fixed half-window 5..11 px (seen: rule 0.206 px,
// best fixed 0.209 px at 9 px; 5 px 0.277 px).
TEST(CalibrateTool, SynthChessboardsWindowRuleMatchesBestFixedWindow) {
  constexpr double kErrorBarFactor = 1.10;
  struct Scene {
    int seed, width, height;
    double fx, fy, cx, cy;
  };
  const Scene scenes[] = {{11, 640, 480, 560, 565, 330.5, 236},
                          {12, 640, 480, 560, 565, 330.5, 236},
                          {13, 1280, 960, 1120, 1130, 661, 472},
                          {14, 1600, 1200, 1400, 1410, 805, 598}};
  const std::vector<int> fixed_px = {5, 7, 9, 11};
  std::vector<double> fixed_error(fixed_px.size(), 0.0);
  double rule_error = 0;
  for (const Scene& s : scenes) {
    TempDir dir;
    const auto num = [](double v) { return std::to_string(v); };
    auto res = RunTool("synth", {"--seed", std::to_string(s.seed), "-q", "chessboard", "-o",
                                 (dir / "board").string(), "--views", "12", "--width-px",
                                 std::to_string(s.width), "--height-px", std::to_string(s.height),
                                 "--fx-px", num(s.fx), "--fy-px", num(s.fy), "--cx-px", num(s.cx),
                                 "--cy-px", num(s.cy)});
    ASSERT_EQ(res.exit_code, 0) << res.err;
    const auto truth = tk::io::ReadCameraYaml(dir / "board" / "camera.yml").camera_matrix;
    auto error = [&](const std::vector<std::string>& extra) {
      std::vector<std::string> args = {(dir / "board" / "images").string(), "-q", "-o",
                                       (dir / "camera.yml").string()};
      args.insert(args.end(), extra.begin(), extra.end());
      const auto run = RunTool("calibrate", args);
      EXPECT_EQ(run.exit_code, 0) << run.err;
      if (run.exit_code != 0) return 1e9;
      const auto K = tk::io::ReadCameraYaml(dir / "camera.yml").camera_matrix;
      double sum_sq = 0;
      for (auto [r, c] : {std::pair{0, 0}, {1, 1}, {0, 2}, {1, 2}}) {
        sum_sq += std::pow(K(r, c) - truth(r, c), 2);
      }
      return std::sqrt(sum_sq / 4);
    };
    rule_error += error({}) / std::size(scenes);
    for (std::size_t k = 0; k < fixed_px.size(); ++k) {
      fixed_error[k] +=
          error({"--subpix-window-px", std::to_string(fixed_px[k])}) / std::size(scenes);
    }
  }
  const auto best = std::min_element(fixed_error.begin(), fixed_error.end());
  std::printf("mean intrinsics error: default rule %.3f px, best fixed half-window %d px %.3f px\n",
              rule_error, fixed_px[best - fixed_error.begin()], *best);
  EXPECT_LT(rule_error, kErrorBarFactor * *best);
}

TEST(CalibrateTool, BadInputs) {
  TempDir dir;
  auto res = RunTool("synth", SynthArgs(dir / "board", "chessboard", 3));
  ASSERT_EQ(res.exit_code, 0) << res.err;
  const auto images = dir / "board" / "images";
  const auto out = (dir / "camera.yml").string();
  // Empty folder.
  std::filesystem::create_directories(dir / "empty");
  res = RunTool("calibrate", {(dir / "empty").string(), "-o", out, "-q"});
  EXPECT_EQ(res.exit_code, 1);
  EXPECT_NE(res.err.find("empty"), std::string::npos) << res.err;
  // Unreadable image.
  tk::testing::WriteBytes(dir / "broken.png", "\x89PNG truncated");
  res = RunTool("calibrate", {images.string(), (dir / "broken.png").string(), "-o", out, "-q"});
  EXPECT_EQ(res.exit_code, 1);
  EXPECT_NE(res.err.find("broken.png"), std::string::npos) << res.err;
  // Mixed sizes.
  cv::imwrite((dir / "small.png").string(), cv::Mat(100, 120, CV_8U, cv::Scalar(128)));
  res = RunTool("calibrate", {images.string(), (dir / "small.png").string(), "-o", out, "-q"});
  EXPECT_EQ(res.exit_code, 1);
  EXPECT_NE(res.err.find("small.png"), std::string::npos) << res.err;
  // No board anywhere (wrong corner count).
  res = RunTool("calibrate", {images.string(), "--cols", "5", "--rows", "4", "-o", out, "-q"});
  EXPECT_EQ(res.exit_code, 1);
  EXPECT_NE(res.err.find("no board found"), std::string::npos) << res.err;
  // Too few views: a blank image rejected, 3 left of --min-views 4.
  cv::imwrite((dir / "blank.png").string(), cv::Mat(480, 640, CV_8U, cv::Scalar(128)));
  res = RunTool("calibrate", {images.string(), (dir / "blank.png").string(), "--min-views", "4",
                              "-o", out, "-q"});
  EXPECT_EQ(res.exit_code, 1);
  EXPECT_NE(res.err.find("only 3"), std::string::npos) << res.err;
  EXPECT_FALSE(std::filesystem::exists(out));
  // A rejected view is listed, not fatal.
  res = RunTool("calibrate", {images.string(), (dir / "blank.png").string(), "-o", out,
                              "--report", (dir / "r.json").string(), "-q"});
  EXPECT_EQ(res.exit_code, 0) << res.err;
  const auto rejected = ReadJson(dir / "r.json")["results"]["rejected"];
  ASSERT_EQ(rejected.size(), 1u);
  EXPECT_EQ(rejected[0]["image"], "blank.png");
  // Undistorting into the inputs' folder is refused.
  res = RunTool("calibrate", {"--undistort", out, images.string(), "-o", images.string(), "-q"});
  EXPECT_EQ(res.exit_code, 2);
}

}  // namespace
