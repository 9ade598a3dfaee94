// The photogrammetry chain on rendered photographs: synth face -> match -> sfm, with the markers
// of the ideal detector (marker_observations.csv) for the scale bar and the control points. The
// issue's bars (#5): every image registered; after a similarity alignment to the true cameras,
// camera centres within 0.5 % of the scene extent and rotations within 0.2 deg; mean reprojection
// error below 1 px; the scale bar gives the scale within 0.5 %; control points give the tunnel
// frame within the same bars without any alignment. SfmOnPrintedTargets: the same bars with the
// markers detected from the pixels (printed ArUco targets, `sfm --detect-markers`), with the
// calibrated camera and with intrinsics refined from a guess (straight views: flagged as poorly
// determined; convergent views: the bars).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "colmap_interop.hpp"
#include "tk/geometry/rigid3.hpp"
#include "tk/io/colmap_model.hpp"
#include "tk/testing/json.hpp"
#include "tk/testing/run_tool.hpp"
#include "tk/testing/temp_dir.hpp"

namespace {

using tk::testing::RunTool;

// The acceptance bars.
constexpr double kMaxCenterErrorOfExtent = 0.005;
constexpr double kMaxRotationErrorDeg = 0.2;
constexpr double kMaxMeanReprojPx = 1.0;
constexpr double kMaxScaleError = 0.005;
// The centroid detector works on 8-bit noisy pixels: a few tenths of a pixel from the truth.
constexpr double kMaxDetectionErrorPx = 0.5;

using tk::testing::ReadJson;

// The rows of a CSV after its header line (returned in `header`), split at commas.
std::vector<std::vector<std::string>> ReadCsvRows(const std::filesystem::path& path,
                                                  std::string* header) {
  std::ifstream in(path);
  std::getline(in, *header);
  std::vector<std::vector<std::string>> rows;
  std::string line, field;
  while (std::getline(in, line)) {
    std::stringstream s(line);
    rows.emplace_back();
    while (std::getline(s, field, ',')) rows.back().push_back(field);
  }
  return rows;
}

std::map<std::string, Eigen::Vector3d> ReadControlPoints(const std::filesystem::path& path) {
  std::string header;
  std::map<std::string, Eigen::Vector3d> out;
  for (const auto& row : ReadCsvRows(path, &header)) {
    out[row.at(0)] = Eigen::Vector3d(std::stod(row.at(1)), std::stod(row.at(2)), std::stod(row.at(3)));
  }
  EXPECT_EQ(header, "id,x,y,z");
  return out;
}

// (image, id) -> pixel.
std::map<std::pair<std::string, std::string>, Eigen::Vector2d> ReadObservations(
    const std::filesystem::path& path) {
  std::string header;
  std::map<std::pair<std::string, std::string>, Eigen::Vector2d> out;
  for (const auto& row : ReadCsvRows(path, &header)) {
    out[{row.at(0), row.at(1)}] = Eigen::Vector2d(std::stod(row.at(2)), std::stod(row.at(3)));
  }
  EXPECT_EQ(header, "image,id,x,y");
  return out;
}

struct PoseErrors {
  std::size_t matched = 0;
  double max_center_error_m = 0.0;
  double max_rotation_deg = 0.0;
  double scale = 1.0;  // of truth_from_model
};

// The similarity truth_from_model that aligns the cameras: its rotation the chordal mean of the
// per-camera rotation offsets (so a common tilt of the block is not traded against the centres),
// its scale and translation the least-squares fit of the centres given that rotation.
tk::geometry::Sim3d AlignCameras(const std::vector<Eigen::Vector3d>& centers_in_model,
                                 const std::vector<Eigen::Vector3d>& centers_in_truth,
                                 const std::vector<Eigen::Matrix3d>& R_model,
                                 const std::vector<Eigen::Matrix3d>& R_truth) {
  // cam_from_truth = cam_from_model * model_from_truth: R_truth[i] ~ R_model[i] * R^T.
  Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < R_model.size(); ++i) sum += R_truth[i].transpose() * R_model[i];
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(sum, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d R = svd.matrixU() * svd.matrixV().transpose();
  if (R.determinant() < 0) {
    Eigen::Matrix3d flip = Eigen::Matrix3d::Identity();
    flip(2, 2) = -1;
    R = svd.matrixU() * flip * svd.matrixV().transpose();
  }
  Eigen::Vector3d mean_model = Eigen::Vector3d::Zero(), mean_truth = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < centers_in_model.size(); ++i) {
    mean_model += centers_in_model[i];
    mean_truth += centers_in_truth[i];
  }
  mean_model /= static_cast<double>(centers_in_model.size());
  mean_truth /= static_cast<double>(centers_in_truth.size());
  double num = 0.0, den = 0.0;
  for (std::size_t i = 0; i < centers_in_model.size(); ++i) {
    const Eigen::Vector3d a = R * (centers_in_model[i] - mean_model);
    num += a.dot(centers_in_truth[i] - mean_truth);
    den += a.squaredNorm();
  }
  tk::geometry::Sim3d out;
  out.scale = num / den;
  out.rotation = Eigen::Quaterniond(R);
  out.translation = mean_truth - out.scale * (R * mean_model);
  return out;
}

