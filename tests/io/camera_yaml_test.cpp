#include "tk/io/camera_yaml.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/core.hpp>

#include "tk/core/error.hpp"
#include "tk/testing/temp_dir.hpp"

namespace tk::io {
namespace {

using tk::testing::TempDir;
using tk::testing::WriteBytes;

CameraIntrinsicsFile FullExample() {
  CameraIntrinsicsFile f;
  f.calibration_time = "Mon Dec 14 02:00:00 2026";
  f.nr_of_frames = 3;
  f.image_width = 4000;
  f.image_height = 3000;
  f.board_width = 9;
  f.board_height = 6;
  f.square_size = 0.025;
  f.flags = 0x4000;
  f.camera_matrix << 3201.123456789012, 0, 1999.8765432101234, 0, 3199.1, 1500.3, 0, 0, 1;
  f.distortion_coefficients.resize(5);
  f.distortion_coefficients << -0.1234567890123, 0.0456, 1.0e-4, -2.5e-4, 0.0078;
  f.avg_reprojection_error = 0.1834;
  f.per_view_reprojection_errors = {0.17, 0.19, 1.0 / 3.0};
  f.extrinsic_parameters.resize(3, 6);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 6; ++c) f.extrinsic_parameters(r, c) = 0.1 * r - 0.37 * c + 1.0 / 7.0;
  }
  return f;
}

void ExpectSame(const CameraIntrinsicsFile& a, const CameraIntrinsicsFile& b) {
  EXPECT_EQ(a.calibration_time, b.calibration_time);
  EXPECT_EQ(a.nr_of_frames, b.nr_of_frames);
  EXPECT_EQ(a.image_width, b.image_width);
  EXPECT_EQ(a.image_height, b.image_height);
  EXPECT_EQ(a.board_width, b.board_width);
  EXPECT_EQ(a.board_height, b.board_height);
  EXPECT_EQ(a.square_size, b.square_size);
  EXPECT_EQ(a.flags, b.flags);
  // OpenCV writes doubles with 17 significant digits: the round trip is exact.
  EXPECT_EQ(a.camera_matrix, b.camera_matrix);
  EXPECT_EQ(a.distortion_coefficients, b.distortion_coefficients);
  EXPECT_EQ(a.avg_reprojection_error, b.avg_reprojection_error);
  EXPECT_EQ(a.per_view_reprojection_errors, b.per_view_reprojection_errors);
  EXPECT_EQ(a.extrinsic_parameters, b.extrinsic_parameters);
}

std::string ErrorOf(const std::filesystem::path& path) {
  try {
    ReadCameraYaml(path);
  } catch (const tk::Error& e) {
    return e.what();
  }
  return "";
}

TEST(CameraYaml, RoundTripYamlJsonXml) {
  TempDir dir;
  for (const std::string name : {"cam.yaml", "cam.yml", "cam.json", "cam.xml"}) {
    SCOPED_TRACE(name);
    WriteCameraYaml(dir / name, FullExample());
    ExpectSame(ReadCameraYaml(dir / name), FullExample());
  }
  // The JSON really is JSON and the YAML really is YAML.
  EXPECT_EQ(tk::testing::ReadBytes(dir / "cam.json").front(), '{');
  EXPECT_EQ(tk::testing::ReadBytes(dir / "cam.yaml").rfind("%YAML", 0), 0u);
}

TEST(CameraYaml, MinimalFileOmitsOptionalKeys) {
  TempDir dir;
  CameraIntrinsicsFile minimal;
  minimal.image_width = 640;
  minimal.image_height = 480;
  minimal.camera_matrix << 500, 0, 319.5, 0, 500, 239.5, 0, 0, 1;
  WriteCameraYaml(dir / "min.yaml", minimal);
  const std::string text = tk::testing::ReadBytes(dir / "min.yaml");
  EXPECT_EQ(text.find("calibration_time"), std::string::npos);
  EXPECT_EQ(text.find("avg_reprojection_error"), std::string::npos);
  EXPECT_EQ(text.find("extrinsic_parameters"), std::string::npos);
  ExpectSame(ReadCameraYaml(dir / "min.yaml"), minimal);
}

