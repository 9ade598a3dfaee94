// End-to-end: synth roadway -> fuse calibrate -> fuse project / segment -> regiongrow ->
// orthoview -> twin -> twin view, each step checked against the scene's truth through files
// only. The tolerances are the requirements of the roadway twin, not the outputs observed.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "tk/geometry/camera.hpp"
#include "tk/io/camera_yaml.hpp"
#include "tk/io/gltf.hpp"
#include "tk/io/ply.hpp"
#include "tk/io/rigid_json.hpp"
#include "tk/testing/json.hpp"
#include "tk/testing/run_tool.hpp"
#include "tk/testing/temp_dir.hpp"

namespace {

namespace fs = std::filesystem;
using tk::testing::RunTool;

constexpr double kPi = 3.14159265358979323846;
constexpr double kMaxRotationErrorDeg = 0.2;   // extrinsics requirement
constexpr double kMaxTranslationError_m = 0.01;
constexpr double kMaxPixelError = 1.0;         // projected points vs truth
constexpr double kMinSplitAgreement = 0.97;    // region split vs true regions
constexpr double kMaxDimensionError = 0.02;    // d, w, h relative
constexpr double kMinPrecisionRecall = 0.9;    // feature points
constexpr double kMinOrthoAgreement = 0.9;     // warped truth region ids inside each view

using tk::testing::ReadJson;

tk::geometry::Rigid3d RigidFromJson(const nlohmann::json& j) { return tk::io::RigidFromJson(j, "test input"); }

class RoadwayTwin : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new tk::testing::TempDir();
    const fs::path d = dir_->path();
    auto run = [&](const std::string& tool, const std::vector<std::string>& args) {
      const auto r = RunTool(tool, args);
      log_ += "$ " + tool;
      for (const auto& a : args) log_ += " " + a;
      log_ += "\n" + r.err + "\n";
      if (r.exit_code != 0) ok_ = false;
      return r.exit_code == 0;
    };
    const std::string s = (d / "scene").string();
    ok_ = true;
    run("synth", {"--config", (tk::testing::SourceDir() / "datasets/synth/roadway-twin-small.json").string(), "-q",
                  "roadway", "-o", s}) &&
        run("fuse", {"-q", "calibrate", s + "/calib", "--camera", s + "/camera.yml", "-o", (d / "extrinsics.json").string()}) &&
        run("fuse", {"-q", "project", s + "/lidar.ply", "--image", s + "/image.png", "--camera", s + "/camera.yml",
                     "--extrinsics", (d / "extrinsics.json").string(), "-o", (d / "projected").string()}) &&
        run("fuse", {"-q", "segment", s + "/lidar.ply", "--image", s + "/image.png", "--camera", s + "/camera.yml",
                     "--extrinsics", (d / "extrinsics.json").string(), "--navigation", s + "/navigation.json",
                     "--rig", s + "/rig.json", "--corners", s + "/corners.json", "-o", (d / "segment").string()}) &&
        run("regiongrow", {"-q", (d / "segment/segmented.ply").string(), "-o", (d / "regions").string(), "--image",
                           s + "/image.png", "--camera", s + "/camera.yml", "--segment", (d / "segment/segment.json").string(),
                           "--report", (d / "regiongrow.json").string()}) &&
        run("orthoview", {"-q", "--image", s + "/image.png", "--camera", s + "/camera.yml", "--segment",
                          (d / "segment/segment.json").string(), "-o", (d / "ortho").string()}) &&
        run("twin", {"-q", "--orthoview", (d / "ortho").string(), "--features", (d / "regions/features.ply").string(),
                     "-o", (d / "twin").string()}) &&
        run("twin", {"-q", "view", (d / "twin/twin.glb").string(), "-o", (d / "view").string()});
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  void SetUp() override { ASSERT_TRUE(ok_) << log_; }
  static fs::path Scene() { return dir_->path() / "scene"; }
  static tk::testing::TempDir* dir_;
  static bool ok_;
  static std::string log_;
};
tk::testing::TempDir* RoadwayTwin::dir_ = nullptr;
bool RoadwayTwin::ok_ = false;
std::string RoadwayTwin::log_;

