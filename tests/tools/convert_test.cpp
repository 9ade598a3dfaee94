// End-to-end tests of the `convert` binary: a PLY -> LAS -> PCD -> PLY chain with UTM
// coordinates, --info against the input, warnings for dropped fields, bad input and usage errors.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>

#include "tk/io/point_cloud_io.hpp"
#include "tk/testing/run_tool.hpp"
#include "tk/testing/temp_dir.hpp"

namespace tk::io {
namespace {

using tk::testing::RunTool;
using tk::testing::TempDir;
using tk::testing::WriteBytes;

// LAS stores coordinates as multiples of its scale (default 1 mm): half of it is the worst case.
constexpr double kLasQuantisation = 0.0005 + 1e-9;

PointCloud UtmCloud() {
  PointCloud cloud;
  cloud.origin = {500000, 4000000, 100};
  cloud.coordinate_type = ScalarType::kFloat64;
  for (int i = 0; i < 1000; ++i) {
    const double t = i * 0.01;
    cloud.positions.emplace_back(10 * std::cos(t), 10 * std::sin(t), 0.1234567 * i);
    cloud.normals.emplace_back(Eigen::Vector3f(std::cos(t), std::sin(t), 0).normalized());
    cloud.colors.push_back(
        {{static_cast<std::uint8_t>(i % 256), static_cast<std::uint8_t>(i / 4), 9}});
  }
  // AddField returns a reference into `fields`: fill each before adding the next.
  auto fill = [&](const char* name, ScalarType type, auto value) {
    auto& f = cloud.AddField(name, type);
    for (int i = 0; i < 1000; ++i) f.values[i] = value(i);
  };
  fill("label", ScalarType::kUInt8, [](int i) { return i % 7; });
  fill("intensity", ScalarType::kUInt16, [](int i) { return (i * 61) % 65536; });
  fill("curvature", ScalarType::kFloat32, [](int i) { return static_cast<float>(0.001 * i); });
  return cloud;
}

std::vector<double> Values(const PointCloud& c, const std::string& name) {
  const ScalarField* f = c.FindField(name);
  return f ? f->values : std::vector<double>{};
}

TEST(ConvertTool, PlyLasPcdPlyChainKeepsWhatLasCarries) {
  TempDir dir;
  const PointCloud in = UtmCloud();
  WritePly(dir / "in.ply", in);
  auto run = [&](const std::vector<std::string>& args) {
    const auto r = RunTool("convert", args);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return r;
  };
  const auto to_las = run({(dir / "in.ply").string(), "-o", (dir / "a.las").string()});
  EXPECT_NE(to_las.err.find("'label' is written as the LAS classification"), std::string::npos)
      << to_las.err;
  run({(dir / "a.las").string(), "-o", (dir / "b.pcd").string()});
  run({(dir / "b.pcd").string(), "-o", (dir / "c.ply").string()});
  const PointCloud out = ReadPly(dir / "c.ply");
  ASSERT_EQ(out.size(), in.size());
  for (std::size_t i = 0; i < in.size(); ++i) {
    const Eigen::Vector3d d = (out.origin + out.positions[i]) - (in.origin + in.positions[i]);
    ASSERT_LT(d.cwiseAbs().maxCoeff(), kLasQuantisation) << "point " << i;
  }
  EXPECT_EQ(out.colors, in.colors);
  EXPECT_EQ(out.normals, in.normals);  // LAS Extra Bytes nx ny nz
  EXPECT_EQ(Values(out, "classification"), Values(in, "label"));
  EXPECT_EQ(Values(out, "intensity"), Values(in, "intensity"));
  EXPECT_EQ(Values(out, "curvature"), Values(in, "curvature"));

  // --info of the end of the chain matches the input's summary.
  const auto info_in = nlohmann::json::parse(run({"--info", (dir / "in.ply").string()}).out);
  const auto info_out = nlohmann::json::parse(run({"--info", (dir / "c.ply").string()}).out);
  EXPECT_EQ(info_out["count"], info_in["count"]);
  EXPECT_EQ(info_out["has_colors"], true);
  EXPECT_EQ(info_out["has_normals"], true);
  for (const char* side : {"min", "max"}) {
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(info_out["bounds"][side][k].get<double>(),
                  info_in["bounds"][side][k].get<double>(), kLasQuantisation);
    }
  }
}

TEST(ConvertTool, InfoMatchesTheInput) {
  TempDir dir;
  const PointCloud in = UtmCloud();
  WritePly(dir / "in.ply", in);
  const auto r = RunTool("convert", {"--info", (dir / "in.ply").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto info = nlohmann::json::parse(r.out);
  EXPECT_EQ(info["format"], "ply");
  EXPECT_EQ(info["count"], 1000);
  EXPECT_EQ(info["coordinate_type"], "double");
  Eigen::Vector3d lo = in.positions[0], hi = lo;
  for (const auto& p : in.positions) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(info["bounds"]["min"][k].get<double>(), in.origin[k] + lo[k]);
    EXPECT_EQ(info["bounds"]["max"][k].get<double>(), in.origin[k] + hi[k]);
  }
  ASSERT_EQ(info["fields"].size(), 3u);
  EXPECT_EQ(info["fields"][0]["name"], "label");
  EXPECT_EQ(info["fields"][0]["type"], "uchar");
  EXPECT_EQ(info["fields"][0]["max"], 6);
  const auto& intensity = in.FindField("intensity")->values;
  EXPECT_EQ(info["fields"][1]["max"], *std::max_element(intensity.begin(), intensity.end()));
  EXPECT_EQ(info["origin"][0], 500010);  // the reader's origin: the first point in whole metres
}

TEST(ConvertTool, AsciiColumnsAndDroppedFieldWarnings) {
  TempDir dir;
  WriteBytes(dir / "in.csv", "1,2,3,40,5\n4,5,6,41,6\n");
  auto r = RunTool("convert", {(dir / "in.csv").string(), "--columns", "x,y,z,intensity,label",
                               "-o", (dir / "out.ply").string(), "--ascii"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const PointCloud c = ReadPly(dir / "out.ply");
  EXPECT_EQ(Values(c, "intensity"), (std::vector<double>{40, 41}));
  EXPECT_NE(tk::testing::ReadBytes(dir / "out.ply").find("format ascii 1.0"), std::string::npos);
  r = RunTool("convert", {(dir / "out.ply").string(), "-o", (dir / "out.las").string(),
                          "--no-extra-bytes", "--report", (dir / "r.json").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("convert: warning:"), std::string::npos) << r.err;
  const auto report = nlohmann::json::parse(tk::testing::ReadBytes(dir / "r.json"));
  EXPECT_EQ(report["results"]["points"], 2);
  EXPECT_FALSE(report["warnings"].empty());
}

// Bad inputs: exit 1, the message names the file, and no output appears.
void ExpectDataError(const TempDir& dir, const std::string& name, const std::string& bytes,
                     const std::string& what) {
  if (!bytes.empty() || name.find("empty") != std::string::npos) WriteBytes(dir / name, bytes);
  const auto out = dir / ("out_" + name + ".las");
  const auto r = RunTool("convert", {(dir / name).string(), "-o", out.string()});
  EXPECT_EQ(r.exit_code, 1) << name << ": " << r.err;
  EXPECT_NE(r.err.find("convert: error: " + (dir / name).string()), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(what), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out));
  for (const auto& entry : std::filesystem::directory_iterator(dir.path())) {
    EXPECT_EQ(entry.path().filename().string().find(".tmp."), std::string::npos) << entry.path();
  }
}

TEST(ConvertTool, BadInputsExitOneNameTheFileAndLeaveNoOutput) {
  TempDir dir;
  ExpectDataError(dir, "missing.ply", "", "no such file");
  ExpectDataError(dir, "empty.ply", "", "empty file");
  ExpectDataError(dir, "magic.ply", "PLX\n", "not a PLY file");
  ExpectDataError(dir, "header.ply", "ply\nformat ascii 1.0\nelement vertex 3\n",
                  "truncated PLY header");
  ExpectDataError(dir, "body.ply",
                  "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
                  "property float y\nproperty float z\nend_header\n" +
                      std::string(30, '\0'),
                  "declares 3 records");
  ExpectDataError(dir, "nan.xyz", "1 2 3\nnan 1 1\n", "NaN");
  ExpectDataError(dir, "garbage.csv", "1,2,3\n1,b,3\n", "line 2");
  ExpectDataError(dir, "cloud.e57", "whatever", "unknown point cloud format");
  ExpectDataError(dir, "trunc.las", "LASF" + std::string(50, '\0'), "truncated LAS header");
}

// A PLY of `points` points of x y z float and `bytes` uchar properties: 12 + bytes in the file,
// 24 + 8 * bytes in memory (every scalar field is a double there).
std::string WideBytePly(int points, int bytes) {
  std::string text = "ply\nformat binary_little_endian 1.0\nelement vertex " +
                     std::to_string(points) +
                     "\nproperty float x\nproperty float y\nproperty float z\n";
  for (int b = 0; b < bytes; ++b) text += "property uchar f" + std::to_string(b) + "\n";
  text += "end_header\n";
  text.append(static_cast<std::size_t>(points) * (12 + bytes), '\0');
  return text;
}

// The preflight check (docs/cli.md "Memory") on the real tool: under a 150 MB address-space limit
// a 29 MB file whose cloud takes 202 MB stops before reading, with exit 1, one line naming the
// file, the need and what is available, and no output; a small file converts under the same limit.
TEST(ConvertTool, RefusesACloudThatDoesNotFitTheAddressSpaceLimit) {
  TempDir dir;
  constexpr std::uint64_t kLimit = 150'000'000;
  WriteBytes(dir / "wide.ply", WideBytePly(400'000, 60));
  const auto r = tk::testing::RunToolWithAddressLimit(
      "convert", {(dir / "wide.ply").string(), "-o", (dir / "wide.las").string()}, kLimit);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  const std::string file = (dir / "wide.ply").string();
  EXPECT_EQ(r.err.rfind("convert: error: " + file + ": needs about 202 MB of memory for 400000 "
                        "points, ",
                        0),
            0u)
      << r.err;
  EXPECT_NE(r.err.find(" MB available"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << r.err;  // one line
  for (const auto& entry : std::filesystem::directory_iterator(dir.path())) {
    EXPECT_EQ(entry.path().filename(), "wide.ply") << "left behind: " << entry.path();
  }
  WriteBytes(dir / "small.ply", WideBytePly(1000, 60));
  const auto ok = tk::testing::RunToolWithAddressLimit(
      "convert", {(dir / "small.ply").string(), "-o", (dir / "small.las").string()}, kLimit);
  EXPECT_EQ(ok.exit_code, 0) << ok.err;
}

TEST(ConvertTool, UsageErrorsExitTwo) {
  TempDir dir;
  WriteBytes(dir / "a.xyz", "1 2 3\n");
  EXPECT_EQ(RunTool("convert", {(dir / "a.xyz").string()}).exit_code, 2);  // no -o
  EXPECT_EQ(RunTool("convert",
                    {(dir / "a.xyz").string(), "-o", (dir / "b.las").string(), "--scale", "-1"})
                .exit_code,
            2);
  EXPECT_EQ(RunTool("convert",
                    {(dir / "a.xyz").string(), "-o", (dir / "b.ply").string(), "--format", "e57"})
                .exit_code,
            2);
  EXPECT_FALSE(std::filesystem::exists(dir / "b.las"));
}

}  // namespace
}  // namespace tk::io
