// Awkward photo sets through the real binaries (match -> sfm -> densify): images of different
// sizes, JPEGs with an EXIF orientation flag, greyscale and 16-bit PNGs, a lone image, the same
// photograph twice, two unconnected scenes in one folder. Each must give a clear message and a
// sensible result, never a crash (docs/match.md and docs/sfm.md, "Awkward inputs").
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "tk/geometry/rigid3.hpp"
#include "tk/io/colmap_database.hpp"
#include "tk/io/colmap_model.hpp"
#include "tk/io/photo_image.hpp"
#include "tk/testing/json.hpp"
#include "tk/testing/run_tool.hpp"
#include "tk/testing/temp_dir.hpp"

namespace {

namespace fs = std::filesystem;
using tk::testing::ReadJson;
using tk::testing::RunTool;
using tk::testing::TempDir;

// The scene: 2 stations x 2 images, 480 x 320 px, PNG (lossless, so re-encodings are exact).
const std::vector<std::string> kSceneNames = {"s1_01.png", "s1_02.png", "s2_01.png", "s2_02.png"};
constexpr int kWidth = 480, kHeight = 320;

class BadPhotos : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    const auto a = RunTool("synth", {"--seed", "5", "-q", "face", "-o", (dir() / "a").string(),
                                     "--stations", "2", "--cols", "2", "--rows", "1", "--width-px",
                                     std::to_string(kWidth), "--format", "png", "--markers", "0"});
    // Another face (other joints, other seed), one station: no match with scene a.
    const auto b = RunTool("synth", {"--seed",      "9",
                                     "-q",          "face",
                                     "-o",          (dir() / "b").string(),
                                     "--stations",  "1",
                                     "--cols",      "2",
                                     "--rows",      "1",
                                     "--width-px",  std::to_string(kWidth),
                                     "--format",    "png",
                                     "--markers",   "0",
                                     "--joint-set", "40/90/0.5",
                                     "--joint-set", "75/250/0.4"});
    synth_ok_ = a.exit_code == 0 && b.exit_code == 0;
    synth_err_ = a.err + b.err;
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  void SetUp() override { ASSERT_TRUE(synth_ok_) << synth_err_; }

  static fs::path dir() { return dir_->path(); }
  static fs::path SceneImage(const std::string& name) { return dir() / "a/images" / name; }
  static std::string Camera() { return (dir() / "a/camera.yml").string(); }

  // A fresh folder `name` holding copies of the scene's images.
  static fs::path CopyScene(const std::string& name) {
    const fs::path out = dir() / name;
    fs::remove_all(out);
    fs::create_directories(out);
    for (const auto& n : kSceneNames) fs::copy_file(SceneImage(n), out / n);
    return out;
  }

  static TempDir* dir_;
  static bool synth_ok_;
  static std::string synth_err_;
};

TempDir* BadPhotos::dir_ = nullptr;
bool BadPhotos::synth_ok_ = false;
std::string BadPhotos::synth_err_;

tk::io::ColmapDatabaseCamera CameraOfImage(const tk::io::ColmapDatabase& db,
                                           const std::string& name) {
  const auto im = db.FindImage(name);
  EXPECT_TRUE(im) << name;
  for (const auto& c : db.ReadCameras()) {
    if (im && c.camera_id == im->camera_id) return c;
  }
  ADD_FAILURE() << "no camera for " << name;
  return {};
}

int KeypointsOf(const nlohmann::json& report, const std::string& name) {
  for (const auto& im : report["results"]["images"]) {
    if (im["image"] == name) return im["keypoints"].get<int>();
  }
  ADD_FAILURE() << name << " not in the match report";
  return -1;
}