// Compares the model's cameras with the truth, after a similarity alignment (`align`) or as
// they are.
PoseErrors Compare(const tk::io::ColmapModel& truth, const tk::io::ColmapModel& model, bool align) {
  std::map<std::string, tk::geometry::Rigid3d> true_pose;
  for (const auto& [id, image] : truth.images) true_pose[image.name] = image.cam_from_world;
  std::vector<Eigen::Vector3d> in_model, in_truth;
  std::vector<Eigen::Matrix3d> R_model, R_truth;
  std::vector<std::pair<tk::geometry::Rigid3d, tk::geometry::Rigid3d>> poses;
  for (const auto& [id, image] : model.images) {
    const auto it = true_pose.find(image.name);
    if (it == true_pose.end()) continue;
    in_model.push_back(tk::geometry::CameraCenterInWorld(image.cam_from_world));
    in_truth.push_back(tk::geometry::CameraCenterInWorld(it->second));
    R_model.push_back(image.cam_from_world.rotation.toRotationMatrix());
    R_truth.push_back(it->second.rotation.toRotationMatrix());
    poses.emplace_back(image.cam_from_world, it->second);
  }
  PoseErrors e;
  e.matched = poses.size();
  tk::geometry::Sim3d truth_from_model;
  if (align) truth_from_model = AlignCameras(in_model, in_truth, R_model, R_truth);
  e.scale = truth_from_model.scale;
  for (std::size_t j = 0; j < poses.size(); ++j) {
    e.max_center_error_m =
        std::max(e.max_center_error_m, (truth_from_model * in_model[j] - in_truth[j]).norm());
    const auto aligned = truth_from_model.TransformPose(poses[j].first);
    e.max_rotation_deg = std::max(
        e.max_rotation_deg, aligned.rotation.angularDistance(poses[j].second.rotation) * 180 / M_PI);
  }
  return e;
}

// Bounding-box diagonal of the true camera centres and the design face's corners.
double SceneExtent(const nlohmann::json& scene, const tk::io::ColmapModel& truth) {
  const auto vec = [](const nlohmann::json& v) {
    return Eigen::Vector3d(v[0].get<double>(), v[1].get<double>(), v[2].get<double>());
  };
  const Eigen::Vector3d r = vec(scene["frame"]["right_r"]), u = vec(scene["frame"]["up_u"]);
  const double w = scene["parameters"]["scene"]["width_m"], h = scene["parameters"]["scene"]["height_m"];
  Eigen::AlignedBox3d box;
  for (double a : {-0.5 * w, 0.5 * w}) {
    for (double z : {0.0, h}) box.extend(a * r + z * u);
  }
  for (const auto& [id, image] : truth.images) {
    box.extend(tk::geometry::CameraCenterInWorld(image.cam_from_world));
  }
  return box.diagonal().norm();
}

struct Chain {
  tk::testing::TempDir dir;
  std::filesystem::path face, db;
  tk::io::ColmapModel truth;
  nlohmann::json scene;
  double extent_m = 0.0;
};

// synth face with `synth_args`, then match (with the true camera and `match_args`).
void SynthAndMatch(const std::vector<std::string>& synth_args,
                   const std::vector<std::string>& match_args, Chain* chain) {
  chain->face = chain->dir / "face";
  chain->db = chain->dir / "matches.db";
  std::vector<std::string> args = {"face", "-o", chain->face.string(), "-q"};
  args.insert(args.end(), synth_args.begin(), synth_args.end());
  auto r = RunTool("synth", args);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::vector<std::string> match = {(chain->face / "images").string(), "-o", chain->db.string(),
                                    "--camera", (chain->face / "camera.yml").string(), "-q"};
  match.insert(match.end(), match_args.begin(), match_args.end());
  r = RunTool("match", match);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  chain->truth = tk::io::ReadColmapModel(chain->face / "sparse");
  chain->scene = ReadJson(chain->face / "scene.json");
  chain->extent_m = SceneExtent(chain->scene, chain->truth);
}