TEST_F(RoadwayTwin, ExtrinsicsMatchTheTruth) {
  const auto truth = RigidFromJson(ReadJson(Scene() / "extrinsics.json")["camera_from_lidar"]);
  const auto doc = ReadJson(dir_->path() / "extrinsics.json");
  const auto est = RigidFromJson(doc["camera_from_lidar"]);
  const double rot_deg = est.rotation.angularDistance(truth.rotation) * 180.0 / kPi;
  const double trans_m = (est.translation - truth.translation).norm();
  RecordProperty("rotation_error_deg", std::to_string(rot_deg));
  RecordProperty("translation_error_m", std::to_string(trans_m));
  std::cerr << "extrinsics error: " << rot_deg << " deg, " << trans_m * 1000 << " mm, "
            << doc["solver"]["iterations"] << " iterations, " << doc["views_used"] << " views\n";
  EXPECT_LE(rot_deg, kMaxRotationErrorDeg);
  EXPECT_LE(trans_m, kMaxTranslationError_m);
  EXPECT_LE(doc["solver"]["iterations"].get<int>(), 301);
  EXPECT_GE(doc["views_used"].get<int>(), 3);
}

TEST_F(RoadwayTwin, ProjectedPointsLandWithinAPixelOfTheTruth) {
  const auto camera = tk::io::CameraFromIntrinsics(tk::io::ReadCameraYaml(Scene() / "camera.yml"));
  const auto truth = RigidFromJson(ReadJson(Scene() / "extrinsics.json")["camera_from_lidar"]);
  const auto cloud = tk::io::ReadPly(dir_->path() / "projected/colored.ply");
  const auto* u = cloud.FindField("u");
  const auto* v = cloud.FindField("v");
  const auto* visible = cloud.FindField("visible");
  ASSERT_TRUE(u && v && visible);
  std::size_t n = 0, within = 0, shown = 0;
  double worst = 0.0;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (u->values[i] < 0) continue;
    const auto p = tk::geometry::ProjectPoint(camera, truth, cloud.positions[i]);
    ASSERT_TRUE(p.has_value());
    const double e = (*p - Eigen::Vector2d(u->values[i], v->values[i])).norm();
    worst = std::max(worst, e);
    within += e <= kMaxPixelError;
    shown += visible->values[i] > 0;
    ++n;
  }
  std::cerr << "projection: " << n << " points in view, worst " << worst << " px, " << shown << " visible\n";
  EXPECT_GT(n, cloud.size() / 3);
  EXPECT_EQ(within, n) << "worst " << worst << " px";
  EXPECT_LT(shown, n);  // the ducts hide some of the ribs
  EXPECT_GT(shown, n / 2);
}

TEST_F(RoadwayTwin, RegionSplitAndDimensionsMatchTheTruth) {
  const auto lidar = tk::io::ReadPly(Scene() / "lidar.ply");
  const auto seg = tk::io::ReadPly(dir_->path() / "segment/segmented.ply");
  const auto* truth = lidar.FindField("region");
  const auto* surface = seg.FindField("surface");
  const auto* index = seg.FindField("lidar_index");
  ASSERT_TRUE(truth && surface && index);
  std::size_t n = 0, agree = 0;
  for (std::size_t i = 0; i < seg.size(); ++i) {
    const int t = static_cast<int>(truth->values[static_cast<std::size_t>(index->values[i])]);
    if (t < 1 || t > 5) continue;  // ducts take the region of the wall they hang on
    ++n;
    agree += surface->values[i] == t;
  }
  const double share = static_cast<double>(agree) / std::max<std::size_t>(1, n);
  std::cerr << "split agreement " << share * 100 << " % of " << n << " points\n";
  EXPECT_GE(share, kMinSplitAgreement);
  const auto corners = ReadJson(Scene() / "corners.json");
  const auto dims = ReadJson(dir_->path() / "segment/segment.json")["dimensions"];
  for (const char* key : {"depth_d_m", "width_w_m", "height_h_m"}) {
    const double t = corners[key];
    const double e = dims[key];
    std::cerr << key << ": " << e << " (truth " << t << ")\n";
    EXPECT_LE(std::abs(e - t), kMaxDimensionError * t) << key;
  }
}

