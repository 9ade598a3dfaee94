// End-to-end tests of the curvature and structplanes binaries on meshes with known answers.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <random>
#include <nlohmann/json.hpp>

#include "../rockmass/test_meshes.hpp"
#include "tk/io/ply.hpp"
#include "tk/testing/json.hpp"
#include "tk/testing/run_tool.hpp"
#include "tk/testing/temp_dir.hpp"

namespace {

using tk::testing::RunTool;
using tk::testing::TempDir;

// PLY stores float coordinates: facet angles carry ~1e-5 deg of rounding.
constexpr double kFloatAngleTolerance = 1e-4;

using tk::testing::ReadJson;

TEST(CurvatureTool, SphereMeanCurvatureAndEquation10Shares) {
  TempDir dir;
  const double r = 2.0;
  tk::io::WritePlyMesh(dir / "sphere.ply", tk::rockmass::testing::Icosphere(r, 4));
  const auto res = RunTool("curvature", {(dir / "sphere.ply").string(), "--measure", "mean",
                                         "--classes", "0.4,0.6", "--class-names", "low,mid,high",
                                         "--high", "0.6", "-o", (dir / "out.ply").string(),
                                         "--report", (dir / "r.json").string(), "--histogram-png",
                                         (dir / "h.png").string(), "--face-png",
                                         (dir / "f.png").string(), "-q"});
  ASSERT_EQ(res.exit_code, 0) << res.err;
  const auto results = ReadJson(dir / "r.json")["results"];
  EXPECT_NEAR(results["statistics"]["mean"].get<double>(), 1 / r, 0.02 / r);
  // Every face has H ~ 0.5: all of the area sits in the middle class.
  EXPECT_NEAR(results["classes"][1]["share"].get<double>(), 1.0, 1e-12);
  EXPECT_NEAR(results["total_area_m2"].get<double>(), 4 * M_PI * r * r, 0.01 * 4 * M_PI * r * r);
  EXPECT_EQ(results["high_curvature_ratio"].get<double>(), 0.0);
  const auto out = tk::io::ReadPlyMesh(dir / "out.ply");
  ASSERT_NE(out.FindFaceField("class"), nullptr);
  ASSERT_NE(out.FindFaceField("high"), nullptr);
  ASSERT_NE(out.vertices.FindField("curvature"), nullptr);
  EXPECT_NEAR(out.vertices.FindField("curvature")->values[0], 0.5, 0.01);
  EXPECT_TRUE(std::filesystem::file_size(dir / "h.png") > 1000);
  EXPECT_TRUE(std::filesystem::file_size(dir / "f.png") > 1000);
}

TEST(CurvatureTool, CompareGivesThePrePostTable) {
  TempDir dir;
  // Pre: a sphere smaller than the radius (surface variation 1/3: all high); post: a plane (flat).
  tk::io::WritePlyMesh(dir / "pre.ply", tk::rockmass::testing::Icosphere(0.1, 3));
  tk::io::WritePlyMesh(dir / "post.ply", tk::rockmass::testing::PlaneGrid(2.0, 20));
  for (const char* name : {"pre", "post"}) {
    const auto res = RunTool("curvature", {(dir / (std::string(name) + ".ply")).string(),
                                           "--radius", "0.25", "--report",
                                           (dir / (std::string(name) + ".json")).string(), "-q"});
    ASSERT_EQ(res.exit_code, 0) << res.err;
  }
  const auto res = RunTool("curvature", {"--compare", (dir / "pre.json").string(),
                                         (dir / "post.json").string(), "--report",
                                         (dir / "cmp.json").string()});
  ASSERT_EQ(res.exit_code, 0) << res.err;
  EXPECT_NE(res.out.find("high_curvature_ratio"), std::string::npos);
  const auto cmp = ReadJson(dir / "cmp.json")["results"];
  const double before = cmp["high_curvature_ratio"]["before"].get<double>();
  EXPECT_DOUBLE_EQ(before, 1.0);
  EXPECT_EQ(cmp["high_curvature_ratio"]["after"].get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(cmp["high_curvature_ratio_reduction"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(cmp["classes"][0]["after"].get<double>(), 1.0);  // all flat after
}

TEST(CurvatureTool, BadInputsGiveExitOneAndNameTheFile) {
  TempDir dir;
  tk::testing::WriteBytes(dir / "garbage.ply", "this is not a ply file\n");
  tk::testing::WriteBytes(dir / "empty.ply", "");
  for (const auto& name : {"missing.ply", "garbage.ply", "empty.ply"}) {
    const auto path = (dir / name).string();
    const auto res = RunTool("curvature", {path, "-o", (dir / "o.ply").string()});
    EXPECT_EQ(res.exit_code, 1) << name;
    EXPECT_NE(res.err.find(name), std::string::npos) << res.err;
    EXPECT_EQ(res.err.rfind("curvature: error: ", 0), 0u) << res.err;
    EXPECT_FALSE(std::filesystem::exists(dir / "o.ply"));
  }
  // A cloud without faces only supports surface variation.
  tk::io::PointCloud cloud;
  cloud.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {0.5, 0.5, 0}};
  tk::io::WritePly(dir / "cloud.ply", cloud);
  auto res = RunTool("curvature", {(dir / "cloud.ply").string(), "--measure", "mean", "-o",
                                   (dir / "o.ply").string()});
  EXPECT_EQ(res.exit_code, 1);
  EXPECT_NE(res.err.find("cloud.ply"), std::string::npos) << res.err;
  EXPECT_NE(res.err.find("surface_variation"), std::string::npos) << res.err;
  // All points on a line.
  cloud.positions.clear();
  for (int i = 0; i < 50; ++i) cloud.positions.emplace_back(0.01 * i, 0.02 * i, 0.0);
  tk::io::WritePly(dir / "line.ply", cloud);
  res = RunTool("structplanes", {(dir / "line.ply").string(), "--frame", "enu", "--report", (dir / "l.json").string()});
  EXPECT_EQ(res.exit_code, 1);
  EXPECT_NE(res.err.find("on a line"), std::string::npos) << res.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "l.json"));
  res = RunTool("curvature", {(dir / "cloud.ply").string(), "--classes", "0.2,0.1", "-o",
                              (dir / "o.ply").string()});
  EXPECT_EQ(res.exit_code, 2) << res.err;
  res = RunTool("curvature", {"--compare", (dir / "cloud.ply").string(), (dir / "cloud.ply").string()});
  EXPECT_EQ(res.exit_code, 1) << res.err;
}

// The sawtooth of tests/rockmass: two sets of known orientation, written as a PLY.
tk::io::TriangleMesh Sawtooth() {
  const double pitch = 0.5, d = 0.2, h_up = 0.3, width = 3.0;
  tk::io::TriangleMesh mesh;
  auto& p = mesh.vertices.positions;
  const int teeth = 6;
  for (int t = 0; t <= teeth; ++t) {
    p.emplace_back(0, 0, t * pitch);
    p.emplace_back(width, 0, t * pitch);
    if (t < teeth) {
      p.emplace_back(0, -d, t * pitch + h_up);
      p.emplace_back(width, -d, t * pitch + h_up);
    }
  }
  for (int t = 0; t < teeth; ++t) {
    const int b = 4 * t, r = b + 2, n = b + 4;
    mesh.faces.push_back({b, b + 1, r});
    mesh.faces.push_back({b + 1, r + 1, r});
    mesh.faces.push_back({r, r + 1, n});
    mesh.faces.push_back({r + 1, n + 1, n});
  }
  return mesh;
}

TEST(StructplanesTool, RefusesAnUnknownFrame) {
  TempDir dir;
  tk::io::WritePlyMesh(dir / "saw.ply", Sawtooth());
  const auto res = RunTool("structplanes", {(dir / "saw.ply").string()});
  EXPECT_EQ(res.exit_code, 1);
  EXPECT_NE(res.err.find("--up"), std::string::npos) << res.err;
  EXPECT_NE(res.err.find("--frame model"), std::string::npos) << res.err;
}

TEST(StructplanesTool, SawtoothSetsOrientationsSharesAndOutputs) {
  TempDir dir;
  tk::io::WritePlyMesh(dir / "saw.ply", Sawtooth());
  // Rotate the frame: the mesh's drive axis (-y is out of the face, so the drive is +y) points
  // east: dip directions turn by +90.
  const auto res = RunTool("structplanes",
                           {(dir / "saw.ply").string(), "--tunnel-azimuth", "90", "--initial-sets",
                            "2", "-o", (dir / "sets.ply").string(), "--csv",
                            (dir / "sets.csv").string(), "--stereonet-png",
                            (dir / "net.png").string(), "--face-png", (dir / "face.png").string(),
                            "--report", (dir / "r.json").string(), "-q"});
  ASSERT_EQ(res.exit_code, 0) << res.err;
  const auto sets = ReadJson(dir / "r.json")["results"]["sets"];
  ASSERT_EQ(sets.size(), 2u);
  // Lower facet: rises d over h_up -> upward normal (0, h_up, d): dip = atan(h_up/d) towards
  // north in the mesh, east after the rotation. Upper facet: (0, -(pitch - h_up), d) -> west.
  const double dip_lower = std::atan2(0.3, 0.2) * 180 / M_PI;
  const double dip_upper = std::atan2(0.2, 0.2) * 180 / M_PI;
  double share_sum = 0;
  for (const auto& s : sets) {
    share_sum += s["area_share"].get<double>();
    const double dd = s["dip_direction_deg"].get<double>();
    if (std::abs(dd - 90) < kFloatAngleTolerance) {
      EXPECT_NEAR(s["dip_deg"].get<double>(), dip_lower, kFloatAngleTolerance);
    } else {
      EXPECT_NEAR(dd, 270, kFloatAngleTolerance);
      EXPECT_NEAR(s["dip_deg"].get<double>(), dip_upper, kFloatAngleTolerance);
    }
  }
  EXPECT_NEAR(share_sum, 1.0, 1e-9);
  const auto out = tk::io::ReadPlyMesh(dir / "sets.ply");
  ASSERT_NE(out.FindFaceField("set_id"), nullptr);
  ASSERT_NE(out.FindFaceField("red"), nullptr);
  EXPECT_GT(std::filesystem::file_size(dir / "net.png"), 1000u);
  EXPECT_GT(std::filesystem::file_size(dir / "face.png"), 1000u);
  EXPECT_NE(tk::testing::ReadBytes(dir / "sets.csv").find("set,dip_deg"), std::string::npos);
}

// --elements triangles on a level plane of 3 cm squares: exact, no normal noise and no averaging;
// with 2 mm of vertex noise the normals are averaged over a neighbourhood (docs/structplanes.md
// "Noisy triangles") and the plane is one set within the 3 deg and 2 point bars of the truth
// (dip 0, the whole area).
TEST(StructplanesTool, NoisyTrianglesAreAveragedExactOnesKept) {
  TempDir dir;
  for (const bool noisy : {false, true}) {
    auto mesh = tk::rockmass::testing::PlaneGrid(1.2, 40);
    std::mt19937 gen(5);
    std::normal_distribution<double> normal(0.0, 0.002);
    if (noisy) {
      for (auto& v : mesh.vertices.positions) v += Eigen::Vector3d(normal(gen), normal(gen), normal(gen));
    }
    tk::io::WritePlyMesh(dir / "plane.ply", mesh);
    const auto res = RunTool("structplanes", {(dir / "plane.ply").string(), "--frame", "enu", "--elements",
                                              "triangles", "--report", (dir / "p.json").string(), "-q"});
    ASSERT_EQ(res.exit_code, 0) << res.err;
    const auto results = ReadJson(dir / "p.json")["results"];
    SCOPED_TRACE(results.dump());
    const double noise = results["triangle_normal_noise_deg"].get<double>();
    const double radius = results["normal_smoothing_radius_m"].get<double>();
    if (!noisy) {
      EXPECT_LT(noise, 1e-3);  // float coordinates
      EXPECT_EQ(radius, 0.0);
    } else {
      EXPECT_GT(noise, 1.0);
      EXPECT_GT(radius, 0.03);  // more than a triangle
    }
    ASSERT_FALSE(results["sets"].empty());
    EXPECT_LT(results["sets"][0]["dip_deg"].get<double>(), 3.0);
    EXPECT_NEAR(results["sets"][0]["area_share"].get<double>(), 1.0, 0.02);
    EXPECT_EQ(results["background_area_share"].get<double>(), 0.0);  // --uniform-background is off
  }
}

TEST(StructplanesTool, BadInputs) {
  TempDir dir;
  tk::io::PointCloud cloud;
  cloud.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  tk::io::WritePly(dir / "cloud.ply", cloud);
  auto res = RunTool("structplanes", {(dir / "cloud.ply").string(), "--frame", "enu"});
  EXPECT_EQ(res.exit_code, 1);
  EXPECT_NE(res.err.find("cloud.ply"), std::string::npos) << res.err;
  EXPECT_NE(res.err.find("distinct points"), std::string::npos) << res.err;
  // All points on a line.
  cloud.positions.clear();
  for (int i = 0; i < 50; ++i) cloud.positions.emplace_back(0.01 * i, 0.02 * i, 0.0);
  tk::io::WritePly(dir / "line.ply", cloud);
  res = RunTool("structplanes", {(dir / "line.ply").string(), "--frame", "enu", "--report", (dir / "l.json").string()});
  EXPECT_EQ(res.exit_code, 1);
  EXPECT_NE(res.err.find("on a line"), std::string::npos) << res.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "l.json"));
  tk::io::WritePlyMesh(dir / "saw.ply", Sawtooth());
  res = RunTool("structplanes", {(dir / "saw.ply").string(), "--frame", "enu", "--high-mask",
                                 (dir / "saw.ply").string()});
  EXPECT_EQ(res.exit_code, 1);
  EXPECT_NE(res.err.find("`high`"), std::string::npos) << res.err;
  res = RunTool("structplanes", {(dir / "saw.ply").string(), "--frame", "enu", "--method", "magic"});
  EXPECT_EQ(res.exit_code, 2);
  res = RunTool("structplanes", {(dir / "saw.ply").string(), "--frame", "enu", "--tunnel-azimuth", "3"});
  EXPECT_EQ(res.exit_code, 2);
  res = RunTool("structplanes", {(dir / "saw.ply").string(), "--frame", "enu", "--rim-rings", "11"});
  EXPECT_EQ(res.exit_code, 2);
  EXPECT_NE(res.err.find("--rim-rings"), std::string::npos) << res.err;
}

