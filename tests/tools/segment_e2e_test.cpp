// End-to-end: `synth tunnel` -> `segment train | predict | eval` -> `profiles`, against the synth
// truth: a short training run lowers the loss and beats the constant predictor on held-out
// points; the shipped default model and the geometric baseline make `profiles` fit the true wall
// better than on the unsegmented cloud, and the shipped model meets the mIoU and wall-IoU targets
// above the baseline; bad inputs are clear errors with no output.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "tk/io/point_cloud_io.hpp"
#include "tk/testing/csv.hpp"
#include "tk/testing/json.hpp"
#include "tk/testing/run_tool.hpp"
#include "tk/testing/temp_dir.hpp"

namespace {

namespace fs = std::filesystem;
using tk::testing::RunTool;

// Held-out scene: another seed and shape than every training scene (arched, right bend).
std::vector<std::string> TestScene(const fs::path& out) {
  return {"--seed", "902", "--threads", "2", "-q", "tunnel", "-o", out.string(), "--segment", "straight:14",
          "--segment", "right:40:15", "--profile", "arched", "--width", "5.0", "--height", "4.5", "--arch-rise", "1.6",
          "--spacing", "0.06", "--station-step", "1", "--angle-step", "1", "--offset", "300000", "5000000", "100"};
}
// Training: two profile shapes (horseshoe, rectangular), neither the test's (arched). Trained on
// the horseshoe alone, the tiny model calls much of the unseen arch an object (seed 5: overall
// accuracy 0.850 against the all-wall 0.895, object precision 0.39; twice the steps make it worse,
// 0.738), while on a horseshoe test tunnel it reaches 0.933: one shape does not teach "wall".
// With both shapes, seeds 5, 6, 7 give 0.940, 0.928, 0.950.
std::vector<std::string> TrainScene(const fs::path& out) {
  return {"--seed", "901", "--threads", "2", "-q", "tunnel", "-o", out.string(), "--segment", "straight:20",
          "--segment", "left:40:20", "--spacing", "0.07"};
}
std::vector<std::string> SecondTrainScene(const fs::path& out) {
  return {"--seed", "904", "--threads", "2", "-q", "tunnel", "-o", out.string(), "--segment", "straight:20",
          "--segment", "right:40:20", "--profile", "rectangular", "--width", "4.5", "--height", "4.0",
          "--spacing", "0.07"};
}
constexpr double kHeight_m = 4.5;
const char* kStations = "4,7,10,13,16,19";

using tk::testing::ReadJson;

using tk::testing::ReadCsvColumns;

double DistanceToClosedPolyline(const std::vector<Eigen::Vector3d>& line, const Eigen::Vector3d& p) {
  double best = 1e300;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const Eigen::Vector3d& a = line[i];
    const Eigen::Vector3d ab = line[(i + 1) % line.size()] - a;
    const double t = std::clamp((p - a).dot(ab) / std::max(1e-18, ab.squaredNorm()), 0.0, 1.0);
    best = std::min(best, (a + t * ab - p).norm());
  }
  return best;
}

struct ProfilesRun {
  int exit_code = -1;
  double rmse_raw = 0, rmse_filtered = 0;  // profiles' own accuracy (mean over sections)
  double truth_rms = 0;                    // fitted curves against the true wall
  std::string err;
};