// Every marker observation lies inside its image and the detections are near it.
void CheckMarkerFiles(const Chain& chain) {
  const auto observed = ReadObservations(chain.face / "marker_observations.csv");
  const auto detected = ReadObservations(chain.face / "marker_detections.csv");
  const int width = chain.scene["camera"]["width"], height = chain.scene["camera"]["height"];
  EXPECT_GT(observed.size(), chain.truth.images.size());  // most images see several targets
  EXPECT_EQ(chain.scene["markers"]["observations"].get<std::size_t>(), observed.size());
  for (const auto& [key, px] : observed) {
    EXPECT_TRUE(px.x() >= 0 && px.y() >= 0 && px.x() < width && px.y() < height) << key.first;
  }
  double worst = 0.0;
  for (const auto& [key, px] : detected) {
    const auto it = observed.find(key);
    ASSERT_NE(it, observed.end()) << key.first << " " << key.second;
    worst = std::max(worst, (px - it->second).norm());
  }
  EXPECT_LT(worst, kMaxDetectionErrorPx);
  std::printf("markers: %zu true observations, %zu detections, worst detection %.3f px\n",
              observed.size(), detected.size(), worst);
}

nlohmann::json RunSfm(const Chain& chain, const std::string& name,
                      const std::vector<std::string>& extra) {
  std::vector<std::string> args = {chain.db.string(),
                                   "--camera",
                                   (chain.face / "camera.yml").string(),
                                   "-o",
                                   (chain.dir / name).string(),
                                   "--detections",
                                   (chain.face / "marker_observations.csv").string(),
                                   "--report",
                                   (chain.dir / (name + ".json")).string(),
                                   "--threads",
                                   "2",
                                   "-q"};
  args.insert(args.end(), extra.begin(), extra.end());
  const auto r = RunTool("sfm", args);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  if (r.exit_code != 0) return {};
  return ReadJson(chain.dir / (name + ".json"))["results"];
}

std::string ScaleBarArgument(const Chain& chain) {
  const auto cps = ReadControlPoints(chain.face / "control_points.csv");
  EXPECT_GE(cps.size(), 3u);
  char bar[64];
  std::snprintf(bar, sizeof bar, "1,2,%.6f", (cps.at("1") - cps.at("2")).norm());
  return bar;
}

// Every image registered, reprojection error, and the cameras against the truth after a
// similarity alignment.
PoseErrors CheckAligned(const Chain& chain, const nlohmann::json& res, const std::string& name) {
  const std::size_t images = chain.truth.images.size();
  EXPECT_EQ(res["images_registered"].get<std::size_t>(), images);
  EXPECT_LT(res["mean_reprojection_error_px"].get<double>(), kMaxMeanReprojPx);
  const PoseErrors e = Compare(chain.truth, tk::io::ReadColmapModel(chain.dir / name), true);
  EXPECT_EQ(e.matched, images);
  EXPECT_LT(e.max_center_error_m / chain.extent_m, kMaxCenterErrorOfExtent);
  EXPECT_LT(e.max_rotation_deg, kMaxRotationErrorDeg);
  EXPECT_NEAR(e.scale, 1.0, kMaxScaleError);  // the model is in metres
  return e;
}

// The model in the tunnel frame: the cameras against the truth as they are.
PoseErrors CheckTunnelFrame(const Chain& chain, const nlohmann::json& res, const std::string& name) {
  EXPECT_EQ(res["frame"], "control_points");
  const PoseErrors f = Compare(chain.truth, tk::io::ReadColmapModel(chain.dir / name), false);
  EXPECT_EQ(f.matched, chain.truth.images.size());
  EXPECT_LT(f.max_center_error_m / chain.extent_m, kMaxCenterErrorOfExtent);
  EXPECT_LT(f.max_rotation_deg, kMaxRotationErrorDeg);
  return f;
}

