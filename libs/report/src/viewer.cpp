#include "tk/report/viewer.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "tk/core/atomic_file.hpp"
#include "tk/core/error.hpp"
#include "tk/report/html.hpp"
#include "viewer_script.hpp"

namespace tk::report {
namespace {

using nlohmann::json;

std::string Replace(std::string text, const std::string& from, const std::string& to) {
  for (std::size_t at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size())) {
    text.replace(at, from.size(), to);
  }
  return text;
}

std::string ReadText(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw tk::Error("cannot read '" + path.string() + "'");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

json Rgb(const Rgb8& c) { return {c[0], c[1], c[2]}; }
json Vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

template <typename T>
std::string ArrayBase64(const std::vector<T>& values) {
  return Base64(values.data(), values.size() * sizeof(T));
}

void CheckMesh(const ViewerMesh& m, std::size_t textures) {
  for (const auto& f : m.faces) {
    for (int k = 0; k < 3; ++k) {
      if (f[k] < 0 || static_cast<std::size_t>(f[k]) >= m.vertices.size()) {
        throw tk::Error("3D view: mesh '" + m.name + "' has a face index out of range");
      }
    }
  }
  for (const auto& layer : m.layers) {
    if (layer.colours.size() != m.faces.size()) {
      throw tk::Error("3D view: layer '" + layer.name + "' of mesh '" + m.name + "' has " +
                      std::to_string(layer.colours.size()) + " colours for " +
                      std::to_string(m.faces.size()) + " faces");
    }
  }
  if ((!m.uvs.empty() && m.uvs.size() != m.vertices.size()) ||
      (!m.vertex_colours.empty() && m.vertex_colours.size() != m.vertices.size())) {
    throw tk::Error("3D view: mesh '" + m.name + "': uvs or colours differ in count from the vertices");
  }
  if (m.texture >= static_cast<int>(textures)) throw tk::Error("3D view: mesh '" + m.name + "': no such texture");
  if (m.texture >= 0 && m.uvs.empty()) throw tk::Error("3D view: mesh '" + m.name + "' has a texture and no uvs");
}

// One view from the side the surfaces face (a face is seen from the side its normals point to),
// lifted a little above the horizon; closed or horizontal surfaces are seen from the side, above.
ViewerPreset DefaultView(const ViewerScene& scene, const Eigen::Vector3d& centre, double radius) {
  Eigen::Vector3d view = Eigen::Vector3d::Zero();
  for (const auto& m : scene.meshes) {
    for (const auto& f : m.faces) {
      view += (m.vertices[f[1]] - m.vertices[f[0]]).cross(m.vertices[f[2]] - m.vertices[f[0]]);
    }
  }
  const Eigen::Vector3d up = scene.up.normalized();
  const Eigen::Vector3d horizontal = view - view.dot(up) * up;
  if (horizontal.norm() < 1e-3 * std::max(view.norm(), 1e-300)) {
    view = up.unitOrthogonal() + 0.5 * up;
  } else {
    view = horizontal.normalized() + 0.3 * up;
  }
  return {"view", centre + view.normalized() * radius * 2.6, centre, up};
}

// The scene as the script's JSON, everything relative to the centre of its bounding box.
json SceneJson(const ViewerScene& scene) {
  Eigen::AlignedBox3d box;
  for (const auto& m : scene.meshes) {
    CheckMesh(m, scene.textures_png.size());
    for (const auto& v : m.vertices) box.extend(v);
  }
  for (const auto& l : scene.polylines) {
    for (const auto& line : l.lines) {
      for (const auto& p : line) box.extend(p);
    }
  }
  if (box.isEmpty()) throw tk::Error("3D view: nothing to draw (no mesh, no polylines)");
  const Eigen::Vector3d centre = box.center();
  const double radius = std::max(0.5 * box.diagonal().norm(), 1e-6);

  json data;
  data["fov"] = scene.fov_deg;
  data["lit"] = scene.lit;
  data["background"] = Rgb(scene.background);
  data["radius"] = radius;
  data["bounds"] = {Vec(box.min() - centre), Vec(box.max() - centre)};
  data["hint"] = "drag: orbit, right-drag: pan, wheel: zoom";
  data["presets"] = json::array();
  std::vector<ViewerPreset> presets = scene.presets;
  if (presets.empty()) presets.push_back(DefaultView(scene, centre, radius));
  for (const auto& p : presets) {
    data["presets"].push_back({{"name", p.name}, {"eye", Vec(p.eye - centre)},
                               {"target", Vec(p.target - centre)}, {"up", Vec(p.up)}});
  }
  data["textures"] = json::array();
  for (std::size_t t = 0; t < scene.textures_png.size(); ++t) {
    const std::string& png = scene.textures_png[t];
    if (png.size() < 8 || png.compare(1, 3, "PNG") != 0) {
      throw tk::Error("3D view: texture " + std::to_string(t) + " is not a PNG image");
    }
    data["textures"].push_back("data:image/png;base64," + Base64(png.data(), png.size()));
  }
  data["meshes"] = json::array();
  for (const auto& m : scene.meshes) {
    std::vector<float> xyz;
    xyz.reserve(3 * m.vertices.size());
    for (const auto& v : m.vertices) {
      for (int k = 0; k < 3; ++k) xyz.push_back(static_cast<float>(v[k] - centre[k]));
    }
    std::vector<std::uint32_t> idx;
    idx.reserve(3 * m.faces.size());
    for (const auto& f : m.faces) {
      for (int k = 0; k < 3; ++k) idx.push_back(static_cast<std::uint32_t>(f[k]));
    }
    json jm = {{"name", m.name}, {"vertices", ArrayBase64(xyz)}, {"faces", ArrayBase64(idx)},
               {"colour", Rgb(m.colour)}, {"texture", m.texture}, {"layers", json::array()}};
    for (const auto& layer : m.layers) {
      json legend = json::array();
      for (const auto& [name, rgb] : layer.legend) legend.push_back({name, Rgb(rgb)});
      jm["layers"].push_back({{"name", layer.name}, {"colours", ArrayBase64(layer.colours)}, {"legend", legend}});
    }
    if (!m.vertex_colours.empty()) jm["vertex_colours"] = ArrayBase64(m.vertex_colours);
    if (!m.uvs.empty()) {
      std::vector<float> uv;
      for (const auto& t : m.uvs) uv.insert(uv.end(), {t.x(), t.y()});
      jm["uvs"] = ArrayBase64(uv);
    }
    data["meshes"].push_back(jm);
  }
  data["lines"] = json::array();
  for (const auto& l : scene.polylines) {
    std::vector<float> xyz;
    json counts = json::array();
    for (const auto& line : l.lines) {
      counts.push_back(line.size());
      for (const auto& p : line) {
        for (int k = 0; k < 3; ++k) xyz.push_back(static_cast<float>(p[k] - centre[k]));
      }
    }
    data["lines"].push_back({{"name", l.name}, {"colour", Rgb(l.colour)}, {"counts", counts},
                             {"points", ArrayBase64(xyz)}});
  }
  return data;
}

// The bar above the view: layer menu and legend, the polylines' key, the preset buttons.
std::string BarHtml(const ViewerScene& scene, const std::string& id) {
  std::vector<std::string> layer_names;
  for (const auto& m : scene.meshes) {
    for (std::size_t l = 0; l < m.layers.size(); ++l) {
      if (l >= layer_names.size()) layer_names.push_back(m.layers[l].name);
    }
  }
  std::ostringstream html;
  html << "<div class=\"tk-viewer-bar\"><span id=\"" << HtmlEscape(id) << "-presets\"></span>";
  if (layer_names.size() > 1) {
    html << "<label>colour by <select id=\"" << HtmlEscape(id) << "-layer\">";
    for (std::size_t l = 0; l < layer_names.size(); ++l) {
      html << "<option value=\"" << l << "\">" << HtmlEscape(layer_names[l]) << "</option>";
    }
    html << "</select></label> ";
  }
  html << "<span id=\"" << HtmlEscape(id) << "-legend\" class=\"tk-legend\"></span>";
  for (const auto& l : scene.polylines) {
    html << " <span class=\"tk-swatch\" style=\"background:rgb(" << int(l.colour[0]) << ','
         << int(l.colour[1]) << ',' << int(l.colour[2]) << ")\"></span> " << HtmlEscape(l.name)
         << " (" << l.lines.size() << ")";
  }
  html << "<span class=\"tk-hint\"> drag: orbit, right-drag: pan, wheel: zoom</span></div>\n";
  return html.str();
}

// JSON text safe inside a <script> element.
std::string ScriptJson(const json& j) { return Replace(j.dump(), "</", "<\\/"); }

std::filesystem::path ThreeFile() { return FindThreeJs() / "three.min.js"; }
std::filesystem::path OrbitFile() { return FindThreeJs() / "examples" / "js" / "controls" / "OrbitControls.js"; }

float ToSrgb(float linear) {
  const float c = std::clamp(linear, 0.0f, 1.0f);
  return c <= 0.0031308f ? 12.92f * c : 1.055f * std::pow(c, 1.0f / 2.4f) - 0.055f;
}

std::uint8_t ToSrgb8(float linear) { return static_cast<std::uint8_t>(std::lround(255.0f * ToSrgb(linear))); }

}  // namespace

std::filesystem::path FindThreeJs() {
  const char* env = std::getenv("TK_THREE_JS_DIR");
  std::filesystem::path dir = env && *env ? env : "/usr/share/javascript/three";
  if (!std::filesystem::exists(dir / "three.min.js") ||
      !std::filesystem::exists(dir / "examples" / "js" / "controls" / "OrbitControls.js")) {
    throw tk::Error("three.js not found: no three.min.js and examples/js/controls/"
                    "OrbitControls.js in '" + dir.string() +
                    "' (install Debian's libjs-three, or set TK_THREE_JS_DIR)");
  }
  return dir;
}

std::string ThreeJsScriptTag() {
  // "</script" cannot appear inside an inline script; three.js has none, but be safe.
  const std::string source = ReadText(ThreeFile()) + "\n" + ReadText(OrbitFile());
  return "<script>\n" + Replace(source, "</script", "<\\/script") + "\n</script>\n";
}

std::string ViewerHtml(const ViewerScene& scene, const ViewerFrame& frame) {
  json data = SceneJson(scene);
  data["height"] = frame.height_px;
  const std::string& id = frame.element_id;
  std::ostringstream html;
  html << BarHtml(scene, id) << "<div id=\"" << HtmlEscape(id) << "\" class=\"tk-viewer\" style=\"height:"
       << frame.height_px << "px\"></div>\n<script>\n(" << detail::ViewerScript() << ")("
       << json(id).dump() << ", " << ScriptJson(data) << ");\n</script>\n";
  return html.str();
}

void WriteViewerFolder(const std::filesystem::path& output_dir, const std::string& title,
                       const ViewerScene& scene) {
  const auto three = ThreeFile(), orbit = OrbitFile();
  json data = SceneJson(scene);
  data["height"] = 0;
  data["hint"] = title + " - " + data["hint"].get<std::string>();
  char bg[16];
  std::snprintf(bg, sizeof bg, "#%02x%02x%02x", scene.background[0], scene.background[1], scene.background[2]);
  std::string page = detail::ViewerPageShell();
  page = Replace(page, "@SCRIPT@", detail::ViewerScript());
  page = Replace(page, "@BAR@", BarHtml(scene, "tk-viewer"));
  page = Replace(page, "@TITLE@", HtmlEscape(title));
  page = Replace(page, "@BG@", bg);

  core::AtomicDirectory dir(output_dir);
  std::filesystem::copy_file(three, dir.path() / "three.min.js");
  std::filesystem::copy_file(orbit, dir.path() / "OrbitControls.js");
  core::WriteFileAtomically(dir.path() / "model.js", [&](std::ostream& o) { o << "window.TK_MODEL = " << ScriptJson(data) << ";\n"; });
  core::WriteFileAtomically(dir.path() / "index.html", [&](std::ostream& o) { o << page; });
  dir.Commit();
}

ViewerScene ViewerSceneFromGltf(const io::GltfScene& gltf) {
  ViewerScene scene;
  scene.lit = false;
  scene.background = {24, 28, 34};
  scene.fov_deg = 45.0;
  scene.up = Eigen::Vector3d::UnitY();
  scene.textures_png = gltf.textures_png;
  for (const io::GltfMesh& g : gltf.meshes) {
    if (g.indices.size() % 3 != 0) throw tk::Error("3D view: mesh '" + g.name + "': indices are not triangles");
    ViewerMesh m;
    m.name = g.name;
    for (const auto& p : g.positions) m.vertices.push_back(p.cast<double>());
    for (std::size_t i = 0; i + 2 < g.indices.size(); i += 3) {
      for (std::size_t k = 0; k < 3; ++k) {
        if (g.indices[i + k] >= g.positions.size()) throw tk::Error("3D view: mesh '" + g.name + "': index out of range");
      }
      m.faces.emplace_back(static_cast<int>(g.indices[i]), static_cast<int>(g.indices[i + 1]),
                           static_cast<int>(g.indices[i + 2]));
    }
    for (const auto& c : g.colors) m.vertex_colours.push_back({ToSrgb8(c.x()), ToSrgb8(c.y()), ToSrgb8(c.z())});
    m.uvs = g.uvs;
    m.texture = g.texture;
    m.colour = {ToSrgb8(g.base_color[0]), ToSrgb8(g.base_color[1]), ToSrgb8(g.base_color[2])};
    scene.meshes.push_back(std::move(m));
  }
  return scene;
}

}  // namespace tk::report
