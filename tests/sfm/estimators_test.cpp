// Estimators on synthetic correspondences with outliers, and bundle adjustment on a perturbed
// scene converging to the truth.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "tk/core/random.hpp"
#include "tk/sfm/bundle_adjustment.hpp"
#include "tk/geometry/estimators.hpp"
#include "tk/sfm/reconstruction.hpp"

namespace {

using tk::geometry::Rigid3d;

// Pixel noise 0.5 px at f = 1000 px is 5e-4 normalised; these tolerances are a few sigma of the
// resulting pose error for ~200 correspondences (two-view rotation errors of 0.1-0.2 deg were
// seen with a 1 m baseline at 4-7 m: the relative rotation is the least constrained).
constexpr double kRotationTolDeg = 0.3;
constexpr double kDirectionTolDeg = 1.0;
constexpr double kFocal = 1000.0;

double AngleDeg(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return a.angularDistance(b) * 180.0 / M_PI;
}

Rigid3d RandomPose(tk::core::Rng& rng, double angle, const Eigen::Vector3d& center) {
  const Eigen::Vector3d axis = Eigen::Vector3d(rng.Normal(), rng.Normal(), rng.Normal()).normalized();
  const Eigen::Quaterniond q(Eigen::AngleAxisd(angle, axis));
  return Rigid3d(q, -(q * center));
}

std::vector<Eigen::Vector3d> RandomPoints(tk::core::Rng& rng, int n) {
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < n; ++i) {
    points.emplace_back(rng.Uniform(-2, 2), rng.Uniform(-1.5, 1.5), rng.Uniform(4, 7));
  }
  return points;
}

Eigen::Vector2d Observe(tk::core::Rng& rng, const Rigid3d& pose, const Eigen::Vector3d& X,
                        double noise_px) {
  return (pose * X).hnormalized() +
         Eigen::Vector2d(rng.Normal(0, noise_px), rng.Normal(0, noise_px)) / kFocal;
}

TEST(EstimateRelativePose, RecoversPoseWithOutliers) {
  tk::core::Rng rng(3);
  const auto points = RandomPoints(rng, 250);
  const Rigid3d cam1;
  const Rigid3d cam2 = RandomPose(rng, 0.15, Eigen::Vector3d(1.0, 0.1, 0.2));
  std::vector<Eigen::Vector2d> x1, x2;
  std::vector<bool> outlier;
  for (const auto& X : points) {
    x1.push_back(Observe(rng, cam1, X, 0.5));
    x2.push_back(Observe(rng, cam2, X, 0.5));
    outlier.push_back(rng.Uniform() < 0.3);
    if (outlier.back()) x2.back() = Eigen::Vector2d(rng.Uniform(-0.5, 0.5), rng.Uniform(-0.4, 0.4));
  }
  tk::geometry::RansacOptions options;
  options.max_error = 2.0 / kFocal;
  const auto pose = tk::geometry::EstimateRelativePose(x1, x2, options);
  ASSERT_TRUE(pose.has_value());
  EXPECT_LT(AngleDeg(pose->cam2_from_cam1.rotation, cam2.rotation), kRotationTolDeg);
  const double cos_t = pose->cam2_from_cam1.translation.normalized().dot(cam2.translation.normalized());
  EXPECT_LT(std::acos(std::min(1.0, cos_t)) * 180 / M_PI, kDirectionTolDeg);
  std::size_t outliers_accepted = 0;
  for (std::size_t i = 0; i < outlier.size(); ++i) outliers_accepted += outlier[i] && pose->inlier_mask[i];
  EXPECT_LT(outliers_accepted, 5u);  // a random point can fall on its epipolar line by chance
  EXPECT_GT(pose->num_inliers, 150u);
}

TEST(EstimateRelativePose, TooFewPointsIsNullopt) {
  const std::vector<Eigen::Vector2d> x = {{0, 0}, {1, 0}, {0, 1}, {1, 1}};
  EXPECT_FALSE(tk::geometry::EstimateRelativePose(x, x, {}).has_value());
}