TEST(SfmOnSynthFace, DefaultCapture) {
  Chain chain;
  SynthAndMatch({}, {}, &chain);
  if (HasFatalFailure()) return;
  ASSERT_EQ(chain.truth.images.size(), 12u);
  CheckMarkerFiles(chain);

  // Scale bar: metres, arbitrary orientation.
  const auto res = RunSfm(chain, "scaled", {"--scale-bar", ScaleBarArgument(chain)});
  ASSERT_FALSE(res.is_null());
  EXPECT_EQ(res["frame"], "scale_bar");
  const PoseErrors e = CheckAligned(chain, res, "scaled");

  // Control points: the tunnel frame, compared without any alignment.
  const auto res_cp = RunSfm(chain, "framed",
                             {"--control-points", (chain.face / "control_points.csv").string()});
  ASSERT_FALSE(res_cp.is_null());
  EXPECT_EQ(res_cp["images_registered"].get<std::size_t>(), chain.truth.images.size());
  const PoseErrors f = CheckTunnelFrame(chain, res_cp, "framed");
  // Interop: colmap reads the model folder and counts what the report says.
  if (!tk::testing::FindColmap().empty()) {
    tk::testing::ExpectModelAnalyzerAgrees(chain.dir / "scaled", res, chain.dir / "analyzer.log");
  } else {
    std::printf("note: colmap is not installed (scripts/setup installs it): the model_analyzer "
                "interop check of this test is skipped\n");
  }
  std::printf(
      "default capture: %zu images, %d points, extent %.2f m; scale bar: centres %.4f %% of "
      "extent, rotation %.4f deg, reproj %.3f px, scale %+.4f %%; control points (no alignment): "
      "centres %.4f %%, rotation %.4f deg, control rms %.4f m\n",
      chain.truth.images.size(), res["points3D"].get<int>(), chain.extent_m,
      100 * e.max_center_error_m / chain.extent_m, e.max_rotation_deg,
      res["mean_reprojection_error_px"].get<double>(), 100 * (e.scale - 1.0),
      100 * f.max_center_error_m / chain.extent_m, f.max_rotation_deg,
      res_cp["control_points_rms_m"].get<double>());
}

TEST(SfmOnSynthFace, SixtyImageCapture) {
  Chain chain;
  // 5 stations 1 m apart x 4 x 3 images at 480 px; each image matched with the next 13 in name
  // order (its station and the same position at the next station), to keep the test fast.
  SynthAndMatch({"--stations", "5", "--cols", "4", "--rows", "3", "--station-spacing-m", "1.0",
                 "--width-px", "480"},
                {"--sequential", "13"}, &chain);
  if (HasFatalFailure()) return;
  ASSERT_EQ(chain.truth.images.size(), 60u);
  CheckMarkerFiles(chain);

  // One run (for time): control points give the tunnel frame, the scale bar is measured in it.
  const auto res = RunSfm(chain, "framed",
                          {"--control-points", (chain.face / "control_points.csv").string(),
                           "--scale-bar", ScaleBarArgument(chain)});
  ASSERT_FALSE(res.is_null());
  const PoseErrors e = CheckAligned(chain, res, "framed");
  const PoseErrors f = CheckTunnelFrame(chain, res, "framed");
  ASSERT_EQ(res["scale_bars"].size(), 1u);
  const double bar_error = res["scale_bars"][0]["relative_error"].get<double>();
  EXPECT_LT(std::abs(bar_error), kMaxScaleError);
  std::printf(
      "60 images: %d points, extent %.2f m, reproj %.3f px; aligned: centres %.4f %% of extent, "
      "rotation %.4f deg, scale %+.4f %%; tunnel frame (no alignment): centres %.4f %%, rotation "
      "%.4f deg, control rms %.4f m, scale bar %+.4f %%\n",
      res["points3D"].get<int>(), chain.extent_m, res["mean_reprojection_error_px"].get<double>(),
      100 * e.max_center_error_m / chain.extent_m, e.max_rotation_deg, 100 * (e.scale - 1.0),
      100 * f.max_center_error_m / chain.extent_m, f.max_rotation_deg,
      res["control_points_rms_m"].get<double>(), 100 * bar_error);
}

// ---- Printed ArUco targets, detected from the pixels by `sfm --detect-markers`.

// The detector's bar (tests/photo/marker_detect_test.cpp): median centre error 0.2 px.
constexpr double kMaxMedianDetectionErrorPx = 0.2;

