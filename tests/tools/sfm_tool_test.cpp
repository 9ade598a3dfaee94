// The sfm binary end to end: outputs, report fields, interop with colmap model_analyzer, exit codes.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>

#include "../io/colmap_cli.hpp"
#include "../sfm/synthetic_scene.hpp"
#include "tk/io/colmap_model.hpp"
#include "tk/io/ply.hpp"
#include "tk/testing/run_tool.hpp"
#include "tk/testing/temp_dir.hpp"

namespace {

using tk::testing::RunTool;

nlohmann::json ReadJson(const std::filesystem::path& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

class SfmTool : public ::testing::Test {
 protected:
  void SetUp() override {
    tk::testing::SyntheticSceneOptions options;
    options.stations = 2;
    options.images_per_station = 5;
    options.num_points = 1500;
    truth_ = tk::testing::WriteSyntheticScene(options, dir_ / "db.db", dir_ / "markers.csv",
                                              dir_ / "control.csv");
  }
  tk::testing::TempDir dir_;
  tk::testing::SyntheticScene truth_;
};

TEST_F(SfmTool, WritesModelPlyPngAndReport) {
  const auto r = RunTool("sfm", {(dir_ / "db.db").string(), "-o", (dir_ / "sparse").string(),
                                 "--format", "text", "--ply", (dir_ / "sparse.ply").string(),
                                 "--png", (dir_ / "top.png").string(), "--report",
                                 (dir_ / "sfm.json").string(), "--detections",
                                 (dir_ / "markers.csv").string(), "--scale-bar", "1,2,5.0",
                                 "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto report = ReadJson(dir_ / "sfm.json");
  const auto& res = report["results"];
  EXPECT_EQ(res["images_registered"], 10);
  EXPECT_EQ(res["images_total"], 10);
  EXPECT_EQ(res["frame"], "scale_bar");
  EXPECT_LT(res["mean_reprojection_error_px"].get<double>(), 1.0);
  EXPECT_GT(res["bundle_adjustment"]["global_iterations"].get<int>(), 0);
  const auto model = tk::io::ReadColmapModel(dir_ / "sparse");
  EXPECT_EQ(model.images.size(), 10u);
  EXPECT_EQ(model.points3D.size(), res["points3D"].get<std::size_t>());
  const auto cloud = tk::io::ReadPly(dir_ / "sparse.ply");
  EXPECT_EQ(cloud.size(), model.points3D.size());
  EXPECT_NE(cloud.FindField("track_length"), nullptr);
  EXPECT_NE(cloud.FindField("error"), nullptr);
  EXPECT_TRUE(std::filesystem::file_size(dir_ / "top.png") > 1000);
}

TEST_F(SfmTool, ColmapModelAnalyzerAgreesWithTheReport) {
  if (tk::testing::FindColmap().empty()) GTEST_SKIP() << "colmap is not installed";
  const auto r = RunTool("sfm", {(dir_ / "db.db").string(), "-o", (dir_ / "sparse").string(),
                                 "--report", (dir_ / "sfm.json").string(), "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto res = ReadJson(dir_ / "sfm.json")["results"];
  const auto run = tk::testing::RunColmap({"model_analyzer", "--path", (dir_ / "sparse").string()},
                                          dir_ / "analyzer.log");
  ASSERT_EQ(run.exit_code, 0) << run.log;
  const auto number = [&](const std::string& label) {
    std::smatch m;
    const std::regex re(label + ":\\s*([0-9.]+)");
    return std::regex_search(run.log, m, re) ? std::stod(m[1]) : -1.0;
  };
  EXPECT_EQ(number("Registered images"), res["images_registered"].get<double>());
  EXPECT_EQ(number("Points"), res["points3D"].get<double>());
  EXPECT_EQ(number("Observations"), res["observations"].get<double>());
  EXPECT_NEAR(number("Mean track length"), res["mean_track_length"].get<double>(), 1e-5);
  EXPECT_NEAR(number("Mean reprojection error"), res["mean_point_error_px"].get<double>(), 1e-5);
}

TEST_F(SfmTool, BadInputsExitWithAClearError) {
  auto r = RunTool("sfm", {(dir_ / "missing.db").string(), "-o", (dir_ / "out").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("missing.db"), std::string::npos) << r.err;
  r = RunTool("sfm", {(dir_ / "db.db").string()});
  EXPECT_EQ(r.exit_code, 2) << r.err;  // nothing to write
  r = RunTool("sfm", {(dir_ / "db.db").string(), "-o", (dir_ / "out").string(), "--scale-bar", "1,2,-3",
                      "--detections", (dir_ / "markers.csv").string()});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  r = RunTool("sfm", {(dir_ / "db.db").string(), "-o", (dir_ / "out").string(), "--scale-bar", "1,2,3"});
  EXPECT_EQ(r.exit_code, 2) << r.err;  // a scale bar needs detections
  r = RunTool("sfm", {(dir_ / "db.db").string(), "-o", (dir_ / "out").string(), "--init-pair",
                      "nope.png,s00_img00.png"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("another pair"), std::string::npos) << r.err;
  tk::testing::WriteBytes(dir_ / "junk.db", "not a database");
  r = RunTool("sfm", {(dir_ / "junk.db").string(), "-o", (dir_ / "out").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_FALSE(std::filesystem::exists(dir_ / "out"));
}

}  // namespace