// A JPEG of `bgr` with an EXIF block (APP1) right after the start marker holding one tag,
// Orientation = `orientation`, in a little-endian (II) or big-endian (MM) TIFF header.
std::string JpegWithOrientation(const cv::Mat& bgr, int orientation, bool big_endian = false) {
  std::vector<unsigned char> jpeg;
  EXPECT_TRUE(cv::imencode(".jpg", bgr, jpeg, {cv::IMWRITE_JPEG_QUALITY, 95}));
  // Little-endian fields of the given bytes, reversed for MM.
  auto field = [&](std::string little) {
    if (big_endian) std::reverse(little.begin(), little.end());
    return little;
  };
  const std::string tiff = (big_endian ? std::string("MM\0*", 4) : std::string("II*\0", 4)) +
                           field(std::string("\x08\0\0\0", 4)) +  // IFD0 at offset 8
                           field(std::string("\x01\0", 2)) +      // one entry
                           field(std::string("\x12\x01", 2)) +    // tag 0x0112
                           field(std::string("\x03\0", 2)) +      // SHORT
                           field(std::string("\x01\0\0\0", 4)) +  // one value
                           field(std::string(1, static_cast<char>(orientation)) + '\0') +
                           std::string(2, '\0') +  // value padded to 4 bytes
                           std::string(4, '\0');   // no next IFD
  const std::string payload = std::string("Exif\0\0", 6) + tiff;
  const std::size_t length = payload.size() + 2;
  std::string app1 = "\xFF\xE1";
  app1 += static_cast<char>(length >> 8);
  app1 += static_cast<char>(length & 0xFF);
  app1 += payload;
  const std::string bytes(jpeg.begin(), jpeg.end());
  return bytes.substr(0, 2) + app1 + bytes.substr(2);
}