TEST(CountHomographyInliers, PureRotationIsExplainedByAHomography) {
  tk::core::Rng rng(5);
  const auto points = RandomPoints(rng, 200);
  const Rigid3d cam1;
  const Rigid3d rotated = RandomPose(rng, 0.1, Eigen::Vector3d::Zero());
  const Rigid3d translated = RandomPose(rng, 0.1, Eigen::Vector3d(1.5, 0, 0));
  std::vector<Eigen::Vector2d> x1, xr, xt;
  for (const auto& X : points) {
    x1.push_back(Observe(rng, cam1, X, 0.3));
    xr.push_back(Observe(rng, rotated, X, 0.3));
    xt.push_back(Observe(rng, translated, X, 0.3));
  }
  tk::geometry::RansacOptions options;
  options.max_error = 2.0 / kFocal;
  EXPECT_GE(tk::geometry::CountHomographyInliers(x1, xr, options), 180u);
  // A 1.5 m baseline over 4-7 m depths: parallax of tens of pixels, no homography fits most.
  EXPECT_LT(tk::geometry::CountHomographyInliers(x1, xt, options), 100u);
}

TEST(TriangulatePoint, ExactWithoutNoiseAndCloseWithNoise) {
  tk::core::Rng rng(9);
  const Eigen::Vector3d X(0.3, -0.2, 5.0);
  std::vector<tk::geometry::Matrix3x4d> P;
  std::vector<Eigen::Vector2d> exact, noisy;
  for (int i = 0; i < 4; ++i) {
    const Rigid3d pose = RandomPose(rng, 0.05, Eigen::Vector3d(0.5 * i, 0.1 * i, 0));
    P.push_back(pose.ToMatrix3x4());
    exact.push_back((pose * X).hnormalized());
    noisy.push_back(Observe(rng, pose, X, 0.5));
  }
  const auto a = tk::geometry::TriangulatePoint(P, exact);
  ASSERT_TRUE(a.has_value());
  EXPECT_LT((*a - X).norm(), 1e-9);
  const auto b = tk::geometry::TriangulatePoint(P, noisy);
  ASSERT_TRUE(b.has_value());
  EXPECT_LT((*b - X).norm(), 0.02);  // 0.5 px at 5 m over a 1.5 m baseline: ~1 cm
  EXPECT_NEAR(tk::geometry::TriangulationAngleDeg({0, 0, 0}, {2, 0, 0}, {1, 0, 1}), 90.0, 1e-9);
  EXPECT_FALSE(tk::geometry::TriangulatePoint({P[0]}, {exact[0]}).has_value());  // one view
}

TEST(EstimateAbsolutePose, RecoversPoseWithOutliers) {
  tk::core::Rng rng(11);
  const auto points = RandomPoints(rng, 200);
  const Rigid3d pose = RandomPose(rng, 0.2, Eigen::Vector3d(0.4, -0.3, 0.5));
  std::vector<Eigen::Vector2d> x;
  std::vector<Eigen::Vector3d> X;
  for (std::size_t i = 0; i < points.size(); ++i) {
    X.push_back(points[i]);
    x.push_back(i % 3 == 0 ? Eigen::Vector2d(rng.Uniform(-0.5, 0.5), rng.Uniform(-0.4, 0.4))
                           : Observe(rng, pose, points[i], 0.5));
  }
  tk::geometry::RansacOptions options;
  options.max_error = 3.0 / kFocal;
  const auto est = tk::geometry::EstimateAbsolutePose(x, X, options);
  ASSERT_TRUE(est.has_value());
  EXPECT_LT(AngleDeg(est->cam_from_world.rotation, pose.rotation), kRotationTolDeg);
  EXPECT_LT((tk::geometry::CameraCenterInWorld(est->cam_from_world) -
             tk::geometry::CameraCenterInWorld(pose)).norm(), 0.02);
  EXPECT_GE(est->num_inliers, 125u);
  EXPECT_LE(est->num_inliers, 140u);
}