// The layout OpenCV's calibration sample writes (floats for the per-view errors, 5x1
// distortion, a comment line), written here by hand.
TEST(CameraYaml, ReadsTheOpenCVSampleLayout) {
  TempDir dir;
  WriteBytes(dir / "sample.yml",
             "%YAML:1.0\n"
             "---\n"
             "calibration_time: \"Thu 01 Jan 2026 10:00:00 UTC\"\n"
             "nr_of_frames: 2\n"
             "image_width: 640\n"
             "image_height: 480\n"
             "board_width: 9\n"
             "board_height: 6\n"
             "square_size: 1.\n"
             "# flags: +fix_aspectRatio\n"
             "flags: 2\n"
             "camera_matrix: !!opencv-matrix\n"
             "   rows: 3\n"
             "   cols: 3\n"
             "   dt: d\n"
             "   data: [ 5.3591573396163199e+02, 0., 3.4228315473308373e+02, 0.,\n"
             "       5.3591573396163199e+02, 2.3557082909788173e+02, 0., 0., 1. ]\n"
             "distortion_coefficients: !!opencv-matrix\n"
             "   rows: 5\n"
             "   cols: 1\n"
             "   dt: d\n"
             "   data: [ -2.6637260909660682e-01, -3.8588898922304653e-02,\n"
             "       1.7831947042852964e-03, -2.8122100441115472e-04,\n"
             "       2.3839153080878486e-01 ]\n"
             "avg_reprojection_error: 3.9259098975581971e-01\n"
             "per_view_reprojection_errors: !!opencv-matrix\n"
             "   rows: 2\n"
             "   cols: 1\n"
             "   dt: f\n"
             "   data: [ 1.92965463e-01, 1.18204013e-01 ]\n"
             "extrinsic_parameters: !!opencv-matrix\n"
             "   rows: 2\n"
             "   cols: 6\n"
             "   dt: d\n"
             "   data: [ 1.6, 1.8, -0.12, -3.5, -2.3, 1.2e+01,\n"
             "       -0.15, 1.1, 0.17, 0.22, -3.4, 1.4e+01 ]\n");
  const CameraIntrinsicsFile f = ReadCameraYaml(dir / "sample.yml");
  EXPECT_EQ(f.calibration_time, "Thu 01 Jan 2026 10:00:00 UTC");
  EXPECT_EQ(f.nr_of_frames, 2);
  EXPECT_EQ(f.image_width, 640);
  EXPECT_EQ(f.board_height, 6);
  EXPECT_EQ(f.square_size, 1.0);
  EXPECT_EQ(f.flags, 2);
  EXPECT_EQ(f.camera_matrix(0, 2), 3.4228315473308373e+02);
  ASSERT_EQ(f.distortion_coefficients.size(), 5);
  EXPECT_EQ(f.distortion_coefficients(4), 2.3839153080878486e-01);
  EXPECT_EQ(f.avg_reprojection_error, 3.9259098975581971e-01);
  ASSERT_EQ(f.per_view_reprojection_errors.size(), 2u);
  EXPECT_EQ(f.per_view_reprojection_errors[1], static_cast<double>(1.18204013e-01f));
  ASSERT_EQ(f.extrinsic_parameters.rows(), 2);
  EXPECT_EQ(f.extrinsic_parameters(1, 5), 14.0);

  // k3 != 0: FULL_OPENCV, principal point shifted into COLMAP's convention.
  const geometry::Camera camera = CameraFromIntrinsics(f);
  EXPECT_EQ(camera.model, geometry::CameraModel::kFullOpenCV);
  EXPECT_EQ(camera.PrincipalPointX(), 3.4228315473308373e+02 + 0.5);
  EXPECT_EQ(camera.params[8], 2.3839153080878486e-01);
}

