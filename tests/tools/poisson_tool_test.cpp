// End-to-end tests of the `poisson` binary: the mesh and report, identical bytes at 1 and 2
// threads, estimated normals with a warning, a plane, and bad inputs (exit 1 naming the file,
// no output left behind).
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "../surface/test_clouds.hpp"
#include "tk/io/ply.hpp"
#include "tk/testing/run_tool.hpp"
#include "tk/testing/temp_dir.hpp"

namespace tk::surface {
namespace {

using tk::testing::ReadBytes;
using tk::testing::RunTool;
using tk::testing::TempDir;
using tk::testing::WriteBytes;

// n x n points on the unit square in z = 0, normals up.
testing::Cloud UnitSquare(int n) {
  testing::Cloud c;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      c.points.emplace_back(i / (n - 1.0), j / (n - 1.0), 0.0);
      c.normals.emplace_back(0, 0, 1);
    }
  return c;
}

io::PointCloud ToCloud(const testing::Cloud& c, bool with_normals) {
  io::PointCloud cloud;
  cloud.positions = c.points;
  if (with_normals) cloud.normals = c.normals;
  return cloud;
}

nlohmann::json ReadJson(const std::filesystem::path& p) { return nlohmann::json::parse(ReadBytes(p)); }

TEST(PoissonTool, SphereMeshReportAndSameBytesAtOneAndTwoThreads) {
  TempDir dir;
  io::WritePly(dir / "sphere.ply", ToCloud(testing::Sphere(8000, 7), true));
  const auto a = RunTool("poisson", {(dir / "sphere.ply").string(), "-o", (dir / "a.ply").string(),
                                     "--depth", "6", "--threads", "1", "--report",
                                     (dir / "a.json").string()});
  ASSERT_EQ(a.exit_code, 0) << a.err;
  const auto b = RunTool("poisson", {(dir / "sphere.ply").string(), "-o", (dir / "b.ply").string(),
                                     "--depth", "6", "--threads", "2"});
  ASSERT_EQ(b.exit_code, 0) << b.err;
  EXPECT_EQ(ReadBytes(dir / "a.ply"), ReadBytes(dir / "b.ply"));
  const io::TriangleMesh mesh = io::ReadPlyMesh(dir / "a.ply");
  ASSERT_NE(mesh.vertices.FindField("density"), nullptr);
  EXPECT_GT(mesh.faces.size(), 1000u);
  const auto rep = ReadJson(dir / "a.json");
  const auto& r = rep["results"];
  EXPECT_EQ(r["vertices"], mesh.vertices.size());
  EXPECT_EQ(r["faces"], mesh.faces.size());
  EXPECT_TRUE(r["before_trim"]["watertight"].get<bool>());
  EXPECT_TRUE(r["before_trim"]["manifold"].get<bool>());
  EXPECT_EQ(r["before_trim"]["euler_characteristic"], 2);
  EXPECT_EQ(r["levels"].size(), 5u);
  EXPECT_GT(r["peak_rss_mb"].get<double>(), 0);
  EXPECT_FALSE(r["normals"]["estimated"].get<bool>());
}

TEST(PoissonTool, CloudWithoutNormalsIsOrientedWithAWarning) {
  TempDir dir;
  io::WritePly(dir / "sphere.ply", ToCloud(testing::Sphere(6000, 8), false));
  const auto r = RunTool("poisson", {(dir / "sphere.ply").string(), "-o", (dir / "m.ply").string(),
                                     "--depth", "5", "--report", (dir / "r.json").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("has no normals"), std::string::npos) << r.err;
  const auto rep = ReadJson(dir / "r.json");
  EXPECT_EQ(rep["results"]["normals"]["orientation"], "mst");
  // Oriented outwards: a closed sphere of the right size comes out.
  const io::TriangleMesh mesh = io::ReadPlyMesh(dir / "m.ply");
  double mean = 0;
  for (const auto& v : mesh.vertices.positions) mean += testing::SphereDistance(v);
  mean /= static_cast<double>(mesh.vertices.size());
  EXPECT_LT(mean, 0.1 * rep["results"]["finest_cell"].get<double>());
}

TEST(PoissonTool, CoplanarPointsGiveAPlane) {
  TempDir dir;
  testing::Cloud c = UnitSquare(60);
  io::WritePly(dir / "plane.ply", ToCloud(c, true));
  const auto r = RunTool("poisson", {(dir / "plane.ply").string(), "-o", (dir / "m.ply").string(),
                                     "--depth", "5", "--trim", "360"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const io::TriangleMesh mesh = io::ReadPlyMesh(dir / "m.ply");
  ASSERT_GT(mesh.faces.size(), 100u);
  // Trimmed at a tenth of the sampling density (3600 points per unit area), the mesh is the
  // plane z = 0 (within a tenth of the 1.1/32 cell).
  for (const auto& v : mesh.vertices.positions) ASSERT_LT(std::abs(v.z()), 0.1 * 1.1 / 32) << v.transpose();
}

// A plane with a far cluster of stray points (as photogrammetric clouds have): the cluster sets
// the bounding cube unless it is cropped away; isolated strays are dropped by the outlier filter.
TEST(PoissonTool, CropBoxOutlierFilterAndRelativeTrim) {
  TempDir dir;
  testing::Cloud c = UnitSquare(60);
  // Ten isolated strays 0.3-0.5 above the plane, and a tight cluster of 20 points 5 units away.
  for (int k = 0; k < 10; ++k) {
    c.points.emplace_back(0.1 + 0.08 * k, 0.5, 0.3 + 0.02 * k);
    c.normals.emplace_back(0, 0, 1);
  }
  for (int k = 0; k < 20; ++k) {
    c.points.emplace_back(5.0 + 0.001 * k, 5.0, 0.0);
    c.normals.emplace_back(0, 0, 1);
  }
  io::WritePly(dir / "plane.ply", ToCloud(c, true));
  const auto r = RunTool("poisson", {(dir / "plane.ply").string(), "-o", (dir / "m.ply").string(),
                                     "--depth", "5", "--crop-box", "-0.5,-0.5,-0.5,1.5,1.5,1.5",
                                     "--outlier-neighbours", "8", "--trim-relative", "0.1",
                                     "--report", (dir / "r.json").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto res = ReadJson(dir / "r.json")["results"];
  EXPECT_EQ(res["crop"]["removed"].get<int>(), 20);
  EXPECT_EQ(res["outliers"]["removed"].get<int>(), 10);
  // The cube is the plane's (1.1 x its extent), not the cluster's.
  EXPECT_NEAR(res["cube_side"].get<double>(), 1.1, 1e-9);
  EXPECT_NEAR(res["trim"]["min_density"].get<double>(), 0.1 * res["sample_density_median"].get<double>(), 1e-9);
  const io::TriangleMesh mesh = io::ReadPlyMesh(dir / "m.ply");
  ASSERT_GT(mesh.faces.size(), 100u);
  for (const auto& v : mesh.vertices.positions) ASSERT_LT(std::abs(v.z()), 0.1 * 1.1 / 32) << v.transpose();
  // Usage errors: a box of five numbers, min above max, both trims.
  for (const std::vector<std::string>& bad :
       {std::vector<std::string>{"--crop-box", "0,0,0,1,1"}, {"--crop-box", "1,0,0,0,1,1"},
        {"--trim", "10", "--trim-relative", "0.1"}}) {
    std::vector<std::string> args = {(dir / "plane.ply").string(), "-o", (dir / "x.ply").string()};
    args.insert(args.end(), bad.begin(), bad.end());
    const auto u = RunTool("poisson", args);
    EXPECT_EQ(u.exit_code, 2) << bad[0] << ": " << u.err;
    EXPECT_FALSE(std::filesystem::exists(dir / "x.ply"));
  }
}

// A plane that six images agree on, and a sheet of 40 points 0.2 above it that only two agree on
// (a photogrammetric ghost surface): --min-images 3 drops the sheet, and with it the surface it
// carried; without the field --min-images is an error naming the file.
TEST(PoissonTool, MinImagesDropsThePointsFewImagesAgreeOn) {
  TempDir dir;
  testing::Cloud c = UnitSquare(40);
  for (int k = 0; k < 40; ++k) {
    c.points.emplace_back(0.3 + 0.01 * (k % 8), 0.3 + 0.01 * (k / 8), 0.2);
    c.normals.emplace_back(0, 0, 1);
  }
  io::PointCloud cloud = ToCloud(c, true);
  auto& images = cloud.AddField("num_images", io::ScalarType::kUInt16, 6.0);
  for (std::size_t k = 1600; k < cloud.size(); ++k) images.values[k] = 2;
  io::WritePly(dir / "plane.ply", cloud);
  const auto r = RunTool("poisson", {(dir / "plane.ply").string(), "-o", (dir / "m.ply").string(),
                                     "--depth", "5", "--min-images", "3", "--trim-relative", "0.5",
                                     "--report", (dir / "r.json").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto res = ReadJson(dir / "r.json")["results"];
  EXPECT_EQ(res["min_images"]["removed"].get<int>(), 40);
  const io::TriangleMesh mesh = io::ReadPlyMesh(dir / "m.ply");
  ASSERT_GT(mesh.faces.size(), 100u);
  // Every vertex on the plane (within a tenth of a cell of the 1.1-wide cube at depth 5).
  for (const auto& v : mesh.vertices.positions) ASSERT_LT(std::abs(v.z()), 0.1 * 1.1 / 32) << v.transpose();
  // Without it the ghost sheet makes surface of its own.
  const auto all = RunTool("poisson", {(dir / "plane.ply").string(), "-o", (dir / "all.ply").string(),
                                       "--depth", "5", "--trim-relative", "0.5"});
  ASSERT_EQ(all.exit_code, 0) << all.err;
  double highest = 0;
  for (const auto& v : io::ReadPlyMesh(dir / "all.ply").vertices.positions) highest = std::max(highest, v.z());
  EXPECT_GT(highest, 0.1);
  io::WritePly(dir / "bare.ply", ToCloud(c, true));
  const auto bare = RunTool("poisson", {(dir / "bare.ply").string(), "-o", (dir / "b.ply").string(),
                                        "--depth", "5", "--min-images", "3"});
  EXPECT_EQ(bare.exit_code, 1) << bare.err;
  EXPECT_NE(bare.err.find("bare.ply"), std::string::npos) << bare.err;
  EXPECT_NE(bare.err.find("num_images"), std::string::npos) << bare.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "b.ply"));
}

TEST(PoissonTool, BadInputsExitOneNamingTheFileWithoutOutput) {
  TempDir dir;
  testing::Cloud three;
  three.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  three.normals.assign(3, Eigen::Vector3f(0, 0, 1));
  io::WritePly(dir / "three.ply", ToCloud(three, true));
  WriteBytes(dir / "empty.ply", "");
  WriteBytes(dir / "text.ply", "this is not a PLY file\n");
  WriteBytes(dir / "nan.ply",
             "ply\nformat ascii 1.0\nelement vertex 5\nproperty float x\nproperty float y\n"
             "property float z\nend_header\n0 0 0\n1 0 0\n0 1 0\nnan 0 1\n1 1 1\n");
  for (const char* name : {"three.ply", "empty.ply", "text.ply", "nan.ply", "missing.ply"}) {
    const auto out = dir / (std::string("out_") + name);
    const auto r = RunTool("poisson", {(dir / name).string(), "-o", out.string()});
    EXPECT_EQ(r.exit_code, 1) << name << ": " << r.err;
    EXPECT_NE(r.err.find(name), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("poisson: error:"), std::string::npos) << r.err;
    EXPECT_FALSE(std::filesystem::exists(out)) << name;
  }
  const auto usage = RunTool("poisson", {(dir / "three.ply").string(), "-o", (dir / "x.ply").string(),
                                         "--boundary", "sideways"});
  EXPECT_EQ(usage.exit_code, 2) << usage.err;
}

}  // namespace
}  // namespace tk::surface