// A small scene: 6 cameras, 300 points, every point seen by every camera.
tk::sfm::Reconstruction MakeScene(tk::core::Rng& rng, std::vector<Rigid3d>* truth_poses,
                                  std::vector<Eigen::Vector3d>* truth_points, double noise_px) {
  tk::sfm::Reconstruction rec;
  rec.cameras[1] = tk::geometry::Camera::Create(tk::geometry::CameraModel::kSimpleRadial, kFocal, 1600, 1200);
  rec.cameras[1].params[3] = -0.05;
  *truth_points = RandomPoints(rng, 300);
  for (int i = 0; i < 6; ++i) {
    truth_poses->push_back(RandomPose(rng, 0.05, Eigen::Vector3d(0.4 * i - 1.0, 0.1 * (i % 2), 0)));
    tk::sfm::SfmImage image;
    image.image_id = static_cast<std::uint32_t>(i + 1);
    image.name = "img" + std::to_string(i);
    image.camera_id = 1;
    for (const auto& X : *truth_points) {
      const auto px = tk::geometry::ProjectPoint(rec.cameras[1], truth_poses->back(), X);
      image.keypoints.push_back(*px + Eigen::Vector2d(rng.Normal(0, noise_px), rng.Normal(0, noise_px)));
    }
    image.registered = true;
    image.cam_from_world = truth_poses->back();
    rec.images.push_back(image);
  }
  rec.ComputeNormalized();
  for (std::size_t p = 0; p < truth_points->size(); ++p) {
    tk::sfm::Track track;
    for (int i = 0; i < 6; ++i) track.elements.push_back({i, static_cast<int>(p)});
    track.in_point.assign(6, 1);
    track.triangulated = true;
    track.point_in_world = (*truth_points)[p];
    rec.tracks.push_back(track);
    for (int i = 0; i < 6; ++i) rec.images[static_cast<std::size_t>(i)].track_of_keypoint.push_back(static_cast<int>(p));
  }
  return rec;
}

// The hand-chained Jacobians (bundle_adjustment.cpp) against central differences, for every
// camera model with every distortion term non-zero, at random poses and points in view.
TEST(BundleAdjust, ReprojectionJacobiansMatchCentralDifferences) {
  using tk::geometry::CameraModel;
  tk::core::Rng rng(5);
  for (const CameraModel model : {CameraModel::kSimplePinhole, CameraModel::kPinhole, CameraModel::kSimpleRadial,
                                  CameraModel::kRadial, CameraModel::kOpenCV, CameraModel::kFullOpenCV}) {
    auto camera = tk::geometry::Camera::Create(model, 800.0, 1000, 700);
    const bool two_focals = model == CameraModel::kPinhole || model == CameraModel::kOpenCV ||
                            model == CameraModel::kFullOpenCV;
    if (two_focals) camera.params[1] = 830.0;
    for (std::size_t i = two_focals ? 4 : 3; i < camera.params.size(); ++i) {
      camera.params[i] = (i % 2 ? -0.03 : 0.02) / static_cast<double>(i);
    }
    for (int trial = 0; trial < 20; ++trial) {
      const Rigid3d pose(Eigen::Quaterniond(Eigen::AngleAxisd(rng.Uniform(0, 3), Eigen::Vector3d(rng.Normal(0, 1), rng.Normal(0, 1), rng.Normal(0, 1)).normalized())),
                         Eigen::Vector3d(rng.Normal(0, 1), rng.Normal(0, 1), rng.Normal(0, 1)));
      // A point 2-6 m in front, within +-0.4 of the optical axis in normalised coordinates.
      const double z = rng.Uniform(2, 6);
      const Eigen::Vector3d in_cam(rng.Uniform(-0.4, 0.4) * z, rng.Uniform(-0.4, 0.4) * z, z);
      const Eigen::Vector3d world = pose.Inverse() * in_cam;
      EXPECT_LT(tk::sfm::ReprojectionJacobianError(camera, pose, world), 1e-6)
          << tk::geometry::CameraModelName(model) << " trial " << trial;
    }
  }
}

