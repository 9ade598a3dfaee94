// Unit tests of the printed-target detector (tk/photo/marker_detect.hpp): ArUco markers rendered
// under known poses, the detected centres against the projected true centre.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/aruco/dictionary.hpp>
#include <opencv2/core.hpp>
#include <vector>

#include "tk/core/random.hpp"
#include "tk/io/aruco_dictionary.hpp"
#include "tk/photo/marker_detect.hpp"

namespace {

constexpr int kWidthPx = 640, kHeightPx = 480;
constexpr double kFocalPx = 630.0;  // about the default `synth face` camera's
constexpr int kSupersampling = 8;   // per pixel and axis: the sensor integrates over the pixel
constexpr double kNoiseDn = 2.0;    // as `synth face` renders
constexpr double kBlack = 20.0, kWhite = 210.0;
// The bar: 0.2 px median. sfm triangulates the centres with its camera poses, which the rendered
// face tests bring to 0.26-0.42 px mean reprojection error; a centre within 0.2 px adds less than
// that. At the default face capture's 2.2-4.0 m and ~630 px focal length 0.2 px is 0.7-1.3 mm on
// the face, a tenth of the 0.5 % scale bar bar on the 2.4 m bar between targets 1 and 2 (12 mm).
// It is also the accuracy the sfm e2e bars were first met with (the centroid detector on the
// coded targets, 0.13-0.17 px from the true centres).
constexpr double kMaxMedianCentreErrorPx = 0.2;

struct Pose {
  double module_px = 4.0;  // one module's side in pixels when the marker faces the camera
  double tilt_deg = 0.0;   // about the image's vertical axis, then
  double roll_deg = 0.0;   // about the optical axis
  Eigen::Vector2d offset_px = Eigen::Vector2d::Zero();  // of the centre from the image centre
};

struct Rendered {
  std::vector<std::uint8_t> grey;
  Eigen::Vector2d centre;  // the true centre, COLMAP convention (top-left pixel centre 0.5, 0.5)
};

// Marker `id` of `dictionary` (drawn by cv::aruco at one pixel per module, border included),
// printed on a white sheet one module wider on every side, on a plane seen by a pinhole camera
// as `pose` says, in front of a textured grey background; `rng` adds the sensor noise.
Rendered Render(const tk::io::ArucoDictionary& dictionary, int id, const Pose& pose,
                tk::core::Rng& rng) {
  const int n = dictionary.bits + 2;
  cv::Mat modules;
  cv::aruco::getPredefinedDictionary(dictionary.opencv_id)->drawMarker(id, n, modules, 1);
  // Plane coordinates in modules, the marker spanning [-n/2, n/2]^2 (x right, y down as
  // printed); at 1 m from the camera a module is module_px / f metres.
  const double module_m = pose.module_px / kFocalPx;
  const Eigen::Matrix3d R =
      (Eigen::AngleAxisd(pose.roll_deg * M_PI / 180, Eigen::Vector3d::UnitZ()) *
       Eigen::AngleAxisd(pose.tilt_deg * M_PI / 180, Eigen::Vector3d::UnitY()))
          .toRotationMatrix();
  const Eigen::Vector2d c0(0.5 * kWidthPx, 0.5 * kHeightPx);
  const Eigen::Vector3d t((pose.offset_px.x()) / kFocalPx, (pose.offset_px.y()) / kFocalPx, 1.0);
  Eigen::Matrix3d K;
  K << kFocalPx, 0, c0.x(), 0, kFocalPx, c0.y(), 0, 0, 1;
  Eigen::Matrix3d H;  // image (COLMAP pixels) from plane (modules)
  H.col(0) = K * R.col(0) * module_m;
  H.col(1) = K * R.col(1) * module_m;
  H.col(2) = K * t;
  const Eigen::Matrix3d plane_from_image = H.inverse();
  const auto value = [&](double u, double v) {
    const Eigen::Vector3d q = plane_from_image * Eigen::Vector3d(u, v, 1.0);
    const double x = q.x() / q.z() + 0.5 * n, y = q.y() / q.z() + 0.5 * n;
    if (x < -1.0 || y < -1.0 || x >= n + 1.0 || y >= n + 1.0) {
      return 120.0 + 25.0 * std::sin(0.11 * u + 0.05 * v) * std::cos(0.07 * v);  // rock-ish
    }
    if (x < 0.0 || y < 0.0 || x >= n || y >= n) return kWhite;
    return modules.at<std::uint8_t>(static_cast<int>(y), static_cast<int>(x)) > 127 ? kWhite
                                                                                     : kBlack;
  };
  // Supersampled inside the sheet's bounding box (the background is smooth).
  Eigen::AlignedBox2d sheet;
  for (double sx : {-1.0, 1.0}) {
    for (double sy : {-1.0, 1.0}) {
      const Eigen::Vector3d p = H * Eigen::Vector3d(sx * (0.5 * n + 1), sy * (0.5 * n + 1), 1.0);
      sheet.extend(p.head<2>() / p.z());
    }
  }
  sheet.min() -= Eigen::Vector2d::Constant(1.0);
  sheet.max() += Eigen::Vector2d::Constant(1.0);
  Rendered out;
  out.grey.resize(static_cast<std::size_t>(kWidthPx) * kHeightPx);
  for (int y = 0; y < kHeightPx; ++y) {
    for (int x = 0; x < kWidthPx; ++x) {
      const int samples = sheet.contains(Eigen::Vector2d(x + 0.5, y + 0.5)) ? kSupersampling : 1;
      double sum = 0.0;
      for (int sy = 0; sy < samples; ++sy) {
        for (int sx = 0; sx < samples; ++sx) {
          sum += value(x + (sx + 0.5) / samples, y + (sy + 0.5) / samples);
        }
      }
      const double v = sum / (samples * samples) + rng.Normal(0.0, kNoiseDn);
      out.grey[static_cast<std::size_t>(y) * kWidthPx + x] =
          static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L));
    }
  }
  const Eigen::Vector3d c = H * Eigen::Vector3d(0, 0, 1);
  out.centre = c.head<2>() / c.z();
  return out;
}

