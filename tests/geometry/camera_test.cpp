#include "tk/geometry/camera.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "tk/core/error.hpp"

namespace tk::geometry {
namespace {

// Round trips go through a damped Newton inversion that stops below 1e-10 px (camera.hpp);
// 1e-9 px leaves a margin for the forward evaluation's rounding at ~4000 px coordinates.
constexpr double kRoundTripTolerancePx = 1e-9;
// Hand-computed values are exact decimals; doubles agree to a few ulp of the pixel value.
constexpr double kHandTolerancePx = 1e-9;
// The brief: our distortion matches cv::projectPoints to 1e-9 px (the formulas are the same,
// only the order of floating-point operations differs).
constexpr double kOpenCVTolerancePx = 1e-9;

std::vector<Camera> RealisticCameras() {
  const int w = 4000, h = 3000;
  std::vector<Camera> cameras;
  cameras.push_back({CameraModel::kSimplePinhole, w, h, {3200, 2001.5, 1499.25}});
  cameras.push_back({CameraModel::kPinhole, w, h, {3200, 3180, 2001.5, 1499.25}});
  cameras.push_back({CameraModel::kSimpleRadial, w, h, {3200, 2001.5, 1499.25, -0.08}});
  cameras.push_back({CameraModel::kRadial, w, h, {3200, 2001.5, 1499.25, -0.1, 0.02}});
  cameras.push_back(
      {CameraModel::kOpenCV, w, h, {3200, 3180, 2001.5, 1499.25, -0.12, 0.03, 4e-4, -7e-4}});
  cameras.push_back({CameraModel::kFullOpenCV,
                     w,
                     h,
                     {3200, 3180, 2001.5, 1499.25, -0.12, 0.03, 4e-4, -7e-4, 0.01, 0.02, -0.004,
                      0.001}});
  return cameras;
}

TEST(CameraModel, NamesIdsAndParameterCounts) {
  struct Expected {
    CameraModel model;
    const char* name;
    int id;
    std::size_t num_params;
  };
  const Expected expected[] = {
      {CameraModel::kSimplePinhole, "SIMPLE_PINHOLE", 0, 3},
      {CameraModel::kPinhole, "PINHOLE", 1, 4},
      {CameraModel::kSimpleRadial, "SIMPLE_RADIAL", 2, 4},
      {CameraModel::kRadial, "RADIAL", 3, 5},
      {CameraModel::kOpenCV, "OPENCV", 4, 8},
      {CameraModel::kFullOpenCV, "FULL_OPENCV", 6, 12},
  };
  for (const Expected& e : expected) {
    EXPECT_STREQ(CameraModelName(e.model), e.name);
    EXPECT_EQ(CameraModelFromName(e.name), e.model);
    EXPECT_EQ(CameraModelId(e.model), e.id);
    EXPECT_EQ(CameraModelFromId(e.id), e.model);
    EXPECT_EQ(NumParams(e.model), e.num_params);
  }
  EXPECT_THROW(CameraModelFromName("OPENCV_FISHEYE"), tk::Error);
  EXPECT_THROW(CameraModelFromName("opencv"), tk::Error);
  EXPECT_THROW(CameraModelFromId(5), tk::Error);
  EXPECT_THROW(CameraModelFromId(-1), tk::Error);
}

TEST(Camera, AccessorsAndCreate) {
  Camera camera = Camera::Create(CameraModel::kOpenCV, 1000, 640, 480);
  ASSERT_EQ(camera.params.size(), 8u);
  EXPECT_EQ(camera.FocalLengthX(), 1000);
  EXPECT_EQ(camera.FocalLengthY(), 1000);
  EXPECT_EQ(camera.PrincipalPointX(), 320);
  EXPECT_EQ(camera.PrincipalPointY(), 240);
  EXPECT_FALSE(camera.HasDistortion());
  camera.params[5] = 0.1;
  EXPECT_TRUE(camera.HasDistortion());
  camera.SetFocalLength(900, 910);
  EXPECT_EQ(camera.FocalLengthY(), 910);

  Camera simple = Camera::Create(CameraModel::kSimpleRadial, 800, 100, 50);
  simple.SetFocalLength(700, 900);
  EXPECT_EQ(simple.FocalLengthX(), 800);
  EXPECT_EQ(simple.PrincipalPointX(), 50);
  EXPECT_EQ(simple.PrincipalPointY(), 25);
  const Eigen::Matrix3d k = simple.CalibrationMatrix();
  EXPECT_EQ(k(0, 0), 800);
  EXPECT_EQ(k(1, 2), 25);
  EXPECT_EQ(k(2, 2), 1);
}

TEST(Camera, KnownValuesByHand) {
  // SIMPLE_RADIAL: r2 = 0.13, factor 1 + 0.1 * 0.13 = 1.013.
  const Camera simple_radial{CameraModel::kSimpleRadial, 100, 80, {100, 50, 40, 0.1}};
  const Eigen::Vector2d a = simple_radial.ImgFromCam({0.3, -0.2});
  EXPECT_NEAR(a.x(), 80.39, kHandTolerancePx);
  EXPECT_NEAR(a.y(), 19.74, kHandTolerancePx);

  // OPENCV at (0.2, 0.1): r2 = 0.05, radial part -0.009875,
  // du = -0.001975 + 0.00004 - 0.00026 = -0.002195, dv = -0.0009875 - 0.00008 + 0.00007.
  const Camera opencv{CameraModel::kOpenCV, 640, 480,
                      {500, 510, 320, 240, -0.2, 0.05, 0.001, -0.002}};
  const Eigen::Vector2d b = opencv.ImgFromCam({0.2, 0.1});
  EXPECT_NEAR(b.x(), 500 * 0.197805 + 320, kHandTolerancePx);
  EXPECT_NEAR(b.y(), 510 * 0.0990025 + 240, kHandTolerancePx);

  // FULL_OPENCV with only k4 = 1: radial = 1 / (1 + r2) at r2 = 0.25 -> 0.8.
  const Camera rational{CameraModel::kFullOpenCV, 640, 480,
                        {100, 100, 0, 0, 0, 0, 0, 0, 0, 1.0, 0, 0}};
  const Eigen::Vector2d c = rational.ImgFromCam({0.3, 0.4});
  EXPECT_NEAR(c.x(), 100 * 0.3 * 0.8, kHandTolerancePx);
  EXPECT_NEAR(c.y(), 100 * 0.4 * 0.8, kHandTolerancePx);

  // Pinholes.
  const Camera pinhole{CameraModel::kPinhole, 10, 10, {10, 20, 5, 6}};
  EXPECT_EQ(pinhole.ImgFromCam({1, 1}), Eigen::Vector2d(15, 26));
  EXPECT_EQ(pinhole.CamFromImg({15, 26}), Eigen::Vector2d(1, 1));
}

TEST(Camera, RoundTripsOverTheWholeImageForEveryModel) {
  for (const Camera& camera : RealisticCameras()) {
    SCOPED_TRACE(CameraModelName(camera.model));
    double worst = 0.0;
    for (int y = 0; y <= camera.height; y += 100) {
      for (int x = 0; x <= camera.width; x += 100) {
        const Eigen::Vector2d pixel(x, y);
        const Eigen::Vector2d normalized = camera.CamFromImg(pixel);
        worst = std::max(worst, (camera.ImgFromCam(normalized) - pixel).norm());
        // And the other way round, from the normalised side.
        const Eigen::Vector2d back = camera.CamFromImg(camera.ImgFromCam(normalized));
        EXPECT_LT((back - normalized).norm() * camera.MeanFocalLength(), kRoundTripTolerancePx);
      }
    }
    EXPECT_LT(worst, kRoundTripTolerancePx);
  }
}

TEST(Camera, MatchesOpenCVProjectPoints) {
  std::vector<Camera> cameras = RealisticCameras();
  // A strongly distorted rational lens as well, to exercise every term.
  cameras.push_back({CameraModel::kFullOpenCV,
                     1280,
                     960,
                     {700, 705, 640.5, 480.25, 0.4, -0.3, 0.002, 0.001, 0.1, 0.6, -0.2, 0.05}});
  for (const Camera& camera : cameras) {
    SCOPED_TRACE(CameraModelName(camera.model));
    const OpenCVCalibration calibration = camera.ToOpenCV();
    cv::Mat k(3, 3, CV_64F);
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) k.at<double>(r, c) = calibration.camera_matrix(r, c);
    }
    cv::Mat dist(1, static_cast<int>(calibration.distortion.size()), CV_64F);
    for (int i = 0; i < dist.cols; ++i) dist.at<double>(0, i) = calibration.distortion(i);
    std::vector<cv::Point3d> points;
    std::vector<Eigen::Vector2d> normalized;
    for (double v = -0.45; v <= 0.45; v += 0.05) {
      for (double u = -0.6; u <= 0.6; u += 0.05) {
        points.emplace_back(u, v, 1.0);
        normalized.emplace_back(u, v);
      }
    }
    std::vector<cv::Point2d> projected;
    cv::projectPoints(points, cv::Mat::zeros(3, 1, CV_64F), cv::Mat::zeros(3, 1, CV_64F), k, dist,
                      projected);
    ASSERT_EQ(projected.size(), normalized.size());
    for (std::size_t i = 0; i < projected.size(); ++i) {
      const Eigen::Vector2d ours = OpenCVFromColmapPixel(camera.ImgFromCam(normalized[i]));
      EXPECT_NEAR(ours.x(), projected[i].x, kOpenCVTolerancePx);
      EXPECT_NEAR(ours.y(), projected[i].y, kOpenCVTolerancePx);
    }
  }
}

