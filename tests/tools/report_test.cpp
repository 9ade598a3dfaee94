// The `report` tool on small real step outputs: missing steps show as not run (never zeros), bad
// folders are refused, and the page renders its 3D model in headless Chromium with no console
// errors (skipped with a message where chromium is not installed).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "tk/io/ply.hpp"
#include "tk/testing/json.hpp"
#include "tk/testing/run_tool.hpp"
#include "tk/testing/temp_dir.hpp"

namespace {

using tk::testing::ReadJson;
using tk::testing::RunTool;
using tk::testing::TempDir;

// A bumpy 40 x 40 grid (3200 triangles) with a per-face `class` field in four bands.
tk::io::TriangleMesh BumpyGrid() {
  tk::io::TriangleMesh mesh;
  constexpr int n = 41;
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      const double x = i * 0.1, y = j * 0.1;
      mesh.vertices.positions.emplace_back(x, y, 0.15 * std::sin(2 * x) * std::cos(3 * y));
    }
  }
  auto& cls = mesh.AddFaceField("class", tk::io::ScalarType::kUInt8);
  for (int j = 0; j + 1 < n; ++j) {
    for (int i = 0; i + 1 < n; ++i) {
      const int a = j * n + i;
      mesh.faces.emplace_back(a, a + 1, a + n + 1);
      mesh.faces.emplace_back(a, a + n + 1, a + n);
    }
  }
  cls.values.resize(mesh.faces.size());
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) cls.values[f] = (f / 800) % 4;
  return mesh;
}

// A real run report: `convert --info` of the grid's vertices.
void ConvertInfo(const TempDir& dir) {
  const auto r = RunTool("convert", {(dir / "grid.ply").string(), "--info", "-q", "--report",
                                     (dir / "steps" / "convert.json").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
}

TEST(ReportTool, StepsWithoutReportsAreNotRunNeverZeros) {
  TempDir dir;
  std::filesystem::create_directories(dir / "steps");
  tk::io::WritePlyMesh(dir / "grid.ply", BumpyGrid());
  ConvertInfo(dir);
  const auto r = RunTool("report", {(dir / "steps").string(), "--kind", "tunnel", "--no-3d", "-o",
                                    (dir / "page.html").string(), "--png",
                                    (dir / "summary.png").string(), "-q", "--report",
                                    (dir / "report.json").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto doc = ReadJson(dir / "report.json");
  const auto& results = doc["results"];
  EXPECT_EQ(results["kind"], "tunnel");
  for (const auto& s : results["sections"]) {
    // Neither segment nor profiles ran: both sections are not run, with no highlight numbers.
    EXPECT_FALSE(s["run"].get<bool>()) << s.dump();
    EXPECT_TRUE(s["highlights"].empty()) << s.dump();
  }
  int run = 0;
  for (const auto& s : results["steps"]) run += s["run"].get<bool>();
  EXPECT_EQ(run, 1);  // convert
  const std::string html = tk::testing::ReadBytes(dir / "page.html");
  EXPECT_NE(html.find("not run: no report of profiles"), std::string::npos);
  EXPECT_NE(html.find("not run: no report of segment"), std::string::npos);
  EXPECT_EQ(html.find("RMSE raw (mean)"), std::string::npos);  // no profile numbers invented
  EXPECT_FALSE(cv::imread((dir / "summary.png").string()).empty());
}

TEST(ReportTool, BadFoldersAreRefusedWithTheirName) {
  TempDir dir;
  const auto missing = RunTool("report", {(dir / "nope").string(), "-o", (dir / "a.html").string()});
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.err.find("nope"), std::string::npos) << missing.err;

  std::filesystem::create_directories(dir / "empty");
  const auto empty = RunTool("report", {(dir / "empty").string(), "-o", (dir / "b.html").string()});
  EXPECT_EQ(empty.exit_code, 1);
  EXPECT_NE(empty.err.find("no run report"), std::string::npos) << empty.err;

  std::filesystem::create_directories(dir / "bad");
  tk::testing::WriteBytes(dir / "bad" / "broken.json", "{\"tool\": \"curvature\", ");
  const auto bad = RunTool("report", {(dir / "bad").string(), "-o", (dir / "c.html").string()});
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find("broken.json"), std::string::npos) << bad.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "c.html"));

  const auto usage = RunTool("report", {(dir / "bad").string(), "--kind", "bridge", "-o",
                                        (dir / "d.html").string()});
  EXPECT_EQ(usage.exit_code, 2);
}

// A grid with one V-groove along y = 2 (x from 0.5 to 3.5), 3 cm deep: traces finds it.
tk::io::TriangleMesh GroovedGrid() {
  tk::io::TriangleMesh mesh = BumpyGrid();
  for (auto& p : mesh.vertices.positions) {
    const double dx = std::max({0.5 - p.x(), p.x() - 3.5, 0.0});
    const double d = std::hypot(dx, p.y() - 2.0);
    p.z() = -0.3 * std::max(0.0, 0.1 - d);
  }
  mesh.face_fields.clear();
  return mesh;
}

