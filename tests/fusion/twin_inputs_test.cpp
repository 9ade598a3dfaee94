// twin's reading of an orthoview folder: the box quads from orthoview.json, and the refusals that
// name the file (not an orthoview result, a view missing, an image outside the folder).
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "tk/core/error.hpp"
#include "tk/fusion/twin.hpp"
#include "tk/testing/temp_dir.hpp"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// A 4 x 3 x 6 m box (x -2..2, floor z = 0, face at y = 6), as orthoview writes it.
json Box() {
  const double xl = -2, xr = 2, zf = 0, yf = 6, d = 6, h = 3;
  json views;
  const auto view = [&](const char* name, std::vector<std::vector<double>> corners) {
    views[name] = {{"file", std::string(name) + ".png"}, {"corners_roadway_m", corners}};
  };
  view("face", {{xl, yf, zf + h}, {xr, yf, zf + h}, {xr, yf, zf}, {xl, yf, zf}});
  view("roof", {{xl, yf - d, zf + h}, {xr, yf - d, zf + h}, {xr, yf, zf + h}, {xl, yf, zf + h}});
  view("floor", {{xl, yf, zf}, {xr, yf, zf}, {xr, yf - d, zf}, {xl, yf - d, zf}});
  view("left", {{xl, yf - d, zf + h}, {xl, yf, zf + h}, {xl, yf, zf}, {xl, yf - d, zf}});
  view("right", {{xr, yf, zf + h}, {xr, yf - d, zf + h}, {xr, yf - d, zf}, {xr, yf, zf}});
  return {{"planes", {{"x_left_m", xl}, {"x_right_m", xr}, {"z_floor_m", zf}, {"y_face_m", yf}}},
          {"dimensions", {{"depth_d_m", d}, {"width_w_m", xr - xl}, {"height_h_m", h}}},
          {"views", views}};
}

class TwinInputs : public ::testing::Test {
 protected:
  void SetUp() override {
    for (const char* v : {"face", "roof", "floor", "left", "right"}) {
      tk::testing::WriteBytes(dir_ / (std::string(v) + ".png"), std::string("png bytes of ") + v);
    }
  }
  std::string ErrorOf(const json& doc) {
    tk::testing::WriteBytes(dir_ / "orthoview.json", doc.dump());
    try {
      nlohmann::json summary;
      tk::fusion::BuildTwin({dir_.path(), {}}, &summary);
    } catch (const tk::Error& e) {
      return e.what();
    }
    return "";
  }
  tk::testing::TempDir dir_;
};

TEST_F(TwinInputs, BoxQuadsSpanTheRoadway) {
  tk::testing::WriteBytes(dir_ / "orthoview.json", Box().dump());
  nlohmann::json summary;
  const auto scene = tk::fusion::BuildTwin({dir_.path(), {}}, &summary);
  ASSERT_EQ(scene.meshes.size(), 5u);
  ASSERT_EQ(scene.textures_png.size(), 5u);
  EXPECT_EQ(scene.textures_png[0], "png bytes of face");
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(1e9f), hi = -lo;
  for (const auto& m : scene.meshes) {
    for (const auto& p : m.positions) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
  }
  EXPECT_FLOAT_EQ(hi.x() - lo.x(), 4.0f);  // width
  EXPECT_FLOAT_EQ(hi.y() - lo.y(), 3.0f);  // height
  EXPECT_FLOAT_EQ(hi.z() - lo.z(), 6.0f);  // depth
}

TEST_F(TwinInputs, BrokenFoldersAreNamed) {
  const std::string json_file = (dir_ / "orthoview.json").string();
  EXPECT_NE(ErrorOf(json::object()).find(json_file + ": not an orthoview result"), std::string::npos);
  json doc = Box();
  doc["views"].erase("roof");
  EXPECT_NE(ErrorOf(doc).find("view 'roof' is missing or malformed"), std::string::npos);
  for (const char* file : {"../face.png", "/dev/zero", "", "absent.png"}) {
    doc = Box();
    doc["views"]["left"]["file"] = file;
    EXPECT_NE(ErrorOf(doc).find("view 'left' names the image '" + std::string(file) + "', which is not a file in"),
              std::string::npos)
        << file;
  }
}

}  // namespace