TEST(Camera, OpenCVConversionShiftsThePrincipalPointByHalfAPixel) {
  const Camera opencv{CameraModel::kOpenCV, 640, 480, {500, 510, 320, 240, -0.2, 0.05, 1e-3, 2e-3}};
  const OpenCVCalibration calibration = opencv.ToOpenCV();
  EXPECT_EQ(calibration.camera_matrix(0, 2), 319.5);
  EXPECT_EQ(calibration.camera_matrix(1, 2), 239.5);
  ASSERT_EQ(calibration.distortion.size(), 5);
  EXPECT_EQ(calibration.distortion(3), 2e-3);
  EXPECT_EQ(calibration.distortion(4), 0.0);
  const Camera back =
      CameraFromOpenCV(calibration.camera_matrix, calibration.distortion, 640, 480);
  EXPECT_EQ(back.model, CameraModel::kOpenCV);
  EXPECT_EQ(back.params, opencv.params);

  const Camera full = RealisticCameras().back();
  const OpenCVCalibration full_calibration = full.ToOpenCV();
  ASSERT_EQ(full_calibration.distortion.size(), 8);
  const Camera full_back =
      CameraFromOpenCV(full_calibration.camera_matrix, full_calibration.distortion, 4000, 3000);
  EXPECT_EQ(full_back.model, CameraModel::kFullOpenCV);
  EXPECT_EQ(full_back.params, full.params);

  // Five coefficients with k3 != 0 need FULL_OPENCV; none give PINHOLE.
  Eigen::VectorXd five(5);
  five << 0.1, 0.01, 0, 0, 0.001;
  EXPECT_EQ(CameraFromOpenCV(calibration.camera_matrix, five, 640, 480).model,
            CameraModel::kFullOpenCV);
  EXPECT_EQ(CameraFromOpenCV(calibration.camera_matrix, Eigen::VectorXd(), 640, 480).model,
            CameraModel::kPinhole);
  // Unsupported terms and malformed K are errors.
  Eigen::VectorXd twelve = Eigen::VectorXd::Zero(12);
  twelve(9) = 1e-3;
  EXPECT_THROW(CameraFromOpenCV(calibration.camera_matrix, twelve, 640, 480), tk::Error);
  EXPECT_THROW(CameraFromOpenCV(calibration.camera_matrix, Eigen::VectorXd::Zero(3), 640, 480),
               tk::Error);
  Eigen::Matrix3d skewed = calibration.camera_matrix;
  skewed(0, 1) = 0.5;
  EXPECT_THROW(CameraFromOpenCV(skewed, five, 640, 480), tk::Error);
  Eigen::VectorXd nan_coefficients = five;
  nan_coefficients(1) = std::nan("");
  EXPECT_THROW(CameraFromOpenCV(calibration.camera_matrix, nan_coefficients, 640, 480),
               tk::Error);
}