// 1. Different sizes: each size its own camera (as COLMAP), the small image still matched; with
// one --camera for all the differently sized image is refused by name.
TEST_F(BadPhotos, DifferentSizesGetACameraEach) {
  const fs::path images = CopyScene("sizes");
  const cv::Mat full = cv::imread(SceneImage("s2_02.png").string(), cv::IMREAD_COLOR);
  cv::Mat small;
  const int w = kWidth * 3 / 4, h = kHeight * 3 / 4;  // 360 x 240
  cv::resize(full, small, cv::Size(w, h), 0, 0, cv::INTER_AREA);
  ASSERT_TRUE(cv::imwrite((images / "s2_02.png").string(), small));

  const fs::path db_path = dir() / "sizes.db";
  auto r = RunTool("match", {images.string(), "-o", db_path.string(), "-q", "--report",
                             (dir() / "sizes.json").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const tk::io::ColmapDatabase db(db_path, tk::io::ColmapDatabaseMode::kReadOnly);
  EXPECT_EQ(db.NumCameras(), 2u);
  const auto small_cam = CameraOfImage(db, "s2_02.png");
  EXPECT_EQ(small_cam.camera.width, w);
  EXPECT_EQ(small_cam.camera.height, h);
  for (const auto& n : {"s1_01.png", "s1_02.png", "s2_01.png"}) {
    const auto c = CameraOfImage(db, n);
    EXPECT_EQ(c.camera.width, kWidth) << n;
    EXPECT_EQ(c.camera.height, kHeight) << n;
    EXPECT_NE(c.camera_id, small_cam.camera_id) << n;
  }
  // Keypoints in the small image's own pixels, and it still verifies with its neighbour (SIFT is
  // scale invariant; a quarter smaller is an ordinary zoom difference).
  const auto id = db.FindImage("s2_02.png")->image_id;
  for (const auto& k : db.ReadKeypoints(id)) {
    ASSERT_TRUE(k.x >= 0 && k.x <= w && k.y >= 0 && k.y <= h) << k.x << " " << k.y;
  }
  const auto g = db.ReadTwoViewGeometry(db.FindImage("s2_01.png")->image_id, id);
  ASSERT_TRUE(g);
  constexpr std::size_t kMinVerified = 15;  // match's --min-inliers: below it a pair is degenerate
  EXPECT_GE(g->inlier_matches.size(), kMinVerified);

  // sfm from the guessed focal lengths refines each camera on its own: the whole set registers,
  // and the small camera's focal length comes out 3/4 of the full one's (one lens, the image
  // shrunk). Refined from four images of a near-planar face, a focal length is good to a few
  // percent, not better.
  constexpr double kFocalRatioTol = 0.03;
  const fs::path report = dir() / "sizes_sfm.json";
  r = RunTool("sfm", {db_path.string(), "-o", (dir() / "sizes_sparse").string(), "-q", "--report",
                      report.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = ReadJson(report)["results"];
  EXPECT_EQ(j["images_registered"], 4);
  double focal_full = 0, focal_small = 0;
  for (const auto& c : j["cameras"]) {
    (c["width"] == w ? focal_small : focal_full) = c["params"][0].get<double>();
  }
  ASSERT_GT(focal_full, 0);
  EXPECT_NEAR(focal_small / focal_full, 0.75, kFocalRatioTol);
  // One calibration for all cameras cannot fit the small one: refused, naming the sizes.
  r = RunTool("sfm", {db_path.string(), "--camera", Camera(), "-o",
                      (dir() / "sizes_sparse_cam").string(), "-q"});
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("360x240"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir() / "sizes_sparse_cam"));

  // One calibrated camera for every image cannot fit the small one: refused, naming it and both
  // sizes, no database left.
  const fs::path refused = dir() / "sizes_cam.db";
  r = RunTool("match", {images.string(), "-o", refused.string(), "-q", "--camera", Camera()});
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("s2_02.png"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("360 x 240"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("480 x 320"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(refused));
}

// 2. EXIF orientation 6 (rotate 90 deg to view): ignored by every tool, as COLMAP does. The
// flagged JPEGs give the same keypoints as the same JPEGs without the flag, the cameras have the
// stored width and height, and sfm and densify run on them (densify refuses an image whose pixel
// array does not fit its camera, so a tool that rotated would fail there).
TEST_F(BadPhotos, ExifOrientationIsIgnoredByEveryTool) {
  const fs::path flagged = dir() / "exif6", plain = dir() / "exif1";
  for (const auto& d : {flagged, plain}) {
    fs::remove_all(d);
    fs::create_directories(d);
  }
  std::vector<std::string> jpg_names;
  for (const auto& n : kSceneNames) {
    const cv::Mat bgr = cv::imread(SceneImage(n).string(), cv::IMREAD_COLOR);
    const std::string jpg = fs::path(n).replace_extension(".jpg").string();
    jpg_names.push_back(jpg);
    tk::testing::WriteBytes(flagged / jpg, JpegWithOrientation(bgr, 6));
    tk::testing::WriteBytes(plain / jpg, JpegWithOrientation(bgr, 1));
  }
  // The input is what we mean it to be: OpenCV's default reading rotates it, the EXIF reader
  // finds the flag.
  const fs::path first = flagged / jpg_names[0];
  const cv::Mat rotated = cv::imread(first.string(), cv::IMREAD_COLOR);
  ASSERT_EQ(rotated.cols, kHeight);
  ASSERT_EQ(rotated.rows, kWidth);
  ASSERT_EQ(tk::io::JpegExifOrientation(first), 6);
  EXPECT_EQ(tk::io::JpegExifOrientation(plain / jpg_names[0]), 1);
  const fs::path motorola = dir() / "exif6_mm.jpg";  // big-endian TIFF header, as many cameras
  tk::testing::WriteBytes(
      motorola, JpegWithOrientation(cv::imread(SceneImage("s1_01.png").string()), 6, true));
  EXPECT_EQ(tk::io::JpegExifOrientation(motorola), 6);
  EXPECT_EQ(cv::imread(motorola.string(), cv::IMREAD_COLOR).cols, kHeight);  // OpenCV agrees
  EXPECT_EQ(tk::io::JpegExifOrientation(SceneImage("s1_01.png")), 0);        // not a JPEG
  // What densify and sfm's colours decode: the stored array.
  const cv::Mat stored = tk::io::ReadPhoto(first, tk::io::PhotoChannels::kBgr);
  EXPECT_EQ(stored.cols, kWidth);
  EXPECT_EQ(stored.rows, kHeight);

  const fs::path db6 = dir() / "exif6.db", db1 = dir() / "exif1.db";
  auto r = RunTool("match", {flagged.string(), "-o", db6.string(), "-q", "--camera", Camera()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("EXIF orientation"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(jpg_names[0] + ": 6"), std::string::npos) << r.err;
  r = RunTool("match", {plain.string(), "-o", db1.string(), "-q", "--camera", Camera()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err.find("EXIF orientation"), std::string::npos) << r.err;
  {
    const tk::io::ColmapDatabase a(db6, tk::io::ColmapDatabaseMode::kReadOnly);
    const tk::io::ColmapDatabase b(db1, tk::io::ColmapDatabaseMode::kReadOnly);
    for (const auto& n : jpg_names) {
      const auto c = CameraOfImage(a, n);
      EXPECT_EQ(c.camera.width, kWidth) << n;
      EXPECT_EQ(c.camera.height, kHeight) << n;
      const auto ka = a.ReadKeypoints(a.FindImage(n)->image_id);
      const auto kb = b.ReadKeypoints(b.FindImage(n)->image_id);
      ASSERT_EQ(ka.size(), kb.size()) << n;
      for (std::size_t k = 0; k < ka.size(); ++k) {
        ASSERT_EQ(ka[k].x, kb[k].x) << n;
        ASSERT_EQ(ka[k].y, kb[k].y) << n;
      }
    }
  }
  const fs::path sparse = dir() / "exif6_sparse";
  r = RunTool("sfm",
              {db6.string(), "--camera", Camera(), "-o", sparse.string(), "-q", "--image-path",
               flagged.string(), "--report", (dir() / "exif6_sfm.json").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(ReadJson(dir() / "exif6_sfm.json")["results"]["images_registered"], 4);
  r = RunTool("densify", {sparse.string(), "--images", flagged.string(), "-o",
                          (dir() / "exif6_dense.ply").string(), "-q", "--level", "2"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir() / "exif6_dense.ply"));
}

// 3. Greyscale and 16-bit PNGs: the same photograph stored as 8-bit grey, 16-bit grey and 16-bit
// colour gives about the keypoints of the 8-bit colour file. A 16-bit image clipped to 8 bits
// instead of scaled would be white (hardly a keypoint); one scaled by 1/256 instead of 1/257
// differs by a grey level at most.
TEST_F(BadPhotos, GreyAnd16BitImagesGiveTheSameFeatures) {
  // Grey conversions (libpng's rgb_to_gray for a colour file, OpenCV's cvtColor for the grey
  // file) round differently, so the weakest keypoints come and go: a few percent.
  constexpr double kKeypointShareTol = 0.05;
  const cv::Mat bgr = cv::imread(SceneImage("s1_01.png").string(), cv::IMREAD_COLOR);
  cv::Mat grey, grey16, bgr16;
  cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  grey.convertTo(grey16, CV_16U, 257.0);
  bgr.convertTo(bgr16, CV_16U, 257.0);
  const std::vector<std::pair<std::string, cv::Mat>> variants = {
      {"colour8", bgr}, {"grey8", grey}, {"grey16", grey16}, {"colour16", bgr16}};
  std::vector<int> counts;
  for (const auto& [label, image] : variants) {
    const fs::path d = dir() / ("depth_" + label);
    fs::remove_all(d);
    fs::create_directories(d);
    ASSERT_TRUE(cv::imwrite((d / "s1_01.png").string(), image));
    fs::copy_file(SceneImage("s1_02.png"), d / "s1_02.png");
    const fs::path report = dir() / ("depth_" + label + ".json");
    const auto r =
        RunTool("match", {d.string(), "-o", (dir() / ("depth_" + label + ".db")).string(), "-q",
                          "--report", report.string(), "--camera", Camera()});
    ASSERT_EQ(r.exit_code, 0) << label << ": " << r.err;
    const auto j = ReadJson(report);
    counts.push_back(KeypointsOf(j, "s1_01.png"));
    // The pair verifies as the 8-bit one does (hundreds of inliers between neighbours).
    constexpr int kMinNeighbourInliers = 100;
    EXPECT_GE(j["results"]["pairs"][0]["inliers"].get<int>(), kMinNeighbourInliers) << label;
  }
  std::printf("keypoints colour8 %d grey8 %d grey16 %d colour16 %d\n", counts[0], counts[1],
              counts[2], counts[3]);
  ASSERT_GT(counts[0], 0);
  for (std::size_t i = 1; i < counts.size(); ++i) {
    EXPECT_NEAR(counts[i], counts[0], kKeypointShareTol * counts[0]) << variants[i].first;
  }
}

// 4. One image: nothing to match. Exit 1 naming the image, no database or report left behind.
TEST_F(BadPhotos, OneImageIsRefused) {
  const fs::path d = dir() / "one";
  fs::remove_all(d);
  fs::create_directories(d);
  fs::copy_file(SceneImage("s1_01.png"), d / "s1_01.png");
  const fs::path db = dir() / "one.db", report = dir() / "one.json";
  const auto r = RunTool("match", {d.string(), "-o", db.string(), "--report", report.string()});
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("at least two images"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("s1_01.png"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(db));
  EXPECT_FALSE(fs::exists(report));
}

// 5. The same photograph twice under two names: both tools name the pair; sfm still starts from
// a pair with baseline, registers every image and puts the copy at its twin's pose.
TEST_F(BadPhotos, DuplicateImageIsNamedAndRegisteredAtItsTwinsPose) {
  const fs::path images = CopyScene("duplicate");
  fs::copy_file(images / "s1_01.png", images / "s1_01_copy.png");
  const fs::path db = dir() / "duplicate.db", sparse = dir() / "duplicate_sparse";
  auto r = RunTool("match", {images.string(), "-o", db.string(), "-q", "--camera", Camera()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string named = "'s1_01.png' and 's1_01_copy.png'";
  EXPECT_NE(r.err.find(named + " have the same content"), std::string::npos) << r.err;
  const fs::path report = dir() / "duplicate_sfm.json";
  r = RunTool("sfm", {db.string(), "--camera", Camera(), "-o", sparse.string(), "-q", "--report",
                      report.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find(named + " show the same view"), std::string::npos) << r.err;
  const auto j = ReadJson(report)["results"];
  EXPECT_EQ(j["images_registered"], 5);
  const std::string i1 = j["initial_pair"]["image1"], i2 = j["initial_pair"]["image2"];
  EXPECT_FALSE(i1.rfind("s1_01", 0) == 0 && i2.rfind("s1_01", 0) == 0) << i1 << " " << i2;

  const auto model = tk::io::ReadColmapModel(sparse);
  Eigen::Vector3d twin = Eigen::Vector3d::Zero(), copy = twin, other = twin;
  for (const auto& [id, im] : model.images) {
    const Eigen::Vector3d c = tk::geometry::CameraCenterInWorld(im.cam_from_world);
    if (im.name == "s1_01.png") twin = c;
    if (im.name == "s1_01_copy.png") copy = c;
    if (im.name == "s1_02.png") other = c;
  }
  // Identical keypoints: the copy's pose is its twin's, far below the distance to a real
  // neighbour and below the model's own error. Not to the last digit: track merging and
  // completion take the refused matches in order, so the twin and the copy can end with a few
  // different observations (2 of 2,284 keypoints here: the copy 0.26 % of the baseline from its
  // twin, where the camera centres lie 7 % of it from the truth; 1e-14 before merging).
  constexpr double kSamePoseShareOfBaseline = 1e-2;
  EXPECT_LT((copy - twin).norm(), kSamePoseShareOfBaseline * (other - twin).norm());
}

// 6. Two unconnected scenes in one folder: the larger (4 images) is reconstructed, the other two
// are named as registered in no model, with the reason: no verified match with the model.
TEST_F(BadPhotos, TwoScenesReconstructTheLargerAndNameTheRest) {
  const fs::path images = CopyScene("two_scenes");
  for (const auto& n : {"s1_01.png", "s1_02.png"}) {
    fs::copy_file(dir() / "b/images" / n, images / (std::string("b_") + n));
  }
  const fs::path db = dir() / "two.db", report = dir() / "two_sfm.json";
  auto r = RunTool("match", {images.string(), "-o", db.string(), "-q", "--camera", Camera()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = RunTool("sfm", {db.string(), "--camera", Camera(), "-o", (dir() / "two_sparse").string(),
                      "-q", "--report", report.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = ReadJson(report)["results"];
  EXPECT_EQ(j["images_registered"], 4);
  std::vector<std::string> first = j["models"][0]["images"];
  std::sort(first.begin(), first.end());
  EXPECT_EQ(first, kSceneNames);
  const std::vector<std::string> rest = {"b_s1_01.png", "b_s1_02.png"};
  EXPECT_EQ(j["unregistered_images"].get<std::vector<std::string>>(), rest);
  EXPECT_EQ(j["images_in_no_model"].get<std::vector<std::string>>(), rest);
  EXPECT_NE(r.err.find("the model split: 2 of 6 images could not be registered to the first "
                       "model (b_s1_01.png, b_s1_02.png)"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("no verified match with any image of the first model"), std::string::npos)
      << r.err;
}

}  // namespace