TEST(CameraYaml, ReadsWhatOpenCVFileStorageWrites) {
  TempDir dir;
  const std::string path = (dir / "cv.yaml").string();
  {
    cv::FileStorage fs(path, cv::FileStorage::WRITE);
    fs << "image_width" << 1280 << "image_height" << 720;
    fs << "camera_matrix" << (cv::Mat_<double>(3, 3) << 900, 0, 639.5, 0, 901, 359.5, 0, 0, 1);
    fs << "distortion_coefficients" << (cv::Mat_<double>(1, 4) << 0.1, -0.01, 0.001, 0.002);
    fs << "per_view_reprojection_errors" << std::vector<float>{0.25f, 0.5f};
  }
  const CameraIntrinsicsFile f = ReadCameraYaml(path);
  EXPECT_EQ(f.camera_matrix(1, 1), 901);
  EXPECT_EQ(f.distortion_coefficients.size(), 4);
  EXPECT_EQ(f.per_view_reprojection_errors, (std::vector<double>{0.25, 0.5}));
  const geometry::Camera camera = CameraFromIntrinsics(f);
  EXPECT_EQ(camera.model, geometry::CameraModel::kOpenCV);
  EXPECT_EQ(camera.params, (std::vector<double>{900, 901, 640, 360, 0.1, -0.01, 0.001, 0.002}));

  // And OpenCV reads ours.
  WriteCameraYaml(dir / "ours.yaml", FullExample());
  cv::FileStorage in((dir / "ours.yaml").string(), cv::FileStorage::READ);
  cv::Mat k;
  in["camera_matrix"] >> k;
  EXPECT_EQ(k.at<double>(0, 2), FullExample().camera_matrix(0, 2));
  EXPECT_EQ(static_cast<int>(in["image_height"]), 3000);
}

TEST(CameraYaml, CameraConversionRoundTrip) {
  const geometry::Camera camera{geometry::CameraModel::kFullOpenCV,
                                4000,
                                3000,
                                {3200, 3190, 2000.5, 1500.5, -0.1, 0.02, 1e-4, 2e-4, 0.003,
                                 0.01, 0.002, 0.0001}};
  const CameraIntrinsicsFile f = IntrinsicsFromCamera(camera);
  EXPECT_EQ(f.camera_matrix(0, 2), 2000.0);
  EXPECT_EQ(f.distortion_coefficients.size(), 8);
  const geometry::Camera back = CameraFromIntrinsics(f);
  EXPECT_EQ(back.model, camera.model);
  EXPECT_EQ(back.params, camera.params);
  EXPECT_EQ(back.width, 4000);
}