// One synth face with printed DICT_4X4_50 targets (default capture), matched twice: with the
// calibrated camera, and without it (match's focal-length guess, as a user without a calibration
// has).
class SfmOnPrintedTargets : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { MakeChain({}); }
  // The printed-target face with `capture_args` added, matched with and without the camera.
  static void MakeChain(const std::vector<std::string>& capture_args) {
    chain_ = new Chain;
    std::vector<std::string> args = {"--marker-style", "aruco", "--marker-dictionary",
                                     "DICT_4X4_50"};
    args.insert(args.end(), capture_args.begin(), capture_args.end());
    SynthAndMatch(args, {}, chain_);
    if (::testing::Test::HasFatalFailure()) return;
    const auto r = RunTool("match", {(chain_->face / "images").string(), "-o",
                                     (chain_->dir / "guess.db").string(), "-q"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  static void TearDownTestSuite() {
    delete chain_;
    chain_ = nullptr;
  }
  void SetUp() override {
    if (!std::filesystem::exists(chain_->dir / "guess.db")) GTEST_SKIP() << "synth or match failed";
  }

  // sfm --detect-markers on `db` with the control points and a scale bar (measured in the
  // control-point frame); `extra` adds the intrinsics options.
  // Returns the report's "results"; `warnings` (if given) receives the report's warnings.
  static nlohmann::json RunDetected(const std::string& db, const std::string& name,
                                    const std::vector<std::string>& extra,
                                    std::vector<std::string>* warnings = nullptr) {
    std::vector<std::string> args = {(chain_->dir / db).string(),
                                      "-o",
                                      (chain_->dir / name).string(),
                                      "--image-path",
                                      (chain_->face / "images").string(),
                                      "--detect-markers",
                                      "DICT_4X4_50",
                                      "--control-points",
                                      (chain_->face / "control_points.csv").string(),
                                      "--scale-bar",
                                      ScaleBarArgument(*chain_),
                                      "--report",
                                      (chain_->dir / (name + ".json")).string(),
                                      "--threads",
                                      "2",
                                      "-q"};
    args.insert(args.end(), extra.begin(), extra.end());
    const auto r = RunTool("sfm", args);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    if (r.exit_code != 0) return {};
    const auto report = ReadJson(chain_->dir / (name + ".json"));
    if (warnings) *warnings = report["warnings"].get<std::vector<std::string>>();
    return report["results"];
  }

  // The refined focal length against the truth, and what sfm reports of its precision; whether
  // sfm warned that it is poorly determined.
  struct FocalCheck {
    double error_px = 0.0, std_px = 0.0, std_relative = 0.0;
    bool warned = false;
  };
  static FocalCheck CheckFocal(const std::string& name, const nlohmann::json& res,
                               const std::vector<std::string>& warnings) {
    FocalCheck out;
    const auto& camera = res["cameras"].at(0);
    EXPECT_TRUE(camera.contains("focal_std_px")) << camera.dump();
    if (!camera.contains("focal_std_px") || camera["focal_std_px"].is_null()) return out;
    out.error_px = camera["params"][0].get<double>() -
                   chain_->scene["camera"]["params"][0].get<double>();
    out.std_px = camera["focal_std_px"].get<double>();
    out.std_relative = camera["focal_std_relative"].get<double>();
    for (const auto& w : warnings) out.warned |= w.find("poorly determined") != std::string::npos;
    // A first-order figure that means something: the true error within 3 of its sigmas.
    EXPECT_LT(std::abs(out.error_px), 3.0 * out.std_px);
    std::printf("%s: focal error %+.2f px, reported std %.2f px (%.3f %%), %s\n", name.c_str(),
                out.error_px, out.std_px, 100 * out.std_relative,
                out.warned ? "warned" : "no warning");
    return out;
  }

  // The detections sfm wrote beside the model against the ideal observations: every one a true
  // target of that image, the median centre error within the detector's bar; the report counts
  // them.
  static void CheckDetections(const std::string& name, const nlohmann::json& res) {
    const auto observed = ReadObservations(chain_->face / "marker_observations.csv");
    const auto detected = ReadObservations(chain_->dir / name / "marker_detections.csv");
    ASSERT_FALSE(detected.empty());
    std::vector<double> errors;
    for (const auto& [key, px] : detected) {
      const auto it = observed.find(key);
      ASSERT_NE(it, observed.end()) << "no such target in the image: " << key.first << " "
                                    << key.second;
      errors.push_back((px - it->second).norm());
    }
    std::sort(errors.begin(), errors.end());
    const double median = errors[errors.size() / 2];
    EXPECT_LT(median, kMaxMedianDetectionErrorPx);
    EXPECT_EQ(res["marker_detections"]["detections"].get<std::size_t>(), detected.size());
    EXPECT_EQ(res["marker_detections"]["images_searched"].get<std::size_t>(),
              chain_->truth.images.size());
    std::printf("%s: %zu of %zu true observations detected, centre error median %.3f px, max "
                "%.3f px\n",
                name.c_str(), detected.size(), observed.size(), median, errors.back());
  }

  // The chain's bars on a run: aligned and tunnel-frame cameras, the scale bar.
  static void CheckRun(const std::string& name, const nlohmann::json& res) {
    const PoseErrors e = CheckAligned(*chain_, res, name);
    const PoseErrors f = CheckTunnelFrame(*chain_, res, name);
    ASSERT_EQ(res["scale_bars"].size(), 1u);
    const double bar_error = res["scale_bars"][0]["relative_error"].get<double>();
    EXPECT_LT(std::abs(bar_error), kMaxScaleError);
    std::printf(
        "%s: %d points, reproj %.3f px; aligned: centres %.4f %% of extent, rotation %.4f deg, "
        "scale %+.4f %%; tunnel frame: centres %.4f %%, rotation %.4f deg, control rms %.4f m, "
        "scale bar %+.4f %%; camera %s\n",
        name.c_str(), res["points3D"].get<int>(), res["mean_reprojection_error_px"].get<double>(),
        100 * e.max_center_error_m / chain_->extent_m, e.max_rotation_deg, 100 * (e.scale - 1.0),
        100 * f.max_center_error_m / chain_->extent_m, f.max_rotation_deg,
        res["control_points_rms_m"].get<double>(), 100 * bar_error, res["cameras"].dump().c_str());
  }

  static Chain* chain_;
};

Chain* SfmOnPrintedTargets::chain_ = nullptr;

TEST_F(SfmOnPrintedTargets, CalibratedCamera) {
  const auto res = RunDetected("matches.db", "calibrated",
                               {"--camera", (chain_->face / "camera.yml").string()});
  ASSERT_FALSE(res.is_null());
  CheckDetections("calibrated", res);
  CheckRun("calibrated", res);
  // Intrinsics held: nothing is estimated, no precision is reported.
  EXPECT_FALSE(res["cameras"].at(0).contains("focal_std_px"));
}

// sfm's threshold on the refined focal length's relative standard deviation (kMaxFocalStdRelative in
// tk/sfm/incremental_mapper.hpp; the tool's output is what this test reads).
constexpr double kFocalStdWarning = 0.002;

// Every view looks along the axis at a near-planar face: without a calibration the focal length
// trades against the camera distance. sfm must say so: the warning, and a reported std that
// covers the true error. Measured: as RADIAL (kept) focal +1.63 px from the true 627.9, std
// 3.42 px (0.54 %); as SIMPLE_RADIAL before the RADIAL trial, 632.6 px (+0.73 %), std 2.5 px
// (0.39 %), aligned scale -0.65 % and tunnel-frame centres 0.58 % of extent (bars 0.5 %).
TEST_F(SfmOnPrintedTargets, GuessedFocalOfStraightViewsIsFlagged) {
  std::vector<std::string> warnings;
  const auto res = RunDetected("guess.db", "guessed", {"--refine-intrinsics", "1"}, &warnings);
  ASSERT_FALSE(res.is_null());
  const FocalCheck f = CheckFocal("straight views", res, warnings);
  EXPECT_GT(f.std_relative, kFocalStdWarning);
  EXPECT_TRUE(f.warned);
  const std::string all = nlohmann::json(warnings).dump();
  EXPECT_NE(all.find("--camera"), std::string::npos) << all;
  EXPECT_NE(all.find("convergent"), std::string::npos) << all;
  // The focal length is poorly determined, so the fuller camera is not even tried.
  EXPECT_EQ(res["full_camera_model"]["1"].get<std::string>().rfind("not tried", 0), 0u)
      << res["full_camera_model"];
  // The renderer's lens has k2 = 0.02: the database's SIMPLE_RADIAL camera is kept as RADIAL.
  EXPECT_EQ(res["radial_camera_model"]["1"].get<std::string>().rfind("kept", 0), 0u)
      << res["radial_camera_model"];
  EXPECT_EQ(res["cameras"][0]["model"], "RADIAL");
}

// The same face shot as a user without a calibration is told to (docs/sfm.md): every image
// turned 15 deg toward the middle of the face, the default targets.
class SfmOnConvergentPrintedTargets : public SfmOnPrintedTargets {
 protected:
  static void SetUpTestSuite() { MakeChain({"--convergent-deg", "15"}); }
};

// Focal length well determined, no warning, and the self-calibration bars met: aligned cameras
// (centres, rotation, scale) and the tunnel-frame centres and scale bar. Measured: 32 of 47
// true observations detected, median 0.180 px; focal +0.23 px from the true 627.9, std 0.29 px
// (0.047 %, of the OPENCV camera that sfm keeps); aligned centres 0.048 %, rotation 0.036 deg,
// scale -0.06 %; tunnel-frame centres 0.056 %, scale bar +0.01 % (with the SIMPLE_RADIAL guess
// alone: focal -0.17 px, aligned 0.045 % / 0.086 deg, tunnel-frame centres 0.12 %).
TEST_F(SfmOnConvergentPrintedTargets, IntrinsicsRefinedFromAGuess) {
  std::vector<std::string> warnings;
  const auto res = RunDetected("guess.db", "guessed", {"--refine-intrinsics", "1"}, &warnings);
  ASSERT_FALSE(res.is_null());
  CheckDetections("guessed", res);
  const FocalCheck f = CheckFocal("convergent views", res, warnings);
  EXPECT_LT(f.std_relative, kFocalStdWarning);
  EXPECT_FALSE(f.warned);
  const PoseErrors e = CheckAligned(*chain_, res, "guessed");
  EXPECT_EQ(res["frame"], "control_points");
  const PoseErrors t = Compare(chain_->truth, tk::io::ReadColmapModel(chain_->dir / "guessed"), false);
  EXPECT_LT(t.max_center_error_m / chain_->extent_m, kMaxCenterErrorOfExtent);
  ASSERT_EQ(res["scale_bars"].size(), 1u);
  EXPECT_LT(std::abs(res["scale_bars"][0]["relative_error"].get<double>()), kMaxScaleError);
  std::printf("convergent, guessed: aligned centres %.4f %%, rotation %.4f deg, scale %+.4f %%; "
              "tunnel frame centres %.4f %%, rotation %.4f deg\n",
              100 * e.max_center_error_m / chain_->extent_m, e.max_rotation_deg,
              100 * (e.scale - 1.0), 100 * t.max_center_error_m / chain_->extent_m,
              t.max_rotation_deg);
}

// Every bar, the tunnel-frame rotation included. The guess holds the principal point at the
// image centre, 1.9 px from the true one, which turns every camera by ~0.17 deg: with the guessed
// SIMPLE_RADIAL camera alone the tunnel-frame rotation was 0.251 deg (bar 0.2), 0.216 with its
// principal point refined, 0.213 as OPENCV with the principal point held. sfm then tries the
// camera as OPENCV with the principal point refined, and keeps it since its focal length is
// well determined here. Measured: kept, focal 628.10 px (true 627.87), principal point
// (401.45, 264.70) +-0.6 px (true 401.68, 265.59), tunnel-frame rotation 0.079 deg, centres
// 0.056 %, aligned rotation 0.036 deg.
TEST_F(SfmOnConvergentPrintedTargets, EveryBarIntrinsicsRefinedFromAGuess) {
  const auto res = RunDetected("guess.db", "guessed_all", {"--refine-intrinsics", "1"});
  ASSERT_FALSE(res.is_null());
  CheckRun("guessed_all", res);
  EXPECT_EQ(res["full_camera_model"]["1"], "kept");
  EXPECT_EQ(res["cameras"][0]["model"], "OPENCV");
}

TEST_F(SfmOnPrintedTargets, UndetectedMarkerIsNamed) {
  // A scale bar to a target the face does not have: the existing error, naming the source.
  const auto r = RunTool(
      "sfm", {(chain_->dir / "matches.db").string(), "-o", (chain_->dir / "bad").string(),
              "--camera", (chain_->face / "camera.yml").string(), "--image-path",
              (chain_->face / "images").string(), "--detect-markers", "DICT_4X4_50",
              "--scale-bar", "1,7,1.0", "--threads", "2", "-q"});
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("marker '7' has no detection in --detect-markers DICT_4X4_50"),
            std::string::npos)
      << r.err;
}

}  // namespace