TEST(Camera, UndistortionFailsBeyondTheFold) {
  // x_d = u (1 - 0.5 r^2) peaks at r^2 = 2/3, r_d = 0.544: a pixel at r_d = 0.8 has no preimage.
  const Camera barrel{CameraModel::kSimpleRadial, 1000, 1000, {500, 500, 500, -0.5}};
  EXPECT_FALSE(barrel.TryCamFromImg({500 + 0.8 * 500, 500}).has_value());
  EXPECT_THROW(barrel.CamFromImg({500 + 0.8 * 500, 500}), tk::Error);
  EXPECT_TRUE(barrel.TryCamFromImg({500 + 0.5 * 500, 500}).has_value());
  EXPECT_FALSE(barrel.TryCamFromImg({std::nan(""), 500}).has_value());
}

TEST(Camera, ValidateNamesTheProblem) {
  Camera camera = Camera::Create(CameraModel::kRadial, 1000, 640, 480);
  EXPECT_NO_THROW(camera.Validate("cam.yaml"));
  Camera wrong_count = camera;
  wrong_count.params.pop_back();
  try {
    wrong_count.Validate("cam.yaml");
    FAIL();
  } catch (const tk::Error& e) {
    EXPECT_NE(std::string(e.what()).find("cam.yaml"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("RADIAL"), std::string::npos);
  }
  Camera nan_param = camera;
  nan_param.params[3] = std::nan("");
  EXPECT_THROW(nan_param.Validate("x"), tk::Error);
  Camera zero_size = camera;
  zero_size.width = 0;
  EXPECT_THROW(zero_size.Validate("x"), tk::Error);
  Camera negative_focal = camera;
  negative_focal.params[0] = -1;
  EXPECT_THROW(negative_focal.Validate("x"), tk::Error);
}

TEST(Camera, ProjectPoint) {
  const Camera camera{CameraModel::kPinhole, 640, 480, {500, 500, 320, 240}};
  // Camera 5 m behind the world origin along -z, looking along +z.
  const Rigid3d cam_from_world(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, 5));
  const std::optional<Eigen::Vector2d> pixel =
      ProjectPoint(camera, cam_from_world, Eigen::Vector3d(1, -0.5, 0));
  ASSERT_TRUE(pixel.has_value());
  EXPECT_NEAR(pixel->x(), 320 + 500 * 0.2, kHandTolerancePx);
  EXPECT_NEAR(pixel->y(), 240 - 500 * 0.1, kHandTolerancePx);
  EXPECT_FALSE(ProjectPoint(camera, cam_from_world, Eigen::Vector3d(0, 0, -6)).has_value());
}

TEST(PixelConvention, HalfPixelShift) {
  EXPECT_EQ(ColmapFromOpenCVPixel({0, 0}), Eigen::Vector2d(0.5, 0.5));
  EXPECT_EQ(OpenCVFromColmapPixel({0.5, 10.5}), Eigen::Vector2d(0, 10));
}

}  // namespace
}  // namespace tk::geometry
