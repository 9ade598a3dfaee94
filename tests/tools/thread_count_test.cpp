// Same inputs and seed -> same bytes at any --threads (docs/cli.md): each tool runs at 1 and at 2
// threads, and a second time at 2 (a run-to-run difference would show there), and every output
// file must be byte-identical. Tools with their own such test elsewhere: match, densify, poisson,
// synth (tunnel, roadway, face). Run reports are left out (they hold timings), so each tool's
// --report goes to a file named report.json. segment is the exception docs/cli.md states: its
// network's libtorch kernels sum in a thread-dependent order, so its test checks the stated bound.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "../rockmass/test_meshes.hpp"
#include "../sfm/synthetic_scene.hpp"
#include "tk/io/ply.hpp"
#include "tk/testing/json.hpp"
#include "tk/testing/run_tool.hpp"
#include "tk/testing/temp_dir.hpp"

namespace {

namespace fs = std::filesystem;
using tk::testing::ReadBytes;
using tk::testing::RunTool;
using tk::testing::SourceDir;
using tk::testing::TempDir;

// Every file under `dir` (relative name -> bytes), run reports left out (they hold timings).
std::map<std::string, std::string> Files(const fs::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (e.is_regular_file() && e.path().filename() != "report.json") {
      out[fs::relative(e.path(), dir).string()] = ReadBytes(e.path());
    }
  }
  return out;
}

// Runs `args(out_dir)` with --threads 1, 2 and 2 again (each into its own empty folder) and expects
// the same files with the same bytes.
void ExpectSameBytesAtAnyThreadCount(const std::string& tool, const fs::path& dir,
                                     const std::function<std::vector<std::string>(const fs::path&)>& args) {
  std::vector<std::map<std::string, std::string>> runs;
  int n = 0;
  for (const char* threads : {"1", "2", "2"}) {
    const fs::path out = dir / (tool + "_run" + std::to_string(n++));
    fs::create_directories(out);
    std::vector<std::string> a = {"--threads", threads, "-q"};
    const auto rest = args(out);
    a.insert(a.end(), rest.begin(), rest.end());
    const auto r = RunTool(tool, a);
    ASSERT_EQ(r.exit_code, 0) << tool << " --threads " << threads << ": " << r.err;
    runs.push_back(Files(out));
    ASSERT_FALSE(runs.back().empty()) << tool << " wrote nothing";
  }
  for (std::size_t i = 1; i < runs.size(); ++i) {
    ASSERT_EQ(runs[i].size(), runs[0].size()) << tool;
    for (const auto& [name, bytes] : runs[0]) {
      EXPECT_TRUE(runs[i].count(name) && runs[i].at(name) == bytes)
          << tool << ": " << name << " differs between --threads 1 and run " << i << " at --threads 2";
    }
  }
}

