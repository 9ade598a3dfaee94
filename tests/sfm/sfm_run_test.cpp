// The whole sfm step on synthetic correspondence scenes with the tunnel capture geometry: every
// image registered, poses against the truth after a similarity alignment, reprojection error,
// scale from a scale bar, the tunnel frame from control points, and the explicit failures.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>
#include <map>
#include <set>
#include <string>

#include "synthetic_scene.hpp"
#include "tk/core/error.hpp"
#include "tk/core/progress.hpp"
#include "tk/io/colmap_database.hpp"
#include "tk/sfm/sfm_run.hpp"
#include "tk/testing/temp_dir.hpp"

namespace {

// The acceptance bars.
constexpr double kMaxCenterErrorOfExtent = 0.005;  // camera centres within 0.5 % of the extent
constexpr double kMaxRotationErrorDeg = 0.2;
constexpr double kMaxMeanReprojPx = 1.0;
constexpr double kMaxScaleError = 0.005;

struct PoseErrors {
  double max_center_error = 0.0;  // in truth units
  double max_rotation_deg = 0.0;
  double scale = 1.0;             // of the alignment truth_from_model
};

PoseErrors Compare(const tk::testing::SyntheticScene& truth, const tk::sfm::SfmRun& run) {
  std::vector<Eigen::Vector3d> model, world;
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  for (std::size_t i = 0; i < run.reconstruction.images.size(); ++i) {
    const auto& image = run.reconstruction.images[i];
    if (!image.registered) continue;
    const std::size_t t = static_cast<std::size_t>(
        std::find(truth.names.begin(), truth.names.end(), image.name) - truth.names.begin());
    model.push_back(tk::geometry::CameraCenterInWorld(image.cam_from_world));
    world.push_back(tk::geometry::CameraCenterInWorld(truth.cams_from_world[t]));
    pairs.emplace_back(i, t);
  }
  const auto truth_from_model = tk::geometry::EstimateSim3d(model, world, true);
  PoseErrors e;
  e.scale = truth_from_model.scale;
  for (std::size_t j = 0; j < pairs.size(); ++j) {
    e.max_center_error = std::max(e.max_center_error, (truth_from_model * model[j] - world[j]).norm());
    const auto aligned = truth_from_model.TransformPose(run.reconstruction.images[pairs[j].first].cam_from_world);
    e.max_rotation_deg = std::max(
        e.max_rotation_deg,
        aligned.rotation.angularDistance(truth.cams_from_world[pairs[j].second].rotation) * 180 / M_PI);
  }
  return e;
}

tk::sfm::SfmOptions Options(const std::filesystem::path& db) {
  tk::sfm::SfmOptions options;
  options.database = db;
  options.mapper.ba.threads = 2;
  return options;
}

TEST(RunSfm, DefaultCaptureRegistersEveryImageAccurately) {
  tk::testing::TempDir dir;
  tk::testing::SyntheticSceneOptions scene_options;  // 3 stations x 5 images
  const auto truth = tk::testing::WriteSyntheticScene(scene_options, dir / "db.db",
                                                      dir / "markers.csv", dir / "control.csv");
  auto options = Options(dir / "db.db");
  options.detections_csv = dir / "markers.csv";
  // Two bars (one alone would fit its own length exactly): each must agree with the scale they
  // give together, and a marker distance that is not a bar (1-4, held out) checks the scale.
  const auto length = [&](const char* a, const char* b) {
    return (truth.markers.at(a) - truth.markers.at(b)).norm();
  };
  options.scale_bars.push_back({"1", "2", length("1", "2")});
  options.scale_bars.push_back({"3", "5", length("3", "5")});
  const auto run = tk::sfm::RunSfm(options, tk::core::NullProgress());
  EXPECT_EQ(run.reconstruction.NumRegistered(), truth.names.size());
  EXPECT_TRUE(run.mapper.unregistered_images.empty());
  const auto e = Compare(truth, run);
  EXPECT_LT(e.max_center_error / truth.extent_m, kMaxCenterErrorOfExtent);
  EXPECT_LT(e.max_rotation_deg, kMaxRotationErrorDeg);
  EXPECT_LT(run.MeanReprojectionErrorPx(), kMaxMeanReprojPx);
  EXPECT_NEAR(e.scale, 1.0, kMaxScaleError);  // the scale bar put the model in metres
  EXPECT_EQ(run.frame, "scale_bar");
  ASSERT_EQ(run.scale_bars.size(), 2u);
  for (const auto& bar : run.scale_bars) EXPECT_LT(std::abs(bar.relative_error), kMaxScaleError);
  const auto marker = [&](const std::string& id) {
    for (const auto& m : run.markers) {
      if (m.id == id && m.triangulated) return m.point;
    }
    ADD_FAILURE() << "marker " << id << " not triangulated";
    return Eigen::Vector3d(Eigen::Vector3d::Zero());
  };
  const double held_out = ((marker("1") - marker("4")).norm() - length("1", "4")) / length("1", "4");
  EXPECT_LT(std::abs(held_out), kMaxScaleError);
  std::printf("scale bars: %.2e, %.2e; held-out distance 1-4: %.2e\n", run.scale_bars[0].relative_error,
              run.scale_bars[1].relative_error, held_out);
  // 3000 face points, of which ~60 % fall into two or more of the 15 views.
  EXPECT_GT(run.reconstruction.NumPoints(), 1200u);
  EXPECT_GT(run.MeanTrackLength(), 3.0);
  const auto json = tk::sfm::SfmResultsJson(run);
  EXPECT_EQ(json["images_registered"], truth.names.size());
  EXPECT_EQ(json["units"], "m");
  RecordProperty("center_error_of_extent", std::to_string(e.max_center_error / truth.extent_m));
  RecordProperty("rotation_error_deg", std::to_string(e.max_rotation_deg));
  RecordProperty("scale_error", std::to_string(e.scale - 1.0));
  std::printf("default capture: centre %.5f of extent, rotation %.4f deg, reproj %.3f px, scale %.5f\n",
              e.max_center_error / truth.extent_m, e.max_rotation_deg,
              run.MeanReprojectionErrorPx(), e.scale - 1.0);
}

// Tracks that only two images share are triangulated between the initial pair only (COLMAP's
// tri_ignore_two_view_tracks); `ignore_two_view_tracks = false` triangulates them everywhere.
// Tracks of two images are triangulated only between the initial pair, to start the model, and
// those points are dropped at the end unless a third image saw them.
TEST(RunSfm, TwoViewTracksOnlyStartTheModel) {
  tk::testing::TempDir dir;
  tk::testing::WriteSyntheticScene(tk::testing::SyntheticSceneOptions{}, dir / "db.db", dir / "markers.csv",
                                   dir / "control.csv");
  const auto two_view_points = [](const tk::sfm::SfmRun& run) {
    const auto& rec = run.reconstruction;
    std::size_t in_pair = 0, elsewhere = 0;
    for (const auto& track : rec.tracks) {
      if (!track.triangulated || track.elements.size() != 2) continue;
      const std::set<std::string> images = {rec.images[static_cast<std::size_t>(track.elements[0].image)].name,
                                            rec.images[static_cast<std::size_t>(track.elements[1].image)].name};
      const bool initial = images == std::set<std::string>{run.mapper.initial_pair.image1, run.mapper.initial_pair.image2};
      (initial ? in_pair : elsewhere) += 1;
    }
    return std::make_pair(in_pair, elsewhere);
  };
  auto options = Options(dir / "db.db");
  const auto run = tk::sfm::RunSfm(options, tk::core::NullProgress());
  EXPECT_EQ(run.reconstruction.NumRegistered(), 15u);
  const auto [pair_default, elsewhere_default] = two_view_points(run);
  EXPECT_EQ(elsewhere_default, 0u);
  EXPECT_EQ(pair_default, 0u);
  EXPECT_GT(run.mapper.num_two_view_points_dropped, 0u);
  options.mapper.ignore_two_view_tracks = false;
  const auto all = tk::sfm::RunSfm(options, tk::core::NullProgress());
  const auto [pair_all, elsewhere_all] = two_view_points(all);
  EXPECT_GT(elsewhere_all, 0u) << "the scene has no two-view track outside the initial pair: the test proves nothing";
  EXPECT_GT(all.reconstruction.NumPoints(), run.reconstruction.NumPoints());
  std::printf("two-view points: initial pair %zu / %zu, elsewhere %zu / %zu (default / all); points %zu / %zu\n",
              pair_default, pair_all, elsewhere_default, elsewhere_all, run.reconstruction.NumPoints(),
              all.reconstruction.NumPoints());
}

// Mean number of distinct images per point.
double MeanImagesPerPoint(const tk::sfm::Reconstruction& rec) {
  std::size_t points = 0, images = 0;
  for (const auto& track : rec.tracks) {
    if (!track.triangulated) continue;
    std::set<int> seen;
    for (std::size_t e = 0; e < track.elements.size(); ++e) {
      if (track.in_point[e]) seen.insert(track.elements[e].image);
    }
    ++points;
    images += seen.size();
  }
  return points ? static_cast<double>(images) / static_cast<double>(points) : 0.0;
}

// A second detection of one blob 1.5 px from the first, matched instead of it in half of the
// pairs, splits the point's chain of matches into tracks that each hold one of the two
// keypoints (BuildTracks refuses two keypoints of one image in a track). Track merging and
// completion join them again: as many points, each in as many images, as without the second
// detections.
TEST(RunSfm, TracksSplitByASecondDetectionAreMergedAgain) {
  tk::testing::TempDir dir;
  tk::testing::SyntheticSceneOptions clean_options;
  tk::testing::WriteSyntheticScene(clean_options, dir / "clean.db");
  auto doubled_options = clean_options;
  doubled_options.second_detection_ratio = 0.3;
  tk::testing::WriteSyntheticScene(doubled_options, dir / "doubled.db");
  const auto clean = tk::sfm::RunSfm(Options(dir / "clean.db"), tk::core::NullProgress());
  const auto doubled = tk::sfm::RunSfm(Options(dir / "doubled.db"), tk::core::NullProgress());
  EXPECT_EQ(doubled.reconstruction.NumRegistered(), clean.reconstruction.NumRegistered());
  EXPECT_GT(doubled.track_stats.num_conflicting_matches, 1000u) << "the second detections split no track";
  EXPECT_GT(doubled.mapper.num_merged_observations, 1000u);
  const double clean_images = MeanImagesPerPoint(clean.reconstruction);
  const double doubled_images = MeanImagesPerPoint(doubled.reconstruction);
  EXPECT_GT(doubled_images, 0.99 * clean_images);
  EXPECT_LT(static_cast<double>(doubled.reconstruction.NumPoints()),
            1.01 * static_cast<double>(clean.reconstruction.NumPoints()));
  std::printf("second detections: %zu conflicting matches, %zu observations merged; points %zu / %zu, "
              "images per point %.3f / %.3f (doubled / clean)\n",
              doubled.track_stats.num_conflicting_matches, doubled.mapper.num_merged_observations,
              doubled.reconstruction.NumPoints(), clean.reconstruction.NumPoints(), doubled_images,
              clean_images);
}

// Observations of a model's points against the scene's truth: an observation is right when its
// keypoint sees the true point that most of its point's observations see.
struct ObservationTally {
  std::size_t points = 0, right = 0, wrong = 0;
  double RightPerPoint() const { return points ? static_cast<double>(right) / static_cast<double>(points) : 0.0; }
};

ObservationTally TallyObservations(const tk::testing::SyntheticScene& truth, const tk::sfm::Reconstruction& rec) {
  ObservationTally tally;
  for (const auto& track : rec.tracks) {
    if (!track.triangulated) continue;
    std::map<int, std::size_t> votes;
    std::size_t n = 0;
    for (std::size_t e = 0; e < track.elements.size(); ++e) {
      if (!track.in_point[e]) continue;
      const auto& el = track.elements[e];
      const auto& name = rec.images[static_cast<std::size_t>(el.image)].name;
      const std::size_t t = static_cast<std::size_t>(
          std::find(truth.names.begin(), truth.names.end(), name) - truth.names.begin());
      const int p = truth.point_of_keypoint[t][static_cast<std::size_t>(el.keypoint)];
      if (p >= 0) ++votes[p];
      ++n;
    }
    std::size_t best = 0;
    for (const auto& [p, v] : votes) best = std::max(best, v);
    ++tally.points;
    tally.right += best;
    tally.wrong += n - best;
  }
  return tally;
}

// A point triangulated from its first few views can be wrong (a wrong match among two or three
// views fits some point) while the views registered later agree on another: retriangulation
// makes it anew from the larger consensus. On a capture whose verified matches hold 10 % wrong
// ones, the model's points then hold more right observations and no more wrong ones.
TEST(RunSfm, PointsAreMadeAnewFromALargerConsensusOfTheirViews) {
  tk::testing::TempDir dir;
  tk::testing::SyntheticSceneOptions scene_options;
  scene_options.wrong_match_ratio = 0.1;
  const auto truth = tk::testing::WriteSyntheticScene(scene_options, dir / "db.db");
  auto options = Options(dir / "db.db");
  const auto with = tk::sfm::RunSfm(options, tk::core::NullProgress());
  options.mapper.retriangulate_points = false;
  const auto without = tk::sfm::RunSfm(options, tk::core::NullProgress());
  const auto a = TallyObservations(truth, with.reconstruction);
  const auto b = TallyObservations(truth, without.reconstruction);
  std::printf("made anew: %zu points; right observations per point %.4f / %.4f, wrong %zu / %zu, "
              "points %zu / %zu (with / without)\n",
              with.mapper.num_points_retriangulated_whole, a.RightPerPoint(), b.RightPerPoint(),
              a.wrong, b.wrong, a.points, b.points);
  EXPECT_GT(with.mapper.num_points_retriangulated_whole, 0u);
  EXPECT_EQ(without.mapper.num_points_retriangulated_whole, 0u);
  EXPECT_GT(a.RightPerPoint(), b.RightPerPoint());
  EXPECT_LE(a.wrong, b.wrong);
  const auto ea = Compare(truth, with), eb = Compare(truth, without);
  std::printf("centres within %.6f / %.6f of the extent\n", ea.max_center_error / truth.extent_m,
              eb.max_center_error / truth.extent_m);
  EXPECT_LT(ea.max_center_error / truth.extent_m, kMaxCenterErrorOfExtent);
}

TEST(RunSfm, SixtyImageCaptureWithControlPoints) {
  tk::testing::TempDir dir;
  tk::testing::SyntheticSceneOptions scene_options;
  scene_options.stations = 10;
  scene_options.images_per_station = 6;
  scene_options.station_spacing_m = 0.5;
  scene_options.across_spacing_m = 0.8;
  scene_options.num_points = 2500;  // ~1500 points in the model; keeps the test near 25 s of CPU
  scene_options.model = tk::geometry::CameraModel::kSimpleRadial;
  scene_options.k1 = -0.08;
  const auto truth = tk::testing::WriteSyntheticScene(scene_options, dir / "db.db",
                                                      dir / "markers.csv", dir / "control.csv");
  auto options = Options(dir / "db.db");
  options.detections_csv = dir / "markers.csv";
  options.control_points_csv = dir / "control.csv";
  const auto run = tk::sfm::RunSfm(options, tk::core::NullProgress());
  EXPECT_EQ(run.reconstruction.NumRegistered(), 60u);
  const auto e = Compare(truth, run);
  EXPECT_LT(e.max_center_error / truth.extent_m, kMaxCenterErrorOfExtent);
  EXPECT_LT(e.max_rotation_deg, kMaxRotationErrorDeg);
  EXPECT_LT(run.MeanReprojectionErrorPx(), kMaxMeanReprojPx);
  // Control points put the model into the tunnel frame: the alignment to the truth is ~identity.
  EXPECT_NEAR(e.scale, 1.0, kMaxScaleError);
  EXPECT_EQ(run.frame, "control_points");
  EXPECT_LT(run.control_rms_m, 0.01);
  std::printf("60 images: centre %.5f of extent, rotation %.4f deg, reproj %.3f px, scale %.5f, "
              "control rms %.4f m\n",
              e.max_center_error / truth.extent_m, e.max_rotation_deg,
              run.MeanReprojectionErrorPx(), e.scale - 1.0, run.control_rms_m);
}

// The database declares SIMPLE_RADIAL, the intrinsics are refined. Through a lens with a
// fourth-order term (RADIAL, k1 = -0.08, k2 = 0.02: about 8 px in the image corners) sfm tries
// the camera as RADIAL, keeps it, finds k2 within three of its standard deviations, and its
// camera centres are closer to the truth than with the trial turned off. Through a lens without
// one (SIMPLE_RADIAL, the same k1) the extra term only fits noise: the database's camera stays.
TEST(RunSfm, ARadialCameraIsKeptOnlyWhereTheLensHasAFourthOrderTerm) {
  for (const bool fourth_order : {true, false}) {
    SCOPED_TRACE(fourth_order ? "RADIAL lens" : "SIMPLE_RADIAL lens");
    tk::testing::TempDir dir;
    tk::testing::SyntheticSceneOptions scene_options;
    scene_options.model = fourth_order ? tk::geometry::CameraModel::kRadial : tk::geometry::CameraModel::kSimpleRadial;
    scene_options.k1 = -0.08;
    scene_options.k2 = fourth_order ? 0.02 : 0.0;
    scene_options.database_simple_radial = true;
    const auto truth = tk::testing::WriteSyntheticScene(scene_options, dir / "db.db");
    auto options = Options(dir / "db.db");
    options.refine_intrinsics = true;
    options.try_full_camera_model = false;  // these views determine an OPENCV camera: the trial alone
    const auto run = tk::sfm::RunSfm(options, tk::core::NullProgress());
    ASSERT_EQ(run.reconstruction.cameras.size(), 1u);
    const auto& camera = run.reconstruction.cameras.begin()->second;
    ASSERT_EQ(run.mapper.radial_camera_model.size(), 1u);
    const std::string verdict = run.mapper.radial_camera_model.begin()->second;
    std::printf("%s lens: %s\n", fourth_order ? "RADIAL" : "SIMPLE_RADIAL", verdict.c_str());
    if (!fourth_order) {
      EXPECT_EQ(camera.model, tk::geometry::CameraModel::kSimpleRadial);
      EXPECT_EQ(verdict.rfind("not kept", 0), 0u) << verdict;
      continue;
    }
    ASSERT_EQ(camera.model, tk::geometry::CameraModel::kRadial);
    EXPECT_EQ(verdict.rfind("kept", 0), 0u) << verdict;
    const auto& std_of = run.mapper.intrinsics_std.at(run.reconstruction.cameras.begin()->first);
    ASSERT_EQ(std_of.size(), 5u);
    EXPECT_LT(std::abs(camera.params[4] - 0.02), 3 * std_of[4]) << "k2 " << camera.params[4] << " +- " << std_of[4];
    auto without = options;
    without.try_radial_camera_model = false;
    const auto simple = tk::sfm::RunSfm(without, tk::core::NullProgress());
    const auto e = Compare(truth, run), es = Compare(truth, simple);
    std::printf("centres within %.6f of the extent as RADIAL, %.6f as SIMPLE_RADIAL\n",
                e.max_center_error / truth.extent_m, es.max_center_error / truth.extent_m);
    EXPECT_LT(e.max_center_error, es.max_center_error);
    EXPECT_LT(e.max_center_error / truth.extent_m, kMaxCenterErrorOfExtent);
  }
}

// Two stations of four images (or as given), 1,500 points.
tk::testing::SyntheticScene WriteSmallScene(const std::filesystem::path& db, int stations = 2, int images_per_station = 4) {
  tk::testing::SyntheticSceneOptions scene_options;
  scene_options.stations = stations;
  scene_options.images_per_station = images_per_station;
  scene_options.num_points = 1500;
  return tk::testing::WriteSyntheticScene(scene_options, db);
}

// Two photos: the initial pair's points are the model (no third image can check them, so
// they are kept rather than dropped as in larger models), and the relative pose is right.
TEST(RunSfm, TwoImagesGiveTheInitialPairsPoints) {
  tk::testing::TempDir dir;
  const auto truth = WriteSmallScene(dir / "db.db", 1, 2);
  std::vector<int> images_of_point(truth.points.size(), 0);
  for (const auto& keypoints : truth.point_of_keypoint) {
    std::set<int> seen(keypoints.begin(), keypoints.end());
    for (int p : seen) if (p >= 0) ++images_of_point[static_cast<std::size_t>(p)];
  }
  const auto in_both = std::count(images_of_point.begin(), images_of_point.end(), 2);
  const auto run = tk::sfm::RunSfm(Options(dir / "db.db"), tk::core::NullProgress());
  ASSERT_EQ(run.reconstruction.NumRegistered(), 2u);
  EXPECT_EQ(run.mapper.num_two_view_points_dropped, 0u);
  std::size_t points = 0;
  for (const auto& track : run.reconstruction.tracks) points += track.triangulated ? 1 : 0;
  // Every point both photos see is a candidate; wrong matches and the filters take some.
  EXPECT_GT(static_cast<double>(points), 0.8 * static_cast<double>(in_both));
  EXPECT_LT(run.MeanReprojectionErrorPx(), kMaxMeanReprojPx);
  const auto& images = run.reconstruction.images;
  const auto relative = [](const tk::geometry::Rigid3d& a, const tk::geometry::Rigid3d& b) {
    return Eigen::Quaterniond(b.rotation * a.rotation.inverse());
  };
  const int first = images[0].name == truth.names[0] ? 0 : 1;
  const double rotation_deg =
      relative(images[static_cast<std::size_t>(first)].cam_from_world, images[static_cast<std::size_t>(1 - first)].cam_from_world)
          .angularDistance(relative(truth.cams_from_world[0], truth.cams_from_world[1])) * 180 / M_PI;
  EXPECT_LT(rotation_deg, kMaxRotationErrorDeg);
  std::printf("two images: %zu points of %td both see, reproj %.3f px, relative rotation %.4f deg off\n",
              points, in_both, run.MeanReprojectionErrorPx(), rotation_deg);
}

TEST(RunSfm, WithoutScaleTheModelIsInArbitraryUnits) {
  tk::testing::TempDir dir;
  WriteSmallScene(dir / "db.db");
  const auto run = tk::sfm::RunSfm(Options(dir / "db.db"), tk::core::NullProgress());
  EXPECT_EQ(run.frame, "arbitrary");
  EXPECT_EQ(tk::sfm::SfmResultsJson(run)["units"], "arbitrary");
  EXPECT_TRUE(std::any_of(run.warnings.begin(), run.warnings.end(), [](const std::string& w) {
    return w.find("arbitrary units") != std::string::npos;
  }));
}

std::string ErrorOf(const tk::sfm::SfmOptions& options) {
  try {
    tk::sfm::RunSfm(options, tk::core::NullProgress());
  } catch (const tk::Error& e) {
    return e.what();
  }
  return "";
}

TEST(RunSfm, FailuresSayWhatToDo) {
  tk::testing::TempDir dir;
  // No verified matches at all.
  {
    tk::io::ColmapDatabase db(dir / "empty.db", tk::io::ColmapDatabaseMode::kCreate);
    const auto cam = db.AddCamera(tk::geometry::Camera::Create(tk::geometry::CameraModel::kPinhole, 1000, 800, 600), true);
    db.AddImage({0, "a.png", cam, {}, {}});
    db.AddImage({0, "b.png", cam, {}, {}});
  }
  EXPECT_NE(ErrorOf(Options(dir / "empty.db")).find("too few matches"), std::string::npos);
  // Pure rotation about the centre: every pair fails the baseline test.
  tk::testing::SyntheticSceneOptions scene_options;
  scene_options.stations = 1;
  scene_options.images_per_station = 3;
  scene_options.across_spacing_m = 0.0;
  scene_options.num_points = 800;
  tk::testing::WriteSyntheticScene(scene_options, dir / "rot.db");
  const std::string rot = ErrorOf(Options(dir / "rot.db"));
  EXPECT_NE(rot.find("no initial pair"), std::string::npos) << rot;
  EXPECT_NE(rot.find("baseline"), std::string::npos) << rot;
  // Named, a pair is taken below the thresholds with a warning while its points clear
  // --min-tri-angle (here 1.53 deg: the rig turns about a point off the optical centres), and
  // refused with what to do when they do not.
  auto named = Options(dir / "rot.db");
  named.mapper.init_pair = std::make_pair("s00_img00.png", "s00_img02.png");
  const auto weak = tk::sfm::RunSfm(named, tk::core::NullProgress());
  EXPECT_TRUE(std::any_of(weak.warnings.begin(), weak.warnings.end(), [](const std::string& w) {
    return w.find("--init-pair s00_img00.png,s00_img02.png fails even the relaxed") != std::string::npos;
  }));
  named.mapper.min_tri_angle_deg = 2.0;
  const std::string named_rot = ErrorOf(named);
  EXPECT_NE(named_rot.find("--init-pair s00_img00.png,s00_img02.png"), std::string::npos) << named_rot;
  EXPECT_NE(named_rot.find("too little baseline"), std::string::npos) << named_rot;
  // A missing database.
  EXPECT_NE(ErrorOf(Options(dir / "missing.db")).find("missing.db"), std::string::npos);
}

// The error above says to name a pair with --init-pair: a named pair is taken even when it fails
// the relaxed thresholds, with a warning, as long as its points clear --min-tri-angle. Here no
// pair can pass (100,000 inliers asked, 50,000 relaxed).
TEST(RunSfm, ANamedInitialPairIsTakenBelowTheThresholdsWithAWarning) {
  tk::testing::TempDir dir;
  WriteSmallScene(dir / "db.db");
  auto options = Options(dir / "db.db");
  options.mapper.init_min_num_inliers = 100000;
  EXPECT_NE(ErrorOf(options).find("no initial pair"), std::string::npos);
  options.mapper.init_pair = std::make_pair("s00_img01.png", "s01_img01.png");
  const auto run = tk::sfm::RunSfm(options, tk::core::NullProgress());
  EXPECT_EQ(run.reconstruction.NumRegistered(), 8u);
  const auto& pair = run.mapper.initial_pair;
  EXPECT_EQ(std::minmax(pair.image1, pair.image2), std::minmax(std::string("s00_img01.png"), std::string("s01_img01.png")));
  EXPECT_TRUE(std::any_of(run.warnings.begin(), run.warnings.end(), [](const std::string& w) {
    return w.find("used as named") != std::string::npos;
  }));
}

}  // namespace