TEST_F(RoadwayTwin, DuctsAreTheFeatureObjects) {
  const auto lidar = tk::io::ReadPly(Scene() / "lidar.ply");
  const auto rg = tk::io::ReadPly(dir_->path() / "regions/regions.ply");
  const auto* truth = lidar.FindField("region");
  const auto* feature = rg.FindField("feature");
  const auto* index = rg.FindField("lidar_index");
  ASSERT_TRUE(truth && feature && index);
  const auto* region = rg.FindField("region");
  ASSERT_TRUE(region);
  std::size_t tp = 0, fp = 0, fn = 0;
  std::map<int, std::pair<std::size_t, std::size_t>> feature_regions;  // points, duct points
  for (std::size_t i = 0; i < rg.size(); ++i) {
    const bool t = truth->values[static_cast<std::size_t>(index->values[i])] == 6;
    const bool f = feature->values[i] > 0;
    tp += t && f;
    fp += !t && f;
    fn += t && !f;
    if (f) {
      auto& c = feature_regions[static_cast<int>(region->values[i])];
      ++c.first;
      c.second += t;
    }
  }
  // No wall region labelled feature: every feature region is mostly duct points.
  for (const auto& [id, c] : feature_regions) {
    EXPECT_GT(2 * c.second, c.first) << "feature region " << id << ": " << c.second << " duct points of " << c.first;
  }
  EXPECT_GE(feature_regions.size(), 2u);  // the roof duct and the rib duct
  const double precision = tp / std::max(1.0, static_cast<double>(tp + fp));
  const double recall = tp / std::max(1.0, static_cast<double>(tp + fn));
  const auto report = ReadJson(dir_->path() / "regiongrow.json")["results"];
  std::cerr << "features: precision " << precision << ", recall " << recall << ", threshold "
            << report["angle_threshold_deg"] << " deg, " << report["regions"] << " regions\n";
  EXPECT_GE(precision, kMinPrecisionRecall);
  EXPECT_GE(recall, kMinPrecisionRecall);
  EXPECT_TRUE(fs::exists(dir_->path() / "regions/entropy.png"));
  EXPECT_TRUE(fs::exists(dir_->path() / "regions/projection.png"));
  const auto surfaces = tk::io::ReadPlyMesh(dir_->path() / "regions/features.ply");
  EXPECT_GT(surfaces.faces.size(), 100u);
}

