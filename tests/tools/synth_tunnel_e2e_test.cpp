// End-to-end: the synth binary's tunnel scene on datasets/synth/tunnel-small.json.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "tk/io/ply.hpp"
#include "tk/io/point_cloud_io.hpp"
#include "tk/testing/run_tool.hpp"
#include "tk/testing/temp_dir.hpp"

namespace {

constexpr double kPi = 3.14159265358979323846;
// Wall points within 1 cm of a station plane, against the truth profile there: the roughness
// changes by a few millimetres over 1 cm of chainage and the noise is ~1 cm.
constexpr double kMedianProfileError_m = 0.015;

using tk::testing::SourceDir;

std::vector<std::vector<double>> ReadCsv(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);  // header
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) {
    std::vector<double> row;
    std::stringstream fields(line);
    std::string field;
    while (std::getline(fields, field, ',')) row.push_back(std::atof(field.c_str()));
    rows.push_back(row);
  }
  return rows;
}

class SynthTunnel : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new tk::testing::TempDir();
    result_ = new tk::testing::ToolResult(tk::testing::RunTool(
        "synth", {"--config", (SourceDir() / "datasets/synth/tunnel-small.json").string(),
                  "--threads", "2", "--report", (dir_->path() / "report.json").string(), "-q",
                  "tunnel", "-o", (dir_->path() / "out").string()}));
  }
  static void TearDownTestSuite() {
    delete result_;
    delete dir_;
  }
  static tk::testing::TempDir* dir_;
  static tk::testing::ToolResult* result_;
};
tk::testing::TempDir* SynthTunnel::dir_ = nullptr;
tk::testing::ToolResult* SynthTunnel::result_ = nullptr;

TEST_F(SynthTunnel, WritesTheCloudAndItsTruth) {
  ASSERT_EQ(result_->exit_code, 0) << result_->err;
  const auto out = dir_->path() / "out";
  for (const char* name : {"cloud.ply", "centreline.csv", "centreline.ply", "design_profile.json",
                           "design_profile.csv", "wall_profiles.csv", "trajectory.csv",
                           "scene.json"}) {
    EXPECT_TRUE(std::filesystem::exists(out / name)) << name;
  }
  std::ifstream scene_file(out / "scene.json");
  const auto scene = nlohmann::json::parse(scene_file);
  const tk::io::PointCloud cloud = tk::io::ReadPly(out / "cloud.ply");
  EXPECT_EQ(cloud.size(), scene["points"].get<std::size_t>());
  EXPECT_GT(cloud.size(), 200000u);
  EXPECT_GT(scene["wall_fraction"].get<double>(), 0.90);
  ASSERT_NE(cloud.FindField("label"), nullptr);
  ASSERT_NE(cloud.FindField("class"), nullptr);
  ASSERT_NE(cloud.FindField("intensity"), nullptr);
  // UTM-size coordinates survive exactly: every point is within the tunnel's box near the offset.
  for (std::size_t i = 0; i < cloud.size(); i += 97) {
    const Eigen::Vector3d g = cloud.origin + cloud.positions[i];
    ASSERT_GT(g.x(), 500000.0 - 5.0);
    ASSERT_LT(g.x(), 500000.0 + 50.0);
    ASSERT_GT(g.y(), 4000000.0 - 5.0);
    ASSERT_GT(g.z(), 1250.0 - 1.0);
    ASSERT_LT(g.z(), 1250.0 + 6.0);
  }
  std::ifstream report_file(dir_->path() / "report.json");
  const auto report = nlohmann::json::parse(report_file);
  EXPECT_EQ(report["results"]["points"], scene["points"]);
}