// Defects a mesh from another program may carry: a face repeating a vertex, a zero-area
// (collinear) face, an edge shared by three faces, an unreferenced vertex. Both tools must run,
// count them in the report, and give the same sets as on the clean mesh.
TEST(RockmassTools, DefectiveMeshesAreReportedNotFatal) {
  TempDir dir;
  tk::io::TriangleMesh mesh = Sawtooth();
  const int n = static_cast<int>(mesh.vertices.positions.size());
  auto& p = mesh.vertices.positions;
  p.emplace_back(1.5, 0, 0.0);    // n: on the bottom edge, between vertices 0 and 1
  p.emplace_back(1.5, 1.0, 0.1);  // n + 1: a fin standing on edge (0, 1): third face on it
  p.emplace_back(9.0, 9.0, 9.0);  // n + 2: referenced by no face
  mesh.faces.push_back({0, 0, 1});        // repeated vertex
  mesh.faces.push_back({0, n, 1});        // collinear: zero area
  mesh.faces.push_back({0, 1, n + 1});    // non-manifold edge (0, 1)
  tk::io::WritePlyMesh(dir / "defects.ply", mesh);

  auto res = RunTool("curvature", {(dir / "defects.ply").string(), "-o",
                                   (dir / "c.ply").string(), "--report",
                                   (dir / "c.json").string(), "-q"});
  ASSERT_EQ(res.exit_code, 0) << res.err;
  const auto checks = ReadJson(dir / "c.json")["results"]["mesh_checks"];
  EXPECT_EQ(checks["degenerate_faces"], 2) << checks;
  EXPECT_GE(checks["nonmanifold_edges"], 1) << checks;
  EXPECT_EQ(checks["unreferenced_vertices"], 1) << checks;

  res = RunTool("structplanes", {(dir / "defects.ply").string(), "--frame", "enu", "--report",
                                 (dir / "s.json").string(), "-q"});
  ASSERT_EQ(res.exit_code, 0) << res.err;
  const auto sets = ReadJson(dir / "s.json")["results"]["sets"];
  // The same sets as on the clean mesh: each clean set found with its orientation and area (the
  // defects add only the fin, a face of its own orientation).
  tk::io::WritePlyMesh(dir / "clean.ply", Sawtooth());
  res = RunTool("structplanes", {(dir / "clean.ply").string(), "--frame", "enu", "--report",
                                 (dir / "clean.json").string(), "-q"});
  ASSERT_EQ(res.exit_code, 0) << res.err;
  const auto clean = ReadJson(dir / "clean.json")["results"]["sets"];
  ASSERT_EQ(clean.size(), 2u) << clean;
  for (const auto& c : clean) {
    bool found = false;
    for (const auto& s : sets) {
      found |= std::abs(s["dip_deg"].get<double>() - c["dip_deg"].get<double>()) < kFloatAngleTolerance &&
               std::abs(s["dip_direction_deg"].get<double>() - c["dip_direction_deg"].get<double>()) <
                   kFloatAngleTolerance &&
               std::abs(s["area_m2"].get<double>() - c["area_m2"].get<double>()) < 1e-3 * c["area_m2"].get<double>();
    }
    EXPECT_TRUE(found) << "clean set " << c << " not among " << sets;
  }

  // An index past the vertex list is a broken file, not a defect to live with.
  tk::testing::WriteBytes(dir / "broken.ply",
                          "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
                          "property float y\nproperty float z\nelement face 1\n"
                          "property list uchar int vertex_indices\nend_header\n"
                          "0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n");
  res = RunTool("curvature", {(dir / "broken.ply").string(), "-o", (dir / "b.ply").string()});
  EXPECT_EQ(res.exit_code, 1) << res.err;
  EXPECT_NE(res.err.find("broken.ply"), std::string::npos) << res.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "b.ply"));
  res = RunTool("structplanes", {(dir / "broken.ply").string(), "--frame", "enu"});
  EXPECT_EQ(res.exit_code, 1) << res.err;
  EXPECT_NE(res.err.find("broken.ply"), std::string::npos) << res.err;
}

}  // namespace