ProfilesRun Profiles(const fs::path& cloud, const fs::path& scene, const fs::path& out, bool labels) {
  std::vector<std::string> args = {cloud.string(), "-o", out.string(), "-q", "--threads", "2", "--plots", "0",
                                   "--design", "arch:5.0:4.5:1.6", "--design-alignment", (scene / "centreline.csv").string(),
                                   "--design-alignment-height", std::to_string(kHeight_m / 2), "--alignment-chainage",
                                   "--chainages", kStations};
  if (!labels) args.push_back("--no-labels");
  const auto r = RunTool("profiles", args);
  ProfilesRun p;
  p.exit_code = r.exit_code;
  p.err = r.err;
  if (r.exit_code != 0) return p;
  const auto j = ReadJson(out / "profiles.json");
  p.rmse_raw = j["accuracy"]["rmse_raw_mean_m"].get<double>();
  p.rmse_filtered = j["accuracy"]["rmse_filtered_mean_m"].get<double>();
  const auto truth = ReadCsvColumns(scene / "wall_profiles.csv");
  const auto curves = ReadCsvColumns(out / "profiles.csv");
  double sum2 = 0;
  int n = 0;
  std::map<long, std::vector<Eigen::Vector3d>> walls;
  for (std::size_t i = 0; i < truth.at("chainage_m").size(); ++i) {
    walls[std::lround(truth.at("chainage_m")[i])].emplace_back(truth.at("x")[i], truth.at("y")[i], truth.at("z")[i]);
  }
  for (std::size_t i = 0; i < curves.at("chainage_m").size(); ++i) {
    const auto it = walls.find(std::lround(curves.at("chainage_m")[i]));
    if (it == walls.end()) continue;
    const double e = DistanceToClosedPolyline(it->second, {curves.at("x")[i], curves.at("y")[i], curves.at("z")[i]});
    sum2 += e * e;
    ++n;
  }
  p.truth_rms = n ? std::sqrt(sum2 / n) : 1e9;
  return p;
}

bool HaveTorch() {
#ifdef TK_HAVE_TORCH
  return true;
#else
  return false;
#endif
}

class SegmentOnSynthTunnel : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new tk::testing::TempDir();
    test_ok_ = RunTool("synth", TestScene(dir_->path() / "test")).exit_code == 0;
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static fs::path dir() { return dir_->path(); }
  static fs::path Test() { return dir() / "test"; }
  static tk::testing::TempDir* dir_;
  static bool test_ok_;
};
tk::testing::TempDir* SegmentOnSynthTunnel::dir_ = nullptr;
bool SegmentOnSynthTunnel::test_ok_ = false;