TEST_F(RoadwayTwin, OrthographicViewsShowTheirWall) {
  // Warp the true region ids with the same homographies: each view must show its own wall.
  const fs::path d = dir_->path();
  const cv::Mat ids = cv::imread((Scene() / "region.png").string(), cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(ids.empty());
  cv::Mat scaled;
  ids.convertTo(scaled, CV_8U, 40.0);  // 1..6 -> 40..240, far apart for the bilinear blend
  cv::imwrite((d / "ids40.png").string(), scaled);
  const auto r = RunTool("orthoview", {"-q", "--image", (d / "ids40.png").string(), "--camera", (Scene() / "camera.yml").string(),
                                       "--segment", (d / "segment/segment.json").string(), "-o", (d / "ortho_ids").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::map<std::string, int> wall = {{"roof", 1}, {"floor", 2}, {"left", 3}, {"right", 4}, {"face", 5}};
  const auto doc = ReadJson(d / "ortho/orthoview.json");
  for (const auto& [name, id] : wall) {
    const cv::Mat view = cv::imread((d / "ortho_ids" / (name + ".png")).string(), cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(view.empty()) << name;
    EXPECT_EQ(view.cols, doc["views"][name]["size_px"][0].get<int>());
    std::size_t good = 0;
    for (int y = 0; y < view.rows; ++y) {
      for (int x = 0; x < view.cols; ++x) {
        const int v = static_cast<int>(std::lround(view.at<std::uint8_t>(y, x) / 40.0));
        good += v == id || v == 6;  // the ducts hang on roof and left rib
      }
    }
    const double share = static_cast<double>(good) / static_cast<double>(view.total());
    std::cerr << name << " view: " << share * 100 << " % own wall\n";
    EXPECT_GE(share, kMinOrthoAgreement) << name;
  }
}

TEST_F(RoadwayTwin, TwinModelHasTheBoxTexturesAndDucts) {
  const auto scene = tk::io::ReadGlb(dir_->path() / "twin/twin.glb");
  ASSERT_GE(scene.meshes.size(), 5u);  // the box; the feature mesh when regiongrow found objects
  EXPECT_EQ(scene.textures_png.size(), 5u);
  const auto corners = ReadJson(Scene() / "corners.json");
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(1e9), hi = -lo;
  for (std::size_t k = 0; k < 5; ++k) {
    EXPECT_EQ(scene.meshes[k].texture, static_cast<int>(k));
    for (const auto& p : scene.meshes[k].positions) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
  }
  EXPECT_NEAR(hi.x() - lo.x(), corners["width_w_m"].get<double>(), kMaxDimensionError * corners["width_w_m"].get<double>());
  EXPECT_NEAR(hi.y() - lo.y(), corners["height_h_m"].get<double>(), kMaxDimensionError * corners["height_h_m"].get<double>());
  EXPECT_NEAR(hi.z() - lo.z(), corners["depth_d_m"].get<double>(), kMaxDimensionError * corners["depth_d_m"].get<double>());
  if (scene.meshes.size() > 5) {
    EXPECT_EQ(scene.meshes[5].name, "features");
    EXPECT_FALSE(scene.meshes[5].colors.empty());
  }
  for (const char* f : {"twin.obj", "twin.mtl", "textures/roof.png", "twin.json"}) EXPECT_TRUE(fs::exists(dir_->path() / "twin" / f)) << f;
  for (const char* f : {"index.html", "three.min.js", "OrbitControls.js", "model.js"}) EXPECT_TRUE(fs::exists(dir_->path() / "view" / f)) << f;
}

}  // namespace

namespace {

std::string Chromium() {
  for (const char* c : {"/usr/bin/chromium", "/usr/bin/chromium-browser"}) {
    if (fs::exists(c)) return c;
  }
  return {};
}

// Runs chromium headless on a page from disk with every host name unresolvable (no network).
int RunChromium(const std::string& chromium, const std::string& args, const fs::path& out, const fs::path& err) {
  const std::string cmd = "'" + chromium + "' --headless=new --no-sandbox --disable-gpu-sandbox --use-angle=swiftshader "
                          "--enable-unsafe-swiftshader --no-first-run --no-default-browser-check --disable-extensions "
                          "--host-resolver-rules='MAP * ~NOTFOUND' --allow-file-access-from-files "
                          "--enable-logging=stderr --v=0 --window-size=800,600 --virtual-time-budget=15000 " +
                          args + " > '" + out.string() + "' 2> '" + err.string() + "'";
  return std::system(cmd.c_str());
}

TEST_F(RoadwayTwin, ViewerRendersTheModelInHeadlessChromium) {
  const std::string chromium = Chromium();
  if (chromium.empty()) GTEST_SKIP() << "chromium is not installed (Debian package chromium; scripts/setup installs it)";
  const fs::path d = dir_->path();
  const std::string url = "file://" + (d / "view/index.html").string();
  // The model's box projected with the page's first preset (three.js PerspectiveCamera.lookAt).
  std::string model_js = tk::testing::ReadBytes(d / "view/model.js");
  model_js = model_js.substr(model_js.find('{'));
  model_js = model_js.substr(0, model_js.rfind('}') + 1);
  const auto model = nlohmann::json::parse(model_js);
  auto vec = [](const nlohmann::json& j) { return Eigen::Vector3d(j[0].get<double>(), j[1].get<double>(), j[2].get<double>()); };
  const auto& preset = model["presets"][0];
  const Eigen::Vector3d eye = vec(preset["eye"]), target = vec(preset["target"]), up = vec(preset["up"]);
  const Eigen::Vector3d fwd = (target - eye).normalized();
  const Eigen::Vector3d right = fwd.cross(up).normalized();
  const Eigen::Vector3d cam_up = right.cross(fwd);
  const double tan_half = std::tan(0.5 * model["fov"].get<double>() * kPi / 180.0);
  const double width = 800, height = 600;
  double x0 = 1e9, y0 = 1e9, x1 = -1e9, y1 = -1e9;
  const Eigen::Vector3d lo = vec(model["bounds"][0]), hi = vec(model["bounds"][1]);
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector3d p((c & 1) ? hi.x() : lo.x(), (c & 2) ? hi.y() : lo.y(), (c & 4) ? hi.z() : lo.z());
    const Eigen::Vector3d q = p - eye;
    ASSERT_GT(q.dot(fwd), 0.0);
    const double nx = q.dot(right) / (q.dot(fwd) * tan_half * width / height);
    const double ny = q.dot(cam_up) / (q.dot(fwd) * tan_half);
    x0 = std::min(x0, (nx + 1) / 2 * width);
    x1 = std::max(x1, (nx + 1) / 2 * width);
    y0 = std::min(y0, (1 - ny) / 2 * height);
    y1 = std::max(y1, (1 - ny) / 2 * height);
  }
  ASSERT_EQ(RunChromium(chromium, "--screenshot='" + (d / "shot.png").string() + "' '" + url + "'", d / "shot.out", d / "shot.err"), 0)
      << tk::testing::ReadBytes(d / "shot.err");
  // No console errors (console.error, window.onerror and uncaught exceptions all log a CONSOLE line).
  const std::string err = tk::testing::ReadBytes(d / "shot.err");
  std::istringstream lines(err);
  for (std::string line; std::getline(lines, line);) {
    if (line.find("CONSOLE") != std::string::npos) {
      EXPECT_EQ(line.find("rror"), std::string::npos) << line;
      EXPECT_EQ(line.find("Uncaught"), std::string::npos) << line;
    }
  }
  const cv::Mat shot = cv::imread((d / "shot.png").string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(shot.empty());
  const cv::Vec3b background(34, 28, 24);  // BGR of the viewer's default #181c22
  ASSERT_EQ(shot.cols, 800);
  x0 = std::clamp(x0, 0.0, width - 1);
  x1 = std::clamp(x1, 0.0, width - 1);
  y0 = std::clamp(y0, 0.0, height - 1);
  y1 = std::clamp(y1, 0.0, height - 1);
  ASSERT_GT(x1 - x0, 50);
  ASSERT_GT(y1 - y0, 50);
  std::size_t inside = 0, drawn = 0, outside_model = 0, outside = 0;
  for (int y = 0; y < shot.rows; ++y) {
    for (int x = 0; x < shot.cols; ++x) {
      const cv::Vec3b p = shot.at<cv::Vec3b>(y, x);
      const bool bg = std::abs(p[0] - background[0]) + std::abs(p[1] - background[1]) + std::abs(p[2] - background[2]) <= 6;
      if (x >= x0 && x <= x1 && y >= y0 && y <= y1) {
        ++inside;
        drawn += !bg;
      } else if (y > 40 && y < shot.rows - 30) {  // away from the buttons and the status line
        ++outside;
        outside_model += !bg;
      }
    }
  }
  const double share = static_cast<double>(drawn) / std::max<std::size_t>(1, inside);
  std::cerr << "viewer: " << share * 100 << " % of the model's box is drawn\n";
  EXPECT_GE(share, 0.3);
  EXPECT_LE(static_cast<double>(outside_model), 0.05 * static_cast<double>(std::max<std::size_t>(1, outside)) + 1);
}

TEST_F(RoadwayTwin, LidarWithNoPointInViewIsAnError) {
  const fs::path d = dir_->path();
  tk::io::PointCloud behind;
  for (int i = 0; i < 200; ++i) behind.positions.emplace_back(-5.0 - 0.01 * i, 0.1 * (i % 7), 0.2);  // behind the rig
  tk::io::WritePly(d / "behind.ply", behind);
  const std::string s = Scene().string();
  const auto r = RunTool("fuse", {"-q", "project", (d / "behind.ply").string(), "--image", s + "/image.png", "--camera",
                                  s + "/camera.yml", "--extrinsics", (d / "extrinsics.json").string(), "-o", (d / "bad_project").string()});
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("behind.ply"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("view"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(d / "bad_project"));
  const auto g = RunTool("fuse", {"-q", "segment", (d / "behind.ply").string(), "--image", s + "/image.png", "--camera",
                                  s + "/camera.yml", "--extrinsics", (d / "extrinsics.json").string(), "--navigation",
                                  s + "/navigation.json", "--rig", s + "/rig.json", "--corners", s + "/corners.json", "-o",
                                  (d / "bad_segment").string()});
  EXPECT_EQ(g.exit_code, 1) << g.err;
  EXPECT_FALSE(fs::exists(d / "bad_segment"));
}

TEST_F(RoadwayTwin, APoseBehindTheFaceIsAnError) {
  const fs::path d = dir_->path();
  auto nav = ReadJson(Scene() / "navigation.json");
  const double face_y = ReadJson(Scene() / "corners.json")["inner"][0]["roadway_m"][1];
  nav["position_m"][1] = face_y + 2.0;
  std::ofstream(d / "nav_behind.json") << nav.dump();
  const std::string s = Scene().string();
  const auto r = RunTool("fuse", {"-q", "segment", s + "/lidar.ply", "--image", s + "/image.png", "--camera", s + "/camera.yml",
                                  "--extrinsics", (d / "extrinsics.json").string(), "--navigation", (d / "nav_behind.json").string(),
                                  "--rig", s + "/rig.json", "--corners", s + "/corners.json", "-o", (d / "bad_pose").string()});
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("behind the face"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(d / "bad_pose"));
}

TEST_F(RoadwayTwin, CalibrationWithTheBoardInTwoViewsIsAnError) {
  const fs::path d = dir_->path();
  fs::create_directories(d / "two_views");
  for (const char* f : {"view_00.png", "view_00.ply", "view_01.png", "view_01.ply"}) fs::copy_file(Scene() / "calib" / f, d / "two_views" / f);
  const auto r = RunTool("fuse", {"-q", "calibrate", (d / "two_views").string(), "--camera", (Scene() / "camera.yml").string(), "-o",
                                  (d / "bad_extrinsics.json").string()});
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("at least 3 views"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(d / "bad_extrinsics.json"));
}

TEST_F(RoadwayTwin, AnImageOfAnotherSizeIsAnError) {
  const fs::path d = dir_->path();
  const cv::Mat image = cv::imread((Scene() / "image.png").string());
  cv::Mat half;
  cv::resize(image, half, cv::Size(image.cols / 2, image.rows / 2));
  cv::imwrite((d / "half.png").string(), half);
  const std::string s = Scene().string();
  const auto p = RunTool("fuse", {"-q", "project", s + "/lidar.ply", "--image", (d / "half.png").string(), "--camera", s + "/camera.yml",
                                  "--extrinsics", (d / "extrinsics.json").string(), "-o", (d / "bad_size").string()});
  EXPECT_EQ(p.exit_code, 1) << p.err;
  EXPECT_NE(p.err.find("half.png"), std::string::npos) << p.err;
  EXPECT_FALSE(fs::exists(d / "bad_size"));
  const auto o = RunTool("orthoview", {"-q", "--image", (d / "half.png").string(), "--camera", s + "/camera.yml", "--segment",
                                       (d / "segment/segment.json").string(), "-o", (d / "bad_ortho").string()});
  EXPECT_EQ(o.exit_code, 1) << o.err;
  EXPECT_FALSE(fs::exists(d / "bad_ortho"));
}

}  // namespace
