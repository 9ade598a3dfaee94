// The one 3D view (tk/report/viewer.hpp): the scene data the script receives (centred, decodable),
// the errors for malformed meshes, the glTF conversion and the standalone folder. That the page
// draws in a browser is checked by the Chromium tests of `report` and `twin view`.
#include <gtest/gtest.h>

#include <cstring>
#include <nlohmann/json.hpp>

#include "tk/core/error.hpp"
#include "tk/report/html.hpp"
#include "tk/report/viewer.hpp"
#include "tk/testing/temp_dir.hpp"

namespace {

using tk::report::ViewerMesh;
using tk::report::ViewerScene;

std::vector<unsigned char> FromBase64(const std::string& text) {
  static const std::string kAlphabet =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::vector<unsigned char> out;
  unsigned bits = 0;
  int count = 0;
  for (const char c : text) {
    if (c == '=') break;
    bits = (bits << 6) | static_cast<unsigned>(kAlphabet.find(c));
    count += 6;
    if (count >= 8) {
      count -= 8;
      out.push_back(static_cast<unsigned char>((bits >> count) & 0xff));
    }
  }
  return out;
}

ViewerScene Square(double offset) {
  ViewerMesh m;
  m.name = "square";
  for (const auto& p : {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(2, 0, 0), Eigen::Vector3d(2, 2, 0),
                        Eigen::Vector3d(0, 2, 0)}) {
    m.vertices.push_back(p + Eigen::Vector3d::Constant(offset));
  }
  m.faces = {{0, 1, 2}, {0, 2, 3}};
  m.layers.push_back({"class", {{255, 0, 0}, {0, 0, 255}}, {{"red", {255, 0, 0}}, {"blue", {0, 0, 255}}}});
  m.layers.push_back({"set", {{0, 255, 0}, {0, 255, 0}}, {}});
  ViewerScene scene;
  scene.meshes.push_back(m);
  return scene;
}

// The JSON handed to the script in a ViewerHtml fragment.
nlohmann::json FragmentData(const std::string& html) {
  const std::string call = ")(\"tk-viewer\", ";
  const auto at = html.rfind(call);
  EXPECT_NE(at, std::string::npos);
  const auto end = html.rfind(");\n</script>");
  return nlohmann::json::parse(html.substr(at + call.size(), end - at - call.size()));
}

TEST(Base64, MatchesTheRfc4648Vectors) {
  for (const auto& [in, out] : std::vector<std::pair<std::string, std::string>>{
           {"", ""}, {"f", "Zg=="}, {"fo", "Zm8="}, {"foo", "Zm9v"}, {"foobar", "Zm9vYmFy"}}) {
    EXPECT_EQ(tk::report::Base64(in.data(), in.size()), out);
  }
  EXPECT_EQ(tk::report::HtmlEscape("<a href=\"x\">&'"), "&lt;a href=&quot;x&quot;&gt;&amp;&#39;");
}

TEST(Viewer, FragmentCarriesCentredGeometryLayersAndAView) {
  // Survey coordinates far from the origin: the page receives them relative to the centre.
  const std::string html = tk::report::ViewerHtml(Square(5.0e5));
  EXPECT_NE(html.find("<select id=\"tk-viewer-layer\">"), std::string::npos);
  const auto data = FragmentData(html);
  ASSERT_EQ(data["meshes"].size(), 1u);
  const auto bytes = FromBase64(data["meshes"][0]["vertices"].get<std::string>());
  ASSERT_EQ(bytes.size(), 4u * 3u * sizeof(float));
  float xyz[12];
  std::memcpy(xyz, bytes.data(), bytes.size());
  EXPECT_FLOAT_EQ(xyz[0], -1.0f);  // (0, 0, 0) + offset minus the centre (1, 1, 0) + offset
  EXPECT_FLOAT_EQ(xyz[1], -1.0f);
  EXPECT_FLOAT_EQ(xyz[6], 1.0f);
  EXPECT_EQ(data["meshes"][0]["layers"].size(), 2u);
  EXPECT_EQ(FromBase64(data["meshes"][0]["layers"][0]["colours"].get<std::string>()),
            (std::vector<unsigned char>{255, 0, 0, 0, 0, 255}));
  ASSERT_EQ(data["presets"].size(), 1u);
  // The square faces +z, so the default view looks at it from the +z side.
  EXPECT_GT(data["presets"][0]["eye"][2].get<double>(), 0.0);
  EXPECT_NEAR(data["radius"].get<double>(), std::sqrt(2.0), 1e-12);
}

TEST(Viewer, MalformedMeshesAreErrorsNamingTheMesh) {
  ViewerScene bad_index = Square(0);
  bad_index.meshes[0].faces.push_back({0, 1, 7});
  ViewerScene bad_layer = Square(0);
  bad_layer.meshes[0].layers[1].colours.pop_back();
  ViewerScene no_uvs = Square(0);
  no_uvs.meshes[0].layers.clear();
  no_uvs.meshes[0].texture = 0;
  no_uvs.textures_png.push_back(std::string("\x89PNG\r\n\x1a\n", 8));
  for (const ViewerScene* s : {&bad_index, &bad_layer, &no_uvs}) {
    try {
      tk::report::ViewerHtml(*s);
      ADD_FAILURE() << "no error";
    } catch (const tk::Error& e) {
      EXPECT_NE(std::string(e.what()).find("'square'"), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(tk::report::ViewerHtml(ViewerScene{}), tk::Error);  // nothing to draw
}

TEST(Viewer, GltfSceneBecomesAnUnlitSrgbScene) {
  tk::io::GltfScene gltf;
  tk::io::GltfMesh g;
  g.name = "box";
  g.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  g.colors = {{0.5f, 0.0f, 1.0f}, {0, 0, 0}, {1, 1, 1}};
  g.indices = {0, 1, 2};
  gltf.meshes.push_back(g);
  const ViewerScene scene = tk::report::ViewerSceneFromGltf(gltf);
  EXPECT_FALSE(scene.lit);
  ASSERT_EQ(scene.meshes.size(), 1u);
  ASSERT_EQ(scene.meshes[0].faces.size(), 1u);
  EXPECT_EQ(scene.meshes[0].vertex_colours[0], (tk::report::Rgb8{188, 0, 255}));  // sRGB of linear 0.5
  gltf.meshes[0].indices = {0, 1, 3};
  EXPECT_THROW(tk::report::ViewerSceneFromGltf(gltf), tk::Error);
}

TEST(Viewer, FolderHasThePageTheScriptsAndTheModel) {
  try {
    tk::report::FindThreeJs();
  } catch (const tk::Error& e) {
    GTEST_SKIP() << e.what();
  }
  tk::testing::TempDir dir;
  ViewerScene scene = Square(10.0);
  scene.presets = {{"front", Eigen::Vector3d(11, 11, 20), Eigen::Vector3d(11, 11, 10), Eigen::Vector3d::UnitY()}};
  tk::report::WriteViewerFolder(dir / "view", "a <test>", scene);
  for (const char* f : {"index.html", "three.min.js", "OrbitControls.js", "model.js"}) {
    EXPECT_TRUE(std::filesystem::exists(dir / "view" / f)) << f;
  }
  const std::string page = tk::testing::ReadBytes(dir / "view" / "index.html");
  EXPECT_NE(page.find("<title>a &lt;test&gt;</title>"), std::string::npos);
  EXPECT_EQ(page.find("src=\"http"), std::string::npos);
  std::string js = tk::testing::ReadBytes(dir / "view" / "model.js");
  js = js.substr(js.find('{'), js.rfind('}') - js.find('{') + 1);
  const auto model = nlohmann::json::parse(js);
  EXPECT_EQ(model["presets"][0]["eye"], nlohmann::json({0.0, 0.0, 10.0}));  // relative to the centre
  EXPECT_EQ(model["height"], 0);
}

}  // namespace