// The traces step writes two JSON files with its tool name, its data (-o) and its run report
// (with the comparison against the truth): the face page shows the run report's recall and
// precision, whatever the file names' order.
TEST(ReportTool, FacePageShowsTracesRecallAndPrecisionFromTheRunReport) {
  for (const char* data_name : {"traces_found.json", "z_traces.json"}) {
    TempDir dir;
    std::filesystem::create_directories(dir / "steps");
    tk::io::WritePlyMesh(dir / "grid.ply", GroovedGrid());
    tk::testing::WriteBytes(dir / "truth.json",
                            R"({"traces": [{"points": [[0.5, 2, -0.03], [3.5, 2, -0.03]]}]})");
    auto r = RunTool("traces", {(dir / "grid.ply").string(), "--truth",
                                (dir / "truth.json").string(), "-o",
                                (dir / "steps" / data_name).string(), "--report",
                                (dir / "steps" / "traces_report.json").string(), "-q"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const auto truth = ReadJson(dir / "steps" / "traces_report.json")["results"]["truth"];
    r = RunTool("report", {(dir / "steps").string(), "--kind", "face", "--no-3d", "-o",
                           (dir / "page.html").string(), "-q", "--report",
                           (dir / "report.json").string()});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const auto doc = ReadJson(dir / "report.json");
    bool found = false;
    for (const auto& s : doc["results"]["sections"]) {
      if (s["id"] != "traces") continue;
      found = true;
      EXPECT_TRUE(s["run"].get<bool>());
      const auto& hl = s["highlights"];
      char recall[32], precision[32];
      std::snprintf(recall, sizeof recall, "%.1f %%", 100 * truth["recall"].get<double>());
      std::snprintf(precision, sizeof precision, "%.1f %%", 100 * truth["precision"].get<double>());
      EXPECT_EQ(hl["recall against the truth"], recall) << data_name << ": " << hl.dump();
      EXPECT_EQ(hl["precision against the truth"], precision) << data_name << ": " << hl.dump();
      EXPECT_NE(hl["traces"], "not reported") << hl.dump();
    }
    EXPECT_TRUE(found) << doc.dump();
  }
}

bool HaveChromium() { return std::system("command -v chromium > /dev/null 2>&1") == 0; }

TEST(ReportChromium, PageDrawsThe3DModelWithNoConsoleErrors) {
  if (!HaveChromium()) {
    GTEST_SKIP() << "chromium is not installed (scripts/setup installs it): the page is not "
                    "rendered";
  }
  TempDir dir;
  std::filesystem::create_directories(dir / "steps");
  tk::io::WritePlyMesh(dir / "grid.ply", BumpyGrid());
  ConvertInfo(dir);
  const auto page = dir / "page.html";
  const auto r = RunTool("report", {(dir / "steps").string(), "--kind", "tunnel", "--mesh",
                                    (dir / "grid.ply").string(), "-o", page.string(), "-q"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // From disk, no network: the page has no http(s) reference at all.
  const std::string html = tk::testing::ReadBytes(page);
  EXPECT_EQ(html.find("src=\"http"), std::string::npos);
  EXPECT_EQ(html.find("href=\"http"), std::string::npos);

  const auto shot = dir / "shot.png";
  const auto log = dir / "chromium.log";
  const std::string cmd =
      "timeout 120 chromium --headless=new --no-sandbox --disable-gpu --use-angle=swiftshader "
      "--enable-unsafe-swiftshader --no-first-run --no-default-browser-check --disable-extensions "
      "--proxy-server=127.0.0.1:9 --user-data-dir=" + (dir / "profile").string() +
      " --enable-logging=stderr --v=0 --window-size=1000,1400 --virtual-time-budget=10000"
      " --screenshot=" + shot.string() + " file://" + page.string() + " > " + log.string() +
      " 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << tk::testing::ReadBytes(log);
  // Console messages come as INFO:CONSOLE lines; any uncaught exception or console.error from the
  // page is an error. (SwiftShader's "GPU stall due to ReadPixels" performance note is not.)
  const std::string text = tk::testing::ReadBytes(log);
  std::size_t console_lines = 0;
  for (std::size_t at = text.find(":CONSOLE"); at != std::string::npos;
       at = text.find(":CONSOLE", at + 1)) {
    const std::string line = text.substr(at, text.find('\n', at) - at);
    ++console_lines;
    if (line.find("GL Driver Message") != std::string::npos) continue;
    ADD_FAILURE() << "console: " << line;
  }
  const cv::Mat img = cv::imread(shot.string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty()) << "no screenshot";
  // The viewer's canvas is cleared to #eef2f6 (BGR 246 242 238), used nowhere else on the page:
  // its pixels give the canvas box, and the model is what inside it is not that colour.
  int x0 = img.cols, y0 = img.rows, x1 = -1, y1 = -1;
  for (int y = 0; y < img.rows; ++y) {
    for (int x = 0; x < img.cols; ++x) {
      const auto& p = img.at<cv::Vec3b>(y, x);
      if (p[0] == 246 && p[1] == 242 && p[2] == 238) {
        x0 = std::min(x0, x), y0 = std::min(y0, y), x1 = std::max(x1, x), y1 = std::max(y1, y);
      }
    }
  }
  ASSERT_GT(x1 - x0, 200) << "no 3D canvas in the screenshot";
  ASSERT_GT(y1 - y0, 200) << "no 3D canvas in the screenshot";
  int model = 0, total = 0, coloured = 0;
  for (int y = y0; y <= y1; ++y) {
    for (int x = x0; x <= x1; ++x) {
      const auto& p = img.at<cv::Vec3b>(y, x);
      ++total;
      if (!(p[0] == 246 && p[1] == 242 && p[2] == 238)) {
        ++model;
        // The class bands are category colours: strongly saturated, unlike text or the page.
        const int mx = std::max({p[0], p[1], p[2]}), mn = std::min({p[0], p[1], p[2]});
        coloured += mx - mn > 60;
      }
    }
  }
  // The grid fills a good part of the default view: at least 5 % of the canvas is model, most of
  // it in the class colours.
  EXPECT_GT(model, total / 20) << model << " of " << total << " canvas pixels";
  EXPECT_GT(coloured, model / 2) << coloured << " coloured of " << model;
}

}  // namespace