TEST(CameraYaml, BadInputsNameTheFileAndKey) {
  TempDir dir;
  EXPECT_NE(ErrorOf(dir / "missing.yaml").find("missing.yaml"), std::string::npos);

  WriteBytes(dir / "empty.yaml", "");
  EXPECT_NE(ErrorOf(dir / "empty.yaml").find("empty"), std::string::npos);

  WriteBytes(dir / "garbage.yaml", std::string("\x01\x02\xff\xfe binary {{{ [[[", 18));
  EXPECT_NE(ErrorOf(dir / "garbage.yaml").find("garbage.yaml"), std::string::npos);

  WriteBytes(dir / "text.yaml", "this is not a camera file\n");
  EXPECT_NE(ErrorOf(dir / "text.yaml").find("text.yaml"), std::string::npos);

  const std::string good_k =
      "camera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
      "   data: [ 500., 0., 320., 0., 500., 240., 0., 0., 1. ]\n";
  const std::string good_d =
      "distortion_coefficients: !!opencv-matrix\n   rows: 5\n   cols: 1\n   dt: d\n"
      "   data: [ 0., 0., 0., 0., 0. ]\n";
  const std::string size = "image_width: 640\nimage_height: 480\n";

  WriteBytes(dir / "good.yaml", "%YAML:1.0\n---\n" + size + good_k + good_d);
  EXPECT_NO_THROW(ReadCameraYaml(dir / "good.yaml"));

  WriteBytes(dir / "no_k.yaml", "%YAML:1.0\n---\n" + size + good_d);
  const std::string no_k = ErrorOf(dir / "no_k.yaml");
  EXPECT_NE(no_k.find("no_k.yaml"), std::string::npos);
  EXPECT_NE(no_k.find("camera_matrix"), std::string::npos);

  WriteBytes(dir / "no_width.yaml", "%YAML:1.0\n---\nimage_height: 480\n" + good_k + good_d);
  EXPECT_NE(ErrorOf(dir / "no_width.yaml").find("image_width"), std::string::npos);

  WriteBytes(dir / "k23.yaml", "%YAML:1.0\n---\n" + size +
                                   "camera_matrix: !!opencv-matrix\n   rows: 2\n   cols: 3\n"
                                   "   dt: d\n   data: [ 500., 0., 320., 0., 500., 240. ]\n" +
                                   good_d);
  EXPECT_NE(ErrorOf(dir / "k23.yaml").find("3x3"), std::string::npos);

  WriteBytes(dir / "nan.yaml", "%YAML:1.0\n---\n" + size +
                                   "camera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n"
                                   "   dt: d\n   data: [ .Nan, 0., 320., 0., 500., 240., 0., 0., 1. ]\n" +
                                   good_d);
  const std::string nan = ErrorOf(dir / "nan.yaml");
  EXPECT_NE(nan.find("camera_matrix"), std::string::npos);
  EXPECT_NE(nan.find("NaN"), std::string::npos);

  WriteBytes(dir / "d3.yaml", "%YAML:1.0\n---\n" + size + good_k +
                                  "distortion_coefficients: !!opencv-matrix\n   rows: 3\n"
                                  "   cols: 1\n   dt: d\n   data: [ 0., 0., 0. ]\n");
  EXPECT_NE(ErrorOf(dir / "d3.yaml").find("distortion_coefficients"), std::string::npos);

  WriteBytes(dir / "string_width.yaml",
             "%YAML:1.0\n---\nimage_width: wide\nimage_height: 480\n" + good_k + good_d);
  EXPECT_NE(ErrorOf(dir / "string_width.yaml").find("image_width"), std::string::npos);

  WriteBytes(dir / "k_scalar.yaml", "%YAML:1.0\n---\n" + size + "camera_matrix: 5\n" + good_d);
  EXPECT_NE(ErrorOf(dir / "k_scalar.yaml").find("camera_matrix"), std::string::npos);

  // A corrupt shape must not make OpenCV allocate it (rows x cols doubles) before the data
  // count is checked: 100000 x 100000 would be 80 GB.
  WriteBytes(dir / "huge.yaml", "%YAML:1.0\n---\n" + size +
                                    "camera_matrix: !!opencv-matrix\n   rows: 100000\n"
                                    "   cols: 100000\n   dt: d\n"
                                    "   data: [ 500., 0., 320., 0., 500., 240., 0., 0., 1. ]\n" +
                                    good_d);
  const std::string huge = ErrorOf(dir / "huge.yaml");
  EXPECT_NE(huge.find("camera_matrix"), std::string::npos) << huge;
  EXPECT_NE(huge.find("9 values"), std::string::npos) << huge;

  WriteBytes(dir / "bad.json", "{ \"image_width\": 640, ");
  EXPECT_NE(ErrorOf(dir / "bad.json").find("bad.json"), std::string::npos);
}

TEST(CameraYaml, WriteIsAtomicAndValidated) {
  TempDir dir;
  WriteCameraYaml(dir / "cam.yaml", FullExample());
  const std::string before = tk::testing::ReadBytes(dir / "cam.yaml");
  CameraIntrinsicsFile bad = FullExample();
  bad.camera_matrix(0, 0) = std::nan("");
  EXPECT_THROW(WriteCameraYaml(dir / "cam.yaml", bad), tk::Error);
  EXPECT_EQ(tk::testing::ReadBytes(dir / "cam.yaml"), before);
  EXPECT_THROW(WriteCameraYaml(dir / "cam.txt", FullExample()), tk::Error);
  EXPECT_THROW(WriteCameraYaml(dir / "no_such_dir" / "cam.yaml", FullExample()), tk::Error);
  // Nothing but the one file is left behind.
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir.path())) {
    (void)entry;
    ++files;
  }
  EXPECT_EQ(files, 1);
}

}  // namespace
}  // namespace tk::io
