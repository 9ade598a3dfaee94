// The sfm binary end to end: outputs, report fields, interop with colmap model_analyzer, exit codes.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <map>
#include <set>

#include "colmap_interop.hpp"
#include "../sfm/synthetic_scene.hpp"
#include "tk/io/colmap_database.hpp"
#include "tk/io/colmap_model.hpp"
#include "tk/io/ply.hpp"
#include "tk/testing/json.hpp"
#include "tk/testing/run_tool.hpp"
#include "tk/testing/temp_dir.hpp"

namespace {

using tk::testing::RunTool;

using tk::testing::ReadJson;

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
  if (tk::testing::FindColmap().empty()) GTEST_SKIP() << "colmap is not installed (scripts/setup installs it)";
  const auto r = RunTool("sfm", {(dir_ / "db.db").string(), "-o", (dir_ / "sparse").string(),
                                 "--report", (dir_ / "sfm.json").string(), "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto res = ReadJson(dir_ / "sfm.json")["results"];
  tk::testing::ExpectModelAnalyzerAgrees(dir_ / "sparse", res, dir_ / "analyzer.log");
}

// Copies every image (renamed with `prefix`), keypoint and verified pair of `from` into `to`.
void AppendDatabase(const std::filesystem::path& from, const std::string& prefix,
                    tk::io::ColmapDatabase* to) {
  const tk::io::ColmapDatabase db(from, tk::io::ColmapDatabaseMode::kReadOnly);
  std::map<std::uint32_t, std::uint32_t> camera_of, image_of;
  for (const auto& c : db.ReadCameras()) camera_of[c.camera_id] = to->AddCamera(c.camera, c.prior_focal_length);
  for (auto image : db.ReadImages()) {
    const std::uint32_t old_id = image.image_id;
    image.name = prefix + image.name;
    image.camera_id = camera_of.at(image.camera_id);
    image_of[old_id] = to->AddImage(image);
    to->WriteKeypoints(image_of[old_id], db.ReadKeypoints(old_id));
  }
  for (const auto& [pair_id, g] : db.ReadAllTwoViewGeometries()) {
    const auto [id1, id2] = tk::io::ColmapImageIdsFromPairId(pair_id);
    to->WriteMatches(image_of.at(id1), image_of.at(id2), g.inlier_matches);
    to->WriteTwoViewGeometry(image_of.at(id1), image_of.at(id2), g);
  }
}

TEST(SfmToolSplit, TwoDisjointCapturesGiveTwoModels) {
  tk::testing::TempDir dir;
  tk::testing::SyntheticSceneOptions a, b;
  a.stations = b.stations = 2;
  a.images_per_station = 5;
  b.images_per_station = 4;
  a.num_points = b.num_points = 1200;
  b.seed = 99;
  tk::testing::WriteSyntheticScene(a, dir / "a.db");
  tk::testing::WriteSyntheticScene(b, dir / "b.db");
  {
    tk::io::ColmapDatabase both(dir / "both.db", tk::io::ColmapDatabaseMode::kCreate);
    both.BeginTransaction();
    AppendDatabase(dir / "a.db", "a_", &both);
    AppendDatabase(dir / "b.db", "b_", &both);
    both.Commit();
  }
  const auto r = RunTool("sfm", {(dir / "both.db").string(), "-o", (dir / "sparse").string(),
                                 "--report", (dir / "sfm.json").string(), "--threads", "2"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("the model split"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("more overlapping images"), std::string::npos) << r.err;
  const auto res = ReadJson(dir / "sfm.json")["results"];
  ASSERT_EQ(res["models"].size(), 2u) << res.dump(1);
  EXPECT_TRUE(res["model_split"].get<bool>());
  EXPECT_TRUE(res["images_in_no_model"].empty());
  // Each model holds exactly one capture, every image of it.
  const auto first = tk::io::ReadColmapModel(dir / "sparse");
  const auto second = tk::io::ReadColmapModel(dir / "sparse" / "1");
  const auto capture_of = [](const tk::io::ColmapModel& model) {
    std::set<char> captures;
    for (const auto& [id, image] : model.images) captures.insert(image.name[0]);
    return captures;
  };
  EXPECT_EQ(capture_of(first).size(), 1u);
  EXPECT_EQ(capture_of(second).size(), 1u);
  EXPECT_NE(*capture_of(first).begin(), *capture_of(second).begin());
  EXPECT_EQ(first.images.size() + second.images.size(), 18u);
  EXPECT_EQ(res["models"][0]["images_registered"].get<std::size_t>(), first.images.size());
  EXPECT_EQ(res["models"][1]["images_registered"].get<std::size_t>(), second.images.size());
  EXPECT_EQ(res["models"][1]["path"], "1");
  EXPECT_EQ(res["models"][1]["points3D"].get<std::size_t>(), second.points3D.size());
  EXPECT_LT(res["models"][1]["mean_reprojection_error_px"].get<double>(), 1.0);

  // --no-split: one model, the other capture listed as in no model.
  const auto one = RunTool("sfm", {(dir / "both.db").string(), "-o", (dir / "sparse").string(),
                                   "--report", (dir / "one.json").string(), "--no-split", "-q"});
  ASSERT_EQ(one.exit_code, 0) << one.err;
  const auto res_one = ReadJson(dir / "one.json")["results"];
  EXPECT_EQ(res_one["models"].size(), 1u);
  EXPECT_EQ(res_one["images_in_no_model"].size(),
            18u - res_one["images_registered"].get<std::size_t>());
  EXPECT_FALSE(std::filesystem::exists(dir / "sparse" / "1"));  // the stale split model is gone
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
  for (const std::string option : {"--ba-growth-tolerance", "--ba-final-tolerance"}) {
    for (const std::string value : {"0", "1.5"}) {
      r = RunTool("sfm", {(dir_ / "db.db").string(), "-o", (dir_ / "out").string(), option, value});
      EXPECT_EQ(r.exit_code, 2) << option << " " << value << ": " << r.err;
      EXPECT_NE(r.err.find(option), std::string::npos) << r.err;
    }
  }
  // Markers from a CSV or from the pixels, not both.
  r = RunTool("sfm", {(dir_ / "db.db").string(), "-o", (dir_ / "out").string(), "--detections",
                      (dir_ / "markers.csv").string(), "--detect-markers", "DICT_4X4_50",
                      "--image-path", (dir_ / "images").string()});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("--detections and --detect-markers"), std::string::npos) << r.err;
  // An unknown dictionary: the message lists the names.
  r = RunTool("sfm", {(dir_ / "db.db").string(), "-o", (dir_ / "out").string(), "--detect-markers",
                      "DICT_3X3_9", "--image-path", (dir_ / "images").string()});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("DICT_4X4_50, DICT_4X4_100"), std::string::npos) << r.err;
  r = RunTool("sfm", {(dir_ / "db.db").string(), "-o", (dir_ / "out").string(), "--detect-markers",
                      "DICT_4X4_50"});
  EXPECT_EQ(r.exit_code, 2) << r.err;  // the images are needed
  EXPECT_NE(r.err.find("--image-path"), std::string::npos) << r.err;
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