TEST_F(SynthTunnel, WallPointsAtAStationFollowTheTruthProfile) {
  ASSERT_EQ(result_->exit_code, 0) << result_->err;
  const auto out = dir_->path() / "out";
  const tk::io::PointCloud cloud = tk::io::ReadPly(out / "cloud.ply");
  const auto* label = cloud.FindField("label");
  const auto rows = ReadCsv(out / "wall_profiles.csv");
  // Station 10 m lies on the first straight, heading east from (500000, 4000000, 1250):
  // h = -(y - 4000000), v = z - 1250, the section centre at v = height / 2 = 2.4.
  std::vector<double> truth(360, 0.0);
  for (const auto& row : rows) {
    if (std::abs(row[0] - 10.0) < 1e-6) truth[static_cast<int>(std::lround(row[1])) % 360] = row[7];
  }
  std::vector<double> errors;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (label->values[i] != 0) continue;
    const Eigen::Vector3d g = cloud.origin + cloud.positions[i];
    if (std::abs(g.x() - 500010.0) > 0.01) continue;
    const double h = -(g.y() - 4000000.0);
    const double v = g.z() - 1250.0 - 2.4;
    double angle = std::atan2(v, h) * 180.0 / kPi;
    if (angle < 0) angle += 360.0;
    const int a0 = static_cast<int>(std::floor(angle)) % 360;
    const double w = angle - std::floor(angle);
    const double r = (1.0 - w) * truth[a0] + w * truth[(a0 + 1) % 360];
    errors.push_back(std::abs(std::hypot(h, v) - r));
  }
  ASSERT_GT(errors.size(), 100u);
  std::nth_element(errors.begin(), errors.begin() + errors.size() / 2, errors.end());
  EXPECT_LT(errors[errors.size() / 2], kMedianProfileError_m);
}

TEST_F(SynthTunnel, SameBytesWithOneThread) {
  ASSERT_EQ(result_->exit_code, 0) << result_->err;
  const auto again = tk::testing::RunTool(
      "synth", {"--config", (SourceDir() / "datasets/synth/tunnel-small.json").string(),
                "--threads", "1", "-q", "tunnel", "-o", (dir_->path() / "again").string()});
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_EQ(tk::testing::ReadBytes(dir_->path() / "out" / "cloud.ply"),
            tk::testing::ReadBytes(dir_->path() / "again" / "cloud.ply"));
}

TEST(SynthTunnelLas, LasCloudKeepsLabelsClassesAndUtmCoordinates) {
  tk::testing::TempDir dir;
  const auto result = tk::testing::RunTool(
      "synth", {"-q", "tunnel", "-o", (dir / "las").string(), "--segment", "straight:8",
                "--spacing", "0.08", "--offset", "500000", "4000000", "100", "--format", "las"});
  ASSERT_EQ(result.exit_code, 0) << result.err;
  std::ifstream scene_file(dir / "las" / "scene.json");
  const auto scene = nlohmann::json::parse(scene_file);
  const tk::io::PointCloud cloud = tk::io::ReadPointCloud(dir / "las" / "cloud.las");
  ASSERT_EQ(cloud.size(), scene["points"].get<std::size_t>());
  // label is the LAS classification; class travels as an extra-bytes field.
  const auto* classification = cloud.FindField("classification");
  const auto* cls = cloud.FindField("class");
  ASSERT_NE(classification, nullptr);
  ASSERT_NE(cls, nullptr);
  std::size_t objects = 0;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const bool object = cls->values[i] >= 2;
    ASSERT_EQ(classification->values[i], object ? 1.0 : 0.0) << i;
    objects += object;
    const Eigen::Vector3d g = cloud.origin + cloud.positions[i];
    ASSERT_GT(g.x(), 500000.0 - 1.0);
    ASSERT_LT(g.x(), 500000.0 + 10.0);
  }
  EXPECT_GT(objects, 0u);
}

TEST(SynthTunnelErrors, BadOptionsAndOutputs) {
  tk::testing::TempDir dir;
  const std::string out = (dir / "out").string();
  auto bad_segment = tk::testing::RunTool("synth", {"tunnel", "-o", out, "--segment", "curve:5"});
  EXPECT_EQ(bad_segment.exit_code, 2);
  EXPECT_NE(bad_segment.err.find("curve:5"), std::string::npos) << bad_segment.err;
  EXPECT_EQ(tk::testing::RunTool("synth", {"tunnel", "-o", out, "--profile", "oval"}).exit_code, 2);
  EXPECT_EQ(tk::testing::RunTool("synth", {"tunnel", "-o", out, "--width", "0.5"}).exit_code, 2);
  EXPECT_EQ(tk::testing::RunTool("synth", {"tunnel", "-o", out, "--segment", "left:2:90"}).exit_code,
            2);
  EXPECT_EQ(tk::testing::RunTool("synth", {"tunnel"}).exit_code, 2);  // no -o
  const auto unwritable = tk::testing::RunTool(
      "synth", {"tunnel", "-o", (dir / "missing" / "deeper" / "out").string(), "--segment",
                "straight:2", "--spacing", "0.2"});
  EXPECT_EQ(unwritable.exit_code, 1) << unwritable.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "out"));
}

}  // namespace