// A short synth tunnel scene in `dir` (its cloud feeds convert and profiles).
fs::path TunnelScene(const TempDir& dir) {
  const fs::path s = dir / "scene";
  const auto r = RunTool("synth", {"--config", (SourceDir() / "datasets/synth/tunnel-small.json").string(), "-q",
                                   "tunnel", "-o", s.string(), "--segment", "straight:12", "--segment", "left:25:20",
                                   "--spacing", "0.06"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return s;
}

TEST(SameBytesAtAnyThreadCount, Convert) {
  TempDir dir;
  const fs::path scene = TunnelScene(dir);
  ExpectSameBytesAtAnyThreadCount("convert", dir.path(), [&](const fs::path& out) {
    return std::vector<std::string>{(scene / "cloud.ply").string(), "-o", (out / "cloud.las").string()};
  });
}

TEST(SameBytesAtAnyThreadCount, Profiles) {
  TempDir dir;
  const fs::path scene = TunnelScene(dir);
  ExpectSameBytesAtAnyThreadCount("profiles", dir.path(), [&](const fs::path& out) {
    return std::vector<std::string>{(scene / "cloud.ply").string(), "-o", (out / "p").string(),
                                    "--plots", "1", "--design", "horseshoe:5.5:4.8"};
  });
}

TEST(SameBytesAtAnyThreadCount, CurvatureAndStructplanes) {
  TempDir dir;
  tk::io::WritePlyMesh(dir / "cylinder.ply", tk::rockmass::testing::Cylinder(2.0, 6.0, 96, 48));
  ExpectSameBytesAtAnyThreadCount("curvature", dir.path(), [&](const fs::path& out) {
    return std::vector<std::string>{(dir / "cylinder.ply").string(), "--measure", "mean", "-o",
                                    (out / "c.ply").string()};
  });
  ExpectSameBytesAtAnyThreadCount("structplanes", dir.path(), [&](const fs::path& out) {
    return std::vector<std::string>{(dir / "cylinder.ply").string(), "--frame", "enu", "-o",
                                    (out / "s.ply").string(), "--csv", (out / "s.csv").string()};
  });
}

TEST(SameBytesAtAnyThreadCount, Sfm) {
  TempDir dir;
  tk::testing::SyntheticSceneOptions options;
  options.stations = 2;
  options.images_per_station = 5;
  options.num_points = 800;
  tk::testing::WriteSyntheticScene(options, dir / "db.db", dir / "markers.csv", dir / "control.csv");
  ExpectSameBytesAtAnyThreadCount("sfm", dir.path(), [&](const fs::path& out) {
    return std::vector<std::string>{(dir / "db.db").string(), "-o", (out / "sparse").string(), "--format", "text",
                                    "--ply", (out / "sparse.ply").string()};
  });
}

// A small synth face with the short trace population: its mesh feeds curvature, structplanes,
// traces, blastrules and report; two 480 px photos feed enhance.
fs::path FaceScene(const TempDir& dir) {
  const fs::path s = dir / "face";
  const auto r = RunTool("synth", {"--seed", "9", "-q", "face", "-o", s.string(), "--traces", "short", "--width-m", "4",
                                   "--height-m", "3", "--mesh-step-m", "0.03", "--stations", "1", "--cols", "2",
                                   "--rows", "1", "--width-px", "480", "--markers", "0", "--format", "png"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return s;
}

TEST(SameBytesAtAnyThreadCount, EnhanceAndCalibrate) {
  TempDir dir;
  const fs::path face = FaceScene(dir);
  ExpectSameBytesAtAnyThreadCount("enhance", dir.path(), [&](const fs::path& out) {
    return std::vector<std::string>{(face / "images").string(), "-o", (out / "images").string(), "--count-sift",
                                    "--report", (out / "report.json").string()};
  });
  const auto r = RunTool("synth", {"--seed", "11", "-q", "chessboard", "-o", (dir / "board").string(), "--views", "6",
                                   "--width-px", "480", "--height-px", "360"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ExpectSameBytesAtAnyThreadCount("calibrate", dir.path(), [&](const fs::path& out) {
    return std::vector<std::string>{(dir / "board" / "images").string(), "-o", (out / "camera.yml").string(),
                                    "--errors-png", (out / "errors.png").string()};
  });
}

TEST(SameBytesAtAnyThreadCount, TracesBlastrulesAndReport) {
  TempDir dir;
  const fs::path face = FaceScene(dir);
  const std::string mesh = (face / "mesh.ply").string();
  ExpectSameBytesAtAnyThreadCount("traces", dir.path(), [&](const fs::path& out) {
    return std::vector<std::string>{mesh, "--only", "region=0", "-o", (out / "t.json").string(), "--csv",
                                    (out / "t.csv").string(), "--obj", (out / "t.obj").string(), "--png",
                                    (out / "t.png").string(), "--report", (out / "report.json").string()};
  });
  // The indices once, then the rule engine and the report page over them.
  const fs::path steps = dir / "steps";
  fs::create_directories(steps);
  for (const auto& [tool, args] : std::vector<std::pair<std::string, std::vector<std::string>>>{
           {"curvature", {mesh, "--only", "region=0", "-o", (steps / "curv.ply").string(), "--report",
                          (steps / "curvature.json").string()}},
           {"structplanes", {mesh, "--only", "region=0", "--frame", "enu", "-o", (steps / "sp.ply").string(),
                             "--report", (steps / "structplanes.json").string()}},
           {"traces", {mesh, "--only", "region=0", "-o", (steps / "traces_found.json").string(), "--obj",
                       (steps / "traces.obj").string(), "--report", (steps / "traces.json").string()}}}) {
    std::vector<std::string> a = {"-q"};
    a.insert(a.end(), args.begin(), args.end());
    const auto r = RunTool(tool, a);
    ASSERT_EQ(r.exit_code, 0) << tool << ": " << r.err;
  }
  ExpectSameBytesAtAnyThreadCount("blastrules", dir.path(), [&](const fs::path& out) {
    return std::vector<std::string>{"--design", (SourceDir() / "datasets/blast/huangtai.json").string(), "--rules",
                                    (SourceDir() / "datasets/blast/rules-face-blasting.json").string(), "--mesh",
                                    (steps / "curv.ply").string(), "--curvature", (steps / "curvature.json").string(),
                                    "--structplanes", (steps / "structplanes.json").string(), "--traces",
                                    (steps / "traces.json").string(), "-o", (out / "adjusted.json").string(),
                                    "--markdown", (out / "rules.md").string(), "--svg", (out / "layout.svg").string(),
                                    "--png", (out / "layout.png").string()};
  });
  ExpectSameBytesAtAnyThreadCount("report", dir.path(), [&](const fs::path& out) {
    return std::vector<std::string>{steps.string(), "--kind", "face", "-o", (out / "face.html").string()};
  });
}

// The roadway tools on the small twin scene: calibration, split, regions, views and the model.
TEST(SameBytesAtAnyThreadCount, RoadwayTools) {
  TempDir dir;
  const std::string s = (dir / "scene").string();
  auto r = RunTool("synth", {"--config", (SourceDir() / "datasets/synth/roadway-twin-small.json").string(), "-q",
                             "roadway", "-o", s});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ExpectSameBytesAtAnyThreadCount("fuse", dir.path(), [&](const fs::path& out) {
    return std::vector<std::string>{"calibrate", s + "/calib", "--camera", s + "/camera.yml", "-o",
                                    (out / "extrinsics.json").string()};
  });
  const std::string extrinsics = (dir / "fuse_run0" / "extrinsics.json").string();
  ExpectSameBytesAtAnyThreadCount("fuse", dir.path() / "segment", [&](const fs::path& out) {
    return std::vector<std::string>{"segment", s + "/lidar.ply", "--image", s + "/image.png", "--camera",
                                    s + "/camera.yml", "--extrinsics", extrinsics, "--navigation",
                                    s + "/navigation.json", "--rig", s + "/rig.json", "--corners",
                                    s + "/corners.json", "-o", (out / "segment").string()};
  });
  const fs::path seg = dir / "segment" / "fuse_run0" / "segment";
  ExpectSameBytesAtAnyThreadCount("regiongrow", dir.path(), [&](const fs::path& out) {
    return std::vector<std::string>{(seg / "segmented.ply").string(), "-o", (out / "regions").string(), "--image",
                                    s + "/image.png", "--camera", s + "/camera.yml", "--segment",
                                    (seg / "segment.json").string()};
  });
  ExpectSameBytesAtAnyThreadCount("orthoview", dir.path(), [&](const fs::path& out) {
    return std::vector<std::string>{"--image", s + "/image.png", "--camera", s + "/camera.yml", "--segment",
                                    (seg / "segment.json").string(), "-o", (out / "ortho").string()};
  });
  const fs::path regions = dir / "regiongrow_run0" / "regions";
  const fs::path ortho = dir / "orthoview_run0" / "ortho";
  ExpectSameBytesAtAnyThreadCount("twin", dir.path(), [&](const fs::path& out) {
    return std::vector<std::string>{"--orthoview", ortho.string(), "--features", (regions / "features.ply").string(),
                                    "-o", (out / "twin").string()};
  });
}

// The per-point field `name` of a PLY cloud.
std::vector<double> Field(const fs::path& ply, const std::string& name) {
  const tk::io::PointCloud cloud = tk::io::ReadPly(ply);
  const tk::io::ScalarField* f = cloud.FindField(name);
  EXPECT_NE(f, nullptr) << ply << " has no field " << name;
  return f ? f->values : std::vector<double>{};
}

// segment: the geometric method keeps the bytes; the network (libtorch) keeps the labels and
// classes, and its confidence stays within the bound docs/cli.md states (1e-5); training repeats
// its weights at --threads 1 and its loss at --threads 2 agrees to 1e-6 relative.
TEST(SameBytesAtAnyThreadCount, SegmentWithinTheStatedBound) {
  TempDir dir;
  const fs::path cloud = TunnelScene(dir) / "cloud.ply";
  ExpectSameBytesAtAnyThreadCount("segment", dir.path() / "geometric", [&](const fs::path& out) {
    return std::vector<std::string>{"predict", cloud.string(), "-o", (out / "labelled.ply").string(),
                                    "--method", "geometric", "--report", (out / "report.json").string()};
  });
#ifdef TK_HAVE_TORCH
  const std::string model = (SourceDir() / "datasets/models/segment-default").string();
  std::vector<fs::path> outputs;
  for (const char* threads : {"1", "2", "1"}) {
    outputs.push_back(dir / ("network" + std::to_string(outputs.size()) + ".ply"));
    const auto r = RunTool("segment", {"--threads", threads, "-q", "predict", cloud.string(), "-o",
                                       outputs.back().string(), "--model", model});
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  EXPECT_EQ(ReadBytes(outputs[0]), ReadBytes(outputs[2])) << "two runs at --threads 1 differ";
  for (const char* name : {"label", "class"}) {
    EXPECT_EQ(Field(outputs[0], name), Field(outputs[1], name)) << name << " differs at --threads 2";
  }
  const std::vector<double> c1 = Field(outputs[0], "confidence"), c2 = Field(outputs[1], "confidence");
  ASSERT_EQ(c1.size(), c2.size());
  double worst = 0;
  for (std::size_t i = 0; i < c1.size(); ++i) worst = std::max(worst, std::abs(c1[i] - c2[i]));
  std::printf("segment predict: confidence at --threads 2 within %.2g of --threads 1\n", worst);
  EXPECT_LE(worst, 1e-5);

  // A tiny training run: 4 steps of 2 blocks of 256 points.
  std::vector<fs::path> models;
  for (const char* threads : {"1", "1", "2"}) {
    models.push_back(dir / ("model" + std::to_string(models.size())));
    const auto r = RunTool("segment", {"--seed", "5", "--threads", threads, "-q", "train", cloud.string(), "-o",
                                       models.back().string(), "--label-field", "label", "--points", "256",
                                       "--width", "0.25", "--neighbours", "16,16,16,16", "--batch", "2",
                                       "--steps-per-epoch", "4", "--epochs", "1"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  EXPECT_EQ(ReadBytes(models[0] / "weights.bin"), ReadBytes(models[1] / "weights.bin"))
      << "two trainings at --threads 1 differ";
  const double loss1 = tk::testing::ReadJson(models[0] / "model.json")["training"]["final_loss"].get<double>();
  const double loss2 = tk::testing::ReadJson(models[2] / "model.json")["training"]["final_loss"].get<double>();
  std::printf("segment train: final loss %.12g at --threads 1, %.12g at --threads 2\n", loss1, loss2);
  EXPECT_LE(std::abs(loss1 - loss2), 1e-6 * std::abs(loss1));
#endif
}

}  // namespace
