#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include "tk/core/error.hpp"
#include "tk/synth/face.hpp"
#include "tk/synth/rasterizer.hpp"

namespace tk::synth {
namespace {

// The rasterizer draws straight triangles between exactly projected vertices; a point inside a
// triangle reprojects onto its pixel centre up to the curvature of the distortion over one
// triangle (2 cm at 2-4 m: a few px), far below the 0.5 px.
constexpr double kReprojectionTolPx = 0.5;
// Issue bars for a 1600 px face photograph.
constexpr std::size_t kMinSiftKeypoints = 3000;
constexpr int kMinInliers = 100;

FaceSceneOptions SceneOptions() {
  FaceSceneOptions o;  // the small default: 4 x 3 m
  o.seed = 5;
  return o;
}

struct Fixture {
  FaceCaptureOptions capture;
  FaceCapturePlan plan;
  FaceScene scene;
};

const Fixture& Small() {
  static const Fixture f = [] {
    Fixture x;
    x.plan = PlanFaceCapture(SceneOptions(), x.capture, 5);
    FaceSceneOptions o = SceneOptions();
    o.wall_length_m = x.plan.farthest_m + 1.5;
    x.scene = BuildFaceScene(o);
    return x;
  }();
  return f;
}

TEST(RasterizerTest, DrawsTheNearerOfTwoTrianglesAndCoversByPixelCentres) {
  // Two overlapping triangles covering the 8 x 8 image; the second is nearer.
  std::vector<ProjectedVertex> v = {{0, 0, 2.0, true}, {16, 0, 2.0, true}, {0, 16, 2.0, true},
                                    {0, 0, 1.0, true}, {16, 0, 1.0, true}, {0, 16, 1.0, true}};
  const VisibilityBuffer a = Rasterize(v, {{0, 1, 2}, {3, 4, 5}}, 8, 8);
  for (int i : a.triangle) EXPECT_EQ(i, 1);
  // A triangle whose edge runs through pixel centres at x = 2.5 covers columns 0-2 only.
  std::vector<ProjectedVertex> w = {{0, 0, 1, true}, {2.4, 0, 1, true}, {2.4, 100, 1, true},
                                    {0, 100, 1, true}};
  const VisibilityBuffer b = Rasterize(w, {{0, 1, 2}, {0, 2, 3}}, 8, 8);
  EXPECT_GE(b.triangle[b.Index(1, 4)], 0);
  EXPECT_EQ(b.triangle[b.Index(2, 4)], -1);
  // An invalid vertex drops the triangle.
  w[0].valid = false;
  const VisibilityBuffer c = Rasterize(w, {{0, 1, 2}}, 8, 8);
  for (int i : c.triangle) EXPECT_EQ(i, -1);
}

TEST(FaceRenderTest, DrawnSurfaceReprojectsOntoItsPixels) {
  const Fixture& f = Small();
  const auto& mesh = f.scene.mesh;
  double worst = 0.0;
  std::size_t drawn = 0;
  for (std::size_t s : {std::size_t{0}, std::size_t{4}, f.plan.shots.size() - 1}) {
    VisibilityBuffer vis;
    RenderFaceImage(f.scene, f.plan.camera, f.plan.shots[s], f.capture, s + 1, &vis);
    for (int y = 0; y < vis.height; y += 3) {
      for (int x = 0; x < vis.width; x += 3) {
        const auto i = vis.Index(x, y);
        const int t = vis.triangle[i];
        if (t < 0) continue;
        const auto& tri = mesh.faces[t];
        const double w1 = vis.w1[i], w2 = vis.w2[i];
        const Eigen::Vector3d p = (1 - w1 - w2) * mesh.vertices.positions[tri[0]] +
                                  w1 * mesh.vertices.positions[tri[1]] +
                                  w2 * mesh.vertices.positions[tri[2]];
        const auto px = geometry::ProjectPoint(f.plan.camera, f.plan.shots[s].cam_from_world, p);
        ASSERT_TRUE(px.has_value());
        worst = std::max(worst, (*px - Eigen::Vector2d(x + 0.5, y + 0.5)).norm());
        ++drawn;
      }
    }
  }
  EXPECT_GT(drawn, 100000u);
  EXPECT_LT(worst, kReprojectionTolPx);
  std::printf("reprojection of drawn surface points: worst %.2e px over %zu pixels\n", worst,
              drawn);
}

TEST(FaceRenderTest, VerticesLandWhereTheyAreDrawn) {
  // A visible vertex: the triangle drawn at its projected pixel is one of its own (or touches it
  // within a pixel), and the drawn depth matches its depth.
  const Fixture& f = Small();
  const FaceShot& shot = f.plan.shots[1];
  VisibilityBuffer vis;
  RenderFaceImage(f.scene, f.plan.camera, shot, f.capture, 2, &vis);
  const auto& mesh = f.scene.mesh;
  int checked = 0, agree = 0;
  for (std::size_t v = 0; v < mesh.vertices.positions.size(); v += 13) {
    const Eigen::Vector3d pc = shot.cam_from_world * mesh.vertices.positions[v];
    const auto px = geometry::ProjectPoint(f.plan.camera, shot.cam_from_world,
                                           mesh.vertices.positions[v]);
    if (!px || px->x() < 1 || px->y() < 1 || px->x() > vis.width - 1 ||
        px->y() > vis.height - 1) {
      continue;
    }
    const auto i = vis.Index(static_cast<int>(px->x()), static_cast<int>(px->y()));
    if (vis.triangle[i] < 0 || std::abs(vis.depth[i] - pc.z()) > 0.02) continue;  // hidden
    ++checked;
    // The drawn point reprojects within half a pixel of the pixel centre, which lies within
    // half a pixel (per axis) of the vertex.
    const auto& tri = mesh.faces[vis.triangle[i]];
    const double w1 = vis.w1[i], w2 = vis.w2[i];
    const Eigen::Vector3d p = (1 - w1 - w2) * mesh.vertices.positions[tri[0]] +
                              w1 * mesh.vertices.positions[tri[1]] +
                              w2 * mesh.vertices.positions[tri[2]];
    const auto drawn = geometry::ProjectPoint(f.plan.camera, shot.cam_from_world, p);
    if ((*drawn - *px).norm() < std::sqrt(0.5) + kReprojectionTolPx) ++agree;
  }
  EXPECT_GT(checked, 500);
  EXPECT_EQ(agree, checked);
}

TEST(FaceRenderTest, TargetsAreDrawnAtTheirTrueCentres) {
  const Fixture& f = Small();
  int seen = 0;
  for (std::size_t s = 0; s < f.plan.shots.size(); s += 2) {
    const FaceShot& shot = f.plan.shots[s];
    const RgbImage image = RenderFaceImage(f.scene, f.plan.camera, shot, f.capture, s + 1);
    for (const ControlPoint& cp : f.scene.control_points) {
      const auto px = geometry::ProjectPoint(f.plan.camera, shot.cam_from_world, cp.center);
      if (!px || px->x() < 20 || px->y() < 20 || px->x() > image.width - 20 ||
          px->y() > image.height - 20) {
        continue;
      }
      // Centre: white dot (radius 0.35 R); at 0.5 R: black ring.
      const Eigen::Vector3d pc = shot.cam_from_world * cp.center;
      const double ring_px = 0.5 * cp.radius_m * f.plan.camera.FocalLengthX() / pc.z();
      auto grey = [&](double x, double y) {
        const auto i = (static_cast<std::size_t>(y) * image.width + static_cast<std::size_t>(x)) * 3;
        return (image.rgb[i] + image.rgb[i + 1] + image.rgb[i + 2]) / 3.0;
      };
      // Black (albedo 0.03) renders near grey 60 after the 1/2.2 gamma, white near 250.
      EXPECT_GT(grey(px->x(), px->y()), 150) << "target " << cp.id << " image " << shot.name;
      EXPECT_LT(grey(px->x() + ring_px, px->y()), 100) << "target " << cp.id;
      EXPECT_LT(grey(px->x(), px->y() - ring_px), 100) << "target " << cp.id;
      ++seen;
    }
  }
  EXPECT_GT(seen, 8);
}

TEST(FaceRenderTest, PrintedArucoTargetsShowTheirModulesUpright) {
  // Each module's centre and the white margin, projected with the true camera, must show the
  // module's colour: the printed square sits at the control point, unmirrored and upright.
  const Fixture& f = Small();
  FaceSceneOptions o = SceneOptions();
  o.wall_length_m = f.plan.farthest_m + 1.5;
  o.marker_style = FaceSceneOptions::MarkerStyle::kAruco;
  const FaceScene scene = BuildFaceScene(o);
  int markers = 0;
  for (std::size_t s = 0; s < f.plan.shots.size(); ++s) {
    const FaceShot& shot = f.plan.shots[s];
    if (shot.station != 1) continue;  // 3 px modules; the second station's are under 2 px
    const RgbImage image = RenderFaceImage(scene, f.plan.camera, shot, f.capture, s + 1);
    const auto grey = [&](const Eigen::Vector2d& px) {
      const auto i = (static_cast<std::size_t>(px.y()) * image.width +
                      static_cast<std::size_t>(px.x())) * 3;
      return (image.rgb[i] + image.rgb[i + 1] + image.rgb[i + 2]) / 3.0;
    };
    for (const ControlPoint& cp : scene.control_points) {
      ASSERT_EQ(cp.modules.size(), 36u);  // DICT_4X4_50: 4 x 4 bits and the border
      const int n = cp.modules_per_side;
      const auto at = [&](double col, double row) {  // module coordinates -> world
        return Eigen::Vector3d(cp.center + (col - 0.5 * n) * cp.module_m * scene.frame.r +
                               (0.5 * n - row) * cp.module_m * scene.frame.u);
      };
      bool inside = true;
      for (double c : {-1.0, n + 1.0}) {
        for (double r : {-1.0, n + 1.0}) {
          const auto px = geometry::ProjectPoint(f.plan.camera, shot.cam_from_world, at(c, r));
          inside = inside && px && px->x() > 1 && px->y() > 1 && px->x() < image.width - 1 &&
                   px->y() < image.height - 1;
        }
      }
      if (!inside) continue;
      for (int r = -1; r <= n; ++r) {
        for (int c = -1; c <= n; ++c) {
          const bool margin = r < 0 || c < 0 || r == n || c == n;
          const bool white = margin || cp.modules[static_cast<std::size_t>(r) * n + c] != 0;
          const auto px = geometry::ProjectPoint(f.plan.camera, shot.cam_from_world,
                                                 at(c + 0.5, r + 0.5));
          ASSERT_TRUE(px.has_value());
          // Black (albedo 0.03) renders near grey 60 after the 1/2.2 gamma, white near 250.
          if (white) {
            EXPECT_GT(grey(*px), 150) << "target " << cp.id << " module " << r << "," << c;
          } else {
            EXPECT_LT(grey(*px), 100) << "target " << cp.id << " module " << r << "," << c;
          }
        }
      }
      ++markers;
    }
  }
  EXPECT_GE(markers, 8);
}

TEST(FaceRenderTest, SiftFindsAndMatchesFeaturesAt1600Px) {
  FaceCaptureOptions capture;
  capture.width_px = 1600;
  const FaceCapturePlan plan = PlanFaceCapture(SceneOptions(), capture, 5);
  const Fixture& f = Small();
  cv::Ptr<cv::SIFT> sift = cv::SIFT::create();
  std::vector<std::vector<cv::KeyPoint>> keypoints(2);
  std::vector<cv::Mat> descriptors(2);
  for (int k = 0; k < 2; ++k) {
    const RgbImage image = RenderFaceImage(f.scene, plan.camera, plan.shots[k], capture, k + 1);
    cv::Mat rgb(image.height, image.width, CV_8UC3, const_cast<std::uint8_t*>(image.rgb.data()));
    cv::Mat grey;
    cv::cvtColor(rgb, grey, cv::COLOR_RGB2GRAY);
    sift->detectAndCompute(grey, cv::noArray(), keypoints[k], descriptors[k]);
    EXPECT_GE(keypoints[k].size(), kMinSiftKeypoints) << plan.shots[k].name;
  }
  cv::BFMatcher matcher(cv::NORM_L2);
  std::vector<std::vector<cv::DMatch>> knn;
  matcher.knnMatch(descriptors[0], descriptors[1], knn, 2);
  std::vector<cv::Point2f> a, b;
  for (const auto& m : knn) {
    if (m.size() == 2 && m[0].distance < 0.8f * m[1].distance) {
      a.push_back(keypoints[0][m[0].queryIdx].pt);
      b.push_back(keypoints[1][m[0].trainIdx].pt);
    }
  }
  ASSERT_GE(a.size(), 8u);
  std::vector<std::uint8_t> inlier;
  cv::findFundamentalMat(a, b, cv::FM_RANSAC, 1.0, 0.999, inlier);
  const int inliers = static_cast<int>(std::count(inlier.begin(), inlier.end(), 1));
  EXPECT_GE(inliers, kMinInliers);
  std::printf("SIFT at 1600 px: %zu and %zu keypoints, %zu ratio matches, %d F-inliers\n",
              keypoints[0].size(), keypoints[1].size(), a.size(), inliers);
}

TEST(FaceRenderTest, SameSeedSameImage) {
  const Fixture& f = Small();
  const RgbImage a = RenderFaceImage(f.scene, f.plan.camera, f.plan.shots[2], f.capture, 3);
  const RgbImage b = RenderFaceImage(f.scene, f.plan.camera, f.plan.shots[2], f.capture, 3);
  EXPECT_EQ(a.rgb, b.rgb);
}

TEST(FaceCaptureTest, PlanFollowsTheCaptureDesign) {
  const Fixture& f = Small();
  ASSERT_EQ(f.plan.shots.size(), 12u);  // 2 stations x 3 x 2
  EXPECT_GE(f.plan.overlap_horizontal, 0.3);
  EXPECT_GE(f.plan.overlap_vertical, 0.3);
  // Stations 1.75 m apart along the axis, cameras looking along the axis (north) within jitter.
  const Eigen::Vector3d c1 = geometry::CameraCenterInWorld(f.plan.shots[0].cam_from_world);
  const Eigen::Vector3d c2 = geometry::CameraCenterInWorld(f.plan.shots[6].cam_from_world);
  EXPECT_NEAR(c1.y() - c2.y(), 1.75, 0.1);
  for (const FaceShot& s : f.plan.shots) {
    const Eigen::Vector3d view = s.cam_from_world.rotation.inverse() * Eigen::Vector3d::UnitZ();
    EXPECT_GT(view.y(), std::cos(3.0 * M_PI / 180));
  }
  FaceCaptureOptions bad;
  bad.cols = 0;
  EXPECT_THROW(PlanFaceCapture(SceneOptions(), bad, 1), tk::UsageError);
}

TEST(FaceCaptureTest, ConvergentViewsTurnTowardTheMiddle) {
  // Default seed and options but the turn: the same cameras (positions), each view turned by
  // the angle (within the jitter) toward the middle of the station's grid.
  const Fixture& f = Small();
  FaceCaptureOptions capture = f.capture;
  capture.convergent_deg = 15.0;
  const FaceCapturePlan plan = PlanFaceCapture(SceneOptions(), capture, 5);
  ASSERT_EQ(plan.shots.size(), f.plan.shots.size());
  constexpr double kJitterDeg = 1.0 * 1.8;  // three random turns of up to 1 deg
  for (std::size_t k = 0; k < plan.shots.size(); ++k) {
    const Eigen::Vector3d c = geometry::CameraCenterInWorld(plan.shots[k].cam_from_world);
    const Eigen::Vector3d c0 = geometry::CameraCenterInWorld(f.plan.shots[k].cam_from_world);
    EXPECT_LT((c - c0).norm(), 1e-12);
    const Eigen::Vector3d view =
        plan.shots[k].cam_from_world.rotation.inverse() * Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d straight =
        f.plan.shots[k].cam_from_world.rotation.inverse() * Eigen::Vector3d::UnitZ();
    EXPECT_NEAR(std::acos(std::clamp(view.dot(straight), -1.0, 1.0)) * 180 / M_PI, 15.0,
                kJitterDeg);
    // Toward the middle: the turned view moves against the camera's offset from the grid's
    // centre (x across the face, z up; the middle at x = 0, z = half the height).
    const Eigen::Vector3d offset(c.x(), 0.0, c.z() - 0.5 * SceneOptions().height_m);
    EXPECT_LT((view - straight).dot(offset), 0.0) << plan.shots[k].name;
  }
  FaceCaptureOptions bad;
  bad.convergent_deg = 45;
  EXPECT_THROW(PlanFaceCapture(SceneOptions(), bad, 1), tk::UsageError);
}

}  // namespace
}  // namespace tk::synth