tk::io::ArucoDictionary Dictionary(const char* name) {
  const auto d = tk::io::FindArucoDictionary(name);
  EXPECT_TRUE(d.has_value()) << name;
  return d.value_or(tk::io::ArucoDictionary{});
}

TEST(ArucoMarkerDetector, CentreIsTheProjectedCentreOfTheSquare) {
  const tk::io::ArucoDictionary dictionary = Dictionary("DICT_4X4_50");
  tk::core::Rng rng(7);
  std::vector<double> errors;
  int cases = 0;
  // Module sizes of a 65 mm target (the synth face default) at 800 px seen from 1 to 2.3 m
  // (6.8 px at 1 m, 3.1 px at 2.2 m), from straight on to 40 deg of tilt, at several rolls.
  for (double module_px : {3.0, 4.0, 5.5, 7.0}) {
    for (double tilt : {0.0, 20.0, 40.0}) {
      for (double roll : {0.0, 23.0, 71.0}) {
        const int id = 1 + cases % 8;
        Pose pose;
        pose.module_px = module_px;
        pose.tilt_deg = tilt;
        pose.roll_deg = roll;
        pose.offset_px = Eigen::Vector2d(rng.Uniform(-150, 150), rng.Uniform(-100, 100));
        const Rendered r = Render(dictionary, id, pose, rng);
        const auto found = tk::photo::DetectArucoMarkers(r.grey.data(), kWidthPx, kHeightPx,
                                                         dictionary, "test.png");
        ++cases;
        ASSERT_EQ(found.size(), 1u) << "module " << module_px << " px, tilt " << tilt
                                    << " deg, roll " << roll << " deg";
        EXPECT_EQ(found[0].id, id);
        EXPECT_EQ(found[0].image, "test.png");
        errors.push_back((found[0].centre - r.centre).norm());
        std::printf("module %.1f px, tilt %2.0f deg, roll %2.0f deg: centre error %.3f px\n",
                    module_px, tilt, roll, errors.back());
      }
    }
  }
  std::vector<double> sorted = errors;
  std::sort(sorted.begin(), sorted.end());
  const double median = sorted[sorted.size() / 2];
  std::printf("%d markers: centre error median %.3f px, max %.3f px\n", cases, median,
              sorted.back());
  EXPECT_LT(median, kMaxMedianCentreErrorPx);
}

TEST(ArucoMarkerDetector, WrongDictionaryFindsNothing) {
  tk::core::Rng rng(3);
  Pose pose;
  pose.module_px = 6.0;
  pose.tilt_deg = 15.0;
  const Rendered r = Render(Dictionary("DICT_4X4_50"), 5, pose, rng);
  ASSERT_EQ(tk::photo::DetectArucoMarkers(r.grey.data(), kWidthPx, kHeightPx,
                                          Dictionary("DICT_4X4_50"))
                .size(),
            1u);
  for (const char* other : {"DICT_5X5_50", "DICT_6X6_250", "DICT_7X7_1000", "DICT_ARUCO_ORIGINAL"}) {
    EXPECT_TRUE(
        tk::photo::DetectArucoMarkers(r.grey.data(), kWidthPx, kHeightPx, Dictionary(other))
            .empty())
        << other;
  }
}

}  // namespace