TEST(BundleAdjust, PerturbedSceneConvergesToTheTruth) {
  tk::core::Rng rng(21);
  std::vector<Rigid3d> poses;
  std::vector<Eigen::Vector3d> points;
  auto rec = MakeScene(rng, &poses, &points, 0.0);
  for (std::size_t i = 1; i < rec.images.size(); ++i) {
    auto& pose = rec.images[i].cam_from_world;
    pose.rotation = (pose.rotation * Eigen::Quaterniond(Eigen::AngleAxisd(0.01, Eigen::Vector3d::UnitY()))).normalized();
    pose.translation += Eigen::Vector3d(rng.Normal(0, 0.03), rng.Normal(0, 0.03), rng.Normal(0, 0.03));
  }
  // The scale gauge holds image 1's largest translation component: keep it exact.
  {
    auto& t = rec.images[1].cam_from_world.translation;
    Eigen::Index largest;
    poses[1].translation.cwiseAbs().maxCoeff(&largest);
    t[largest] = poses[1].translation[largest];
  }
  for (auto& track : rec.tracks) {
    track.point_in_world += Eigen::Vector3d(rng.Normal(0, 0.05), rng.Normal(0, 0.05), rng.Normal(0, 0.05));
  }
  tk::sfm::BundleAdjustmentConfig config;
  for (int i = 0; i < 6; ++i) config.variable_images.push_back(i);
  config.constant_images = {0};
  config.scale_image = 1;
  tk::sfm::BundleAdjustmentOptions options;
  options.loss = tk::sfm::RobustLoss::kTrivial;
  options.function_tolerance = 1e-12;
  options.parameter_tolerance = 1e-12;
  options.max_iterations = 200;
  const auto summary = tk::sfm::BundleAdjust(config, options, &rec);
  ASSERT_TRUE(summary.usable) << summary.message;
  EXPECT_GT(summary.initial_rms_px, 5.0);
  EXPECT_LT(summary.final_rms_px, 1e-6);  // noise-free: the truth is the unique minimum
  for (std::size_t i = 0; i < poses.size(); ++i) {
    EXPECT_LT(AngleDeg(rec.images[i].cam_from_world.rotation, poses[i].rotation), 1e-6);
    EXPECT_LT((rec.images[i].cam_from_world.translation - poses[i].translation).norm(), 1e-6);
  }
  for (std::size_t p = 0; p < points.size(); ++p) {
    EXPECT_LT((rec.tracks[p].point_in_world - points[p]).norm(), 1e-6);
  }
}

TEST(BundleAdjust, RefinesFocalLengthAndDistortion) {
  tk::core::Rng rng(23);
  std::vector<Rigid3d> poses;
  std::vector<Eigen::Vector3d> points;
  auto rec = MakeScene(rng, &poses, &points, 0.3);
  rec.cameras[1].params[0] = 1.03 * kFocal;  // 3 % off
  rec.cameras[1].params[3] = 0.0;
  tk::sfm::BundleAdjustmentConfig config;
  for (int i = 0; i < 6; ++i) config.variable_images.push_back(i);
  config.constant_images = {0};
  config.scale_image = 1;
  tk::sfm::BundleAdjustmentOptions options;
  options.refine_focal_length = true;
  options.refine_distortion = true;
  options.max_iterations = 200;
  const auto summary = tk::sfm::BundleAdjust(config, options, &rec);
  ASSERT_TRUE(summary.usable);
  EXPECT_NEAR(rec.cameras[1].params[0], kFocal, 0.005 * kFocal);
  EXPECT_NEAR(rec.cameras[1].params[3], -0.05, 0.01);
  EXPECT_LT(summary.final_rms_px, 0.5);  // the 0.3 px noise, times sqrt(2) at most
}

// Three images of one camera with the keypoints `keypoints_of(i)` each.
template <typename KeypointsOf>
tk::sfm::Reconstruction ThreeImages(KeypointsOf keypoints_of) {
  tk::sfm::Reconstruction rec;
  rec.cameras[1] = tk::geometry::Camera::Create(tk::geometry::CameraModel::kPinhole, 100, 200, 200);
  for (int i = 0; i < 3; ++i) {
    tk::sfm::SfmImage image;
    image.name = "i" + std::to_string(i);
    image.camera_id = 1;
    image.keypoints = keypoints_of(i);
    rec.images.push_back(image);
  }
  return rec;
}