TEST_F(SegmentOnSynthTunnel, ShortTrainingLowersTheLossAndBeatsChanceOnHeldOutPoints) {
  if (!HaveTorch()) GTEST_SKIP() << "built without libtorch";
  ASSERT_TRUE(test_ok_);
  ASSERT_EQ(RunTool("synth", TrainScene(dir() / "train")).exit_code, 0);
  ASSERT_EQ(RunTool("synth", SecondTrainScene(dir() / "train2")).exit_code, 0);
  const fs::path model = dir() / "tiny";
  // A tiny model, 3 x 40 steps of 4 blocks of 512 points, on the paper's two classes.
  std::vector<std::string> train = {"--seed", "5", "--threads", "1", "-q", "train", (dir() / "train/cloud.ply").string(),
                                    (dir() / "train2/cloud.ply").string(),
                                    "-o", model.string(), "--label-field", "label", "--points", "512", "--width", "0.25",
                                    "--neighbours", "16,16,16,16", "--batch", "4", "--steps-per-epoch", "40",
                                    "--epochs", "2", "--lr-step", "1"};
  auto r = RunTool("segment", train);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // Resume from the checkpoint for a third epoch.
  train[train.size() - 3] = "3";
  train.push_back("--resume");
  r = RunTool("segment", train);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto m = ReadJson(model / "model.json");
  const auto& h = m["training"]["history"];
  ASSERT_EQ(h.size(), 3u);
  EXPECT_EQ(h[2]["epoch"].get<int>(), 3);
  EXPECT_NEAR(h[2]["lr"].get<double>(), 0.001 * 0.7 * 0.7, 1e-12);  // step decay every epoch here
  EXPECT_LT(h[2]["loss"].get<double>(), h[0]["loss"].get<double>());
  EXPECT_EQ(m["classes"].size(), 2u);

  r = RunTool("segment", {"-q", "--threads", "1", "predict", (Test() / "cloud.ply").string(), "-o",
                          (dir() / "tiny.ply").string(), "--model", model.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = RunTool("segment", {"-q", "eval", (dir() / "tiny.ply").string(), "--truth", (Test() / "cloud.ply").string(),
                          "--report", (dir() / "tiny_eval.json").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto e = ReadJson(dir() / "tiny_eval.json")["results"];
  const auto& run = e["runs"][0];
  // Chance here: the best constant predictor ("all wall") has IoU wall = wall share, object 0.
  const double wall_share = double(run["per_class"][0]["truth_points"].get<std::uint64_t>()) /
                            double(run["per_class"][0]["truth_points"].get<std::uint64_t>() +
                                   run["per_class"][1]["truth_points"].get<std::uint64_t>());
  EXPECT_GT(run["miou"].get<double>(), wall_share / 2 + 0.1) << run.dump();
  EXPECT_GT(run["oa"].get<double>(), wall_share) << run.dump();
}

TEST_F(SegmentOnSynthTunnel, SegmentedCloudGivesProfilesABetterFitThanTheRawCloud) {
  ASSERT_TRUE(test_ok_);
  const ProfilesRun raw = Profiles(Test() / "cloud.ply", Test(), dir() / "p_raw", false);
  ASSERT_EQ(raw.exit_code, 0) << raw.err;
  std::vector<std::pair<std::string, std::vector<std::string>>> methods = {{"geometric", {"--method", "geometric"}}};
  std::map<std::string, double> miou;
  if (HaveTorch()) {
    methods.push_back({"network", {"--model", (tk::testing::SourceDir() / "datasets/models/segment-default").string()}});
  }
  for (const auto& [name, extra] : methods) {
    SCOPED_TRACE(name);
    std::vector<std::string> args = {"-q", "--threads", "1", "predict", (Test() / "cloud.ply").string(), "-o",
                                     (dir() / (name + ".ply")).string(), "--report", (dir() / (name + ".json")).string()};
    args.insert(args.end(), extra.begin(), extra.end());
    const auto r = RunTool("segment", args);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const ProfilesRun seg = Profiles(dir() / (name + ".ply"), Test(), dir() / ("p_" + name), true);
    ASSERT_EQ(seg.exit_code, 0) << seg.err;
    EXPECT_LT(seg.rmse_raw, raw.rmse_raw);
    EXPECT_LT(seg.rmse_filtered, raw.rmse_filtered);
    EXPECT_LT(seg.truth_rms, raw.truth_rms);
    std::printf("%s: profiles RMSE raw %.2f -> %.2f cm, filtered %.2f -> %.2f cm, fit vs true wall %.2f -> %.2f cm\n",
                name.c_str(), 100 * raw.rmse_raw, 100 * seg.rmse_raw, 100 * raw.rmse_filtered, 100 * seg.rmse_filtered,
                100 * raw.truth_rms, 100 * seg.truth_rms);
    const auto ev = RunTool("segment", {"-q", "eval", (dir() / (name + ".ply")).string(), "--truth",
                                        (Test() / "cloud.ply").string(), "--report", (dir() / (name + "_eval.json")).string()});
    ASSERT_EQ(ev.exit_code, 0) << ev.err;
    const auto e = ReadJson(dir() / (name + "_eval.json"))["results"]["runs"][0];
    std::printf("%s: OA %.2f %%, mIoU %.2f %%, wall IoU %.2f %%\n", name.c_str(), 100 * e["oa"].get<double>(),
                100 * e["miou"].get<double>(), 100 * e["per_class"][0]["iou"].get<double>());
    miou[name] = e["miou"].get<double>();
    if (name == "network") {
      // The targets for the shipped model on a synthetic test tunnel (a seed and shape it was not
      // trained on): mIoU >= 90 %, wall IoU >= 97 %, and above the geometric baseline.
      EXPECT_GE(e["miou"].get<double>(), 0.90);
      EXPECT_GE(e["per_class"][0]["iou"].get<double>(), 0.97);
      EXPECT_GT(e["miou"].get<double>(), miou["geometric"]);
    }
  }
}

TEST_F(SegmentOnSynthTunnel, BadInputsAreClearErrorsWithoutOutput) {
  ASSERT_TRUE(test_ok_);
  const fs::path out = dir() / "bad_out.ply";
  const auto expect_error = [&](const std::vector<std::string>& args, const std::string& needle) {
    const auto r = RunTool("segment", args);
    EXPECT_EQ(r.exit_code, 1) << r.err;
    EXPECT_NE(r.err.find("segment: error:"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(out));
  };
  // A cloud with no points.
  tk::io::PointCloud empty;
  tk::io::WritePointCloud(dir() / "empty.ply", empty);
  expect_error({"-q", "predict", (dir() / "empty.ply").string(), "-o", out.string(), "--method", "geometric"}, "no points");
  // The test cloud in millimetres.
  tk::io::PointCloud cloud = tk::io::ReadPointCloud(Test() / "cloud.ply");
  tk::io::PointCloud mm = cloud;
  mm.origin *= 1000.0;
  for (auto& p : mm.positions) p *= 1000.0;
  tk::io::WritePointCloud(dir() / "mm.ply", mm);
  expect_error({"-q", "predict", (dir() / "mm.ply").string(), "-o", out.string(), "--method", "geometric"}, "millimetres");
  // Labels the class table does not know.
  tk::io::PointCloud odd = cloud;
  odd.FindField("class")->values[10] = 12;
  tk::io::WritePointCloud(dir() / "odd.ply", odd);
  expect_error({"-q", "eval", (dir() / "odd.ply").string(), "--truth", (Test() / "cloud.ply").string(), "--field", "class"},
               "not a class");
  if (!HaveTorch()) {
    expect_error({"-q", "predict", (Test() / "cloud.ply").string(), "-o", out.string(), "--model", "x"}, "libtorch");
    return;
  }
  expect_error({"-q", "train", (dir() / "odd.ply").string(), "-o", (dir() / "m_odd").string(), "--epochs", "1"},
               "not a class");
  // A model of another architecture: the JSON says one thing, the weights hold another.
  const fs::path shipped = tk::testing::SourceDir() / "datasets/models/segment-default";
  const fs::path other = dir() / "other_model";
  fs::create_directories(other);
  fs::copy_file(shipped / "weights.bin", other / "weights.bin");
  auto j = ReadJson(shipped / "model.json");
  j["architecture"]["gase"] = !j["architecture"]["gase"].get<bool>();
  std::ofstream(other / "model.json") << j.dump();
  expect_error({"-q", "predict", (Test() / "cloud.ply").string(), "-o", out.string(), "--model", other.string()},
               "another architecture");
  j["architecture"]["model"] = "dgcnn";
  std::ofstream(other / "model.json") << j.dump();
  expect_error({"-q", "predict", (Test() / "cloud.ply").string(), "-o", out.string(), "--model", other.string()},
               "not pointnet2-tunnel");
  // CUDA asked of a libtorch without it (Debian's): a clear error, not a crash or a silent CPU run;
  // where CUDA is there, the same command runs on it.
  const auto cuda = RunTool("segment", {"-q", "--device", "cuda", "predict", (Test() / "cloud.ply").string(), "-o",
                                        out.string(), "--model", shipped.string()});
  if (cuda.exit_code == 1) {
    EXPECT_NE(cuda.err.find("--device cuda: this libtorch has no CUDA"), std::string::npos) << cuda.err;
    EXPECT_FALSE(fs::exists(out));
  } else {
    EXPECT_EQ(cuda.exit_code, 0) << cuda.err;
    fs::remove(out);
  }
  const auto bogus = RunTool("segment", {"-q", "--device", "tpu", "predict", (Test() / "cloud.ply").string(), "-o",
                                         out.string(), "--model", shipped.string()});
  EXPECT_EQ(bogus.exit_code, 2) << bogus.err;
}

}  // namespace