TEST(BuildTracks, JoinsChainsAndSplitsWhereAWrongMatchConflicts) {
  auto rec = ThreeImages([](int i) {
    std::vector<Eigen::Vector2d> keypoints;
    for (int k = 0; k < 5; ++k) keypoints.emplace_back(10 + 20 * k, 10 + 5 * i);
    return keypoints;
  });
  // Two true tracks over images 0-1-2 (keypoints 0 and 1, every pair matched), a two-view track
  // (keypoint 3 of images 0 and 1), and a wrong match 0:0 - 1:1 that would chain the two true
  // tracks into one holding two keypoints of image 0 (and of 1 and 2).
  rec.pairs.push_back({0, 1, {{0, 1}, {0, 0}, {1, 1}, {3, 3}}});  // the wrong one comes first
  rec.pairs.push_back({1, 2, {{0, 0}, {1, 1}}});
  rec.pairs.push_back({0, 2, {{0, 0}, {1, 1}}});
  const auto stats = tk::sfm::BuildTracks(&rec);
  ASSERT_EQ(stats.num_tracks, 3u);
  EXPECT_EQ(stats.num_matches, 8u);
  EXPECT_EQ(stats.num_unsupported_matches, 2u);  // the wrong match and the two-view track
  EXPECT_EQ(stats.num_conflicting_matches, 1u);
  const int t0 = rec.images[0].track_of_keypoint[0];
  const int t1 = rec.images[0].track_of_keypoint[1];
  ASSERT_GE(t0, 0);
  ASSERT_GE(t1, 0);
  EXPECT_NE(t0, t1);
  EXPECT_EQ(rec.tracks[static_cast<std::size_t>(t0)].elements.size(), 3u);
  EXPECT_EQ(rec.tracks[static_cast<std::size_t>(t1)].elements.size(), 3u);
  EXPECT_EQ(rec.images[1].track_of_keypoint[0], t0);
  EXPECT_EQ(rec.images[2].track_of_keypoint[1], t1);
  EXPECT_EQ(rec.images[0].track_of_keypoint[2], -1);
  EXPECT_EQ(rec.tracks[static_cast<std::size_t>(rec.images[0].track_of_keypoint[3])].elements.size(), 2u);
}

// One detection at two orientations: keypoints 0 and 1 of image 1 lie on one pixel. Image 0's
// keypoint matched the first orientation, image 2's the second, and images 0 and 2 are matched
// too: one track of the three images, not two tracks that conflict in image 1.
TEST(BuildTracks, JoinsTheOrientationsOfOneDetection) {
  auto rec = ThreeImages([](int) { return std::vector<Eigen::Vector2d>{{10, 10}, {10, 10}, {50, 10}}; });
  rec.pairs.push_back({0, 1, {{0, 0}}});
  rec.pairs.push_back({1, 2, {{1, 0}}});
  rec.pairs.push_back({0, 2, {{0, 0}}});
  const auto stats = tk::sfm::BuildTracks(&rec);
  EXPECT_EQ(stats.num_conflicting_matches, 0u);
  EXPECT_EQ(stats.num_same_pixel_keypoints_joined, 1u);
  ASSERT_EQ(stats.num_tracks, 1u);
  EXPECT_EQ(rec.tracks[0].elements.size(), 3u);  // one keypoint per image
  EXPECT_EQ(rec.images[0].track_of_keypoint[0], 0);
  EXPECT_EQ(rec.images[2].track_of_keypoint[0], 0);
  EXPECT_EQ(rec.images[1].track_of_keypoint[0] + rec.images[1].track_of_keypoint[1], -1);
  // Two keypoints of image 1 a pixel apart are two detections: the join is refused.
  rec.images[1].keypoints[1] = {11, 10};
  const auto apart = tk::sfm::BuildTracks(&rec);
  EXPECT_EQ(apart.num_conflicting_matches, 1u);
  EXPECT_EQ(apart.num_same_pixel_keypoints_joined, 0u);
}

}  // namespace
