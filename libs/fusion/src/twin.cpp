#include "tk/fusion/twin.hpp"

#include <cmath>
#include <fstream>
#include <sstream>

#include "tk/core/atomic_file.hpp"
#include "tk/core/error.hpp"
#include "tk/fusion/rig.hpp"
#include "tk/io/ply.hpp"
#include "tk/report/viewer.hpp"

namespace tk::fusion {
namespace {

constexpr const char* kViews[5] = {"face", "roof", "floor", "left", "right"};

float Linear(unsigned char srgb) {
  const float c = srgb / 255.0f;
  return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
}

}  // namespace

io::GltfScene BuildTwin(const TwinInputs& in, nlohmann::json* summary) {
  const auto ortho_json = in.orthoview_dir / "orthoview.json";
  const nlohmann::json doc = ReadJsonFile(ortho_json);
  io::GltfScene scene;
  double xl = 0, xr = 0, zf = 0, yf = 0, d = 0, w = 0, h = 0;
  try {
    const auto& pl = doc.at("planes");
    xl = pl.at("x_left_m");
    xr = pl.at("x_right_m");
    zf = pl.at("z_floor_m");
    yf = pl.at("y_face_m");
    d = doc.at("dimensions").at("depth_d_m");
    w = doc.at("dimensions").at("width_w_m");
    h = doc.at("dimensions").at("height_h_m");
  } catch (const nlohmann::json::exception& e) {
    throw Error(ortho_json.string() + ": not an orthoview result (" + e.what() + ")");
  }
  const double xm = 0.5 * (xl + xr);
  auto model = [&](const Eigen::Vector3d& p) {
    return Eigen::Vector3f(static_cast<float>(p.x() - xm), static_cast<float>(p.z() - zf), static_cast<float>(yf - p.y()));
  };
  for (const char* name : kViews) {
    try {
      const auto& v = doc.at("views").at(name);
      io::GltfMesh m;
      m.name = name;
      for (int i = 0; i < 4; ++i) {
        const auto& c = v.at("corners_roadway_m").at(i);
        m.positions.push_back(model(Eigen::Vector3d(c.at(0).get<double>(), c.at(1).get<double>(), c.at(2).get<double>())));
      }
      m.uvs = {{0.f, 0.f}, {1.f, 0.f}, {1.f, 1.f}, {0.f, 1.f}};
      const Eigen::Vector3f n = (m.positions[1] - m.positions[0]).cross(m.positions[3] - m.positions[0]).normalized();
      m.normals.assign(4, n);
      m.indices = {0, 1, 2, 0, 2, 3};
      m.texture = static_cast<int>(scene.textures_png.size());
      // The view's image: a file of the orthoview folder, never a path elsewhere (nor a device).
      const std::string file = v.at("file").get<std::string>();
      const std::filesystem::path image = in.orthoview_dir / file;
      if (file.empty() || std::filesystem::path(file).has_parent_path() || !std::filesystem::is_regular_file(image)) {
        throw Error(ortho_json.string() + ": view '" + name + "' names the image '" + file +
                    "', which is not a file in " + in.orthoview_dir.string());
      }
      scene.textures_png.push_back(io::ReadFileBytes(image));
      scene.meshes.push_back(std::move(m));
    } catch (const nlohmann::json::exception& e) {
      throw Error(ortho_json.string() + ": view '" + name + "' is missing or malformed (" + e.what() + ")");
    }
  }
  std::size_t feature_vertices = 0, feature_triangles = 0;
  if (!in.features.empty()) {
    const io::TriangleMesh f = io::ReadPlyMesh(in.features);
    if (!f.faces.empty()) {
      io::GltfMesh m;
      m.name = "features";
      for (const auto& p : f.vertices.positions) m.positions.push_back(model(f.vertices.origin + p));
      if (f.vertices.has_colors()) {
        for (const auto& c : f.vertices.colors) m.colors.emplace_back(Linear(c[0]), Linear(c[1]), Linear(c[2]));
      } else {
        m.base_color = {0.3f, 0.8f, 0.3f, 1.0f};
      }
      for (const auto& t : f.faces) {
        for (int k = 0; k < 3; ++k) m.indices.push_back(static_cast<std::uint32_t>(t[k]));
      }
      feature_vertices = m.positions.size();
      feature_triangles = f.faces.size();
      scene.meshes.push_back(std::move(m));
    }
  }
  if (summary) {
    (*summary)["dimensions"] = {{"depth_d_m", d}, {"width_w_m", w}, {"height_h_m", h}};
    (*summary)["feature_vertices"] = feature_vertices;
    (*summary)["feature_triangles"] = feature_triangles;
    (*summary)["frame"] = "x = X - x_mid (right), y = Z - z_floor (up), z = y_face - Y (towards the viewer), metres";
  }
  return scene;
}

nlohmann::json RunTwin(const TwinInputs& in, const std::filesystem::path& output_dir, core::Progress& progress) {
  progress.Start("twin", 1);
  nlohmann::json summary;
  const io::GltfScene scene = BuildTwin(in, &summary);
  core::AtomicDirectory dir(output_dir);
  std::filesystem::create_directories(dir.path() / "textures");
  std::ostringstream obj, mtl;
  obj << "# tunnelkit twin: box model with orthographic textures and feature surfaces\nmtllib twin.mtl\n";
  mtl << "# tunnelkit twin materials\n";
  std::size_t base = 1, vt_base = 1;
  for (const auto& m : scene.meshes) {
    obj << "o " << m.name << '\n';
    for (std::size_t i = 0; i < m.positions.size(); ++i) {
      const auto& p = m.positions[i];
      obj << "v " << p.x() << ' ' << p.y() << ' ' << p.z();
      if (!m.colors.empty()) obj << ' ' << m.colors[i].x() << ' ' << m.colors[i].y() << ' ' << m.colors[i].z();
      obj << '\n';
    }
    for (const auto& t : m.uvs) obj << "vt " << t.x() << ' ' << 1.0f - t.y() << '\n';
    mtl << "newmtl " << m.name << "\nKa 1 1 1\nKd " << m.base_color[0] << ' ' << m.base_color[1] << ' ' << m.base_color[2]
        << "\nillum 1\n";
    if (m.texture >= 0) {
      const std::string file = "textures/" + m.name + ".png";
      const std::string& png = scene.textures_png[static_cast<std::size_t>(m.texture)];
      core::WriteFileAtomically(dir.path() / file, [&](std::ostream& o) { o.write(png.data(), static_cast<std::streamsize>(png.size())); });
      mtl << "map_Kd " << file << '\n';
    }
    mtl << '\n';
    obj << "usemtl " << m.name << '\n';
    for (std::size_t i = 0; i < m.indices.size(); i += 3) {
      obj << 'f';
      for (int k = 0; k < 3; ++k) {
        obj << ' ' << base + m.indices[i + static_cast<std::size_t>(k)];
        if (!m.uvs.empty()) obj << '/' << vt_base + m.indices[i + static_cast<std::size_t>(k)];
      }
      obj << '\n';
    }
    base += m.positions.size();
    vt_base += m.uvs.size();
  }
  core::WriteFileAtomically(dir.path() / "twin.obj", [&](std::ostream& o) { o << obj.str(); });
  core::WriteFileAtomically(dir.path() / "twin.mtl", [&](std::ostream& o) { o << mtl.str(); });
  io::WriteGlb(dir.path() / "twin.glb", scene);
  summary["files"] = {{"obj", "twin.obj"}, {"mtl", "twin.mtl"}, {"glb", "twin.glb"}, {"textures", "textures/"}};
  summary["meshes"] = scene.meshes.size();
  core::WriteFileAtomically(dir.path() / "twin.json", [&](std::ostream& o) { o << summary.dump(2) << '\n'; });
  dir.Commit();
  progress.Finish();
  return summary;
}

nlohmann::json RunTwinView(const std::filesystem::path& glb, const TwinViewOptions& options,
                           const std::filesystem::path& output_dir) {
  const io::GltfScene scene = io::ReadGlb(glb);
  if (scene.meshes.empty()) throw Error(glb.string() + ": the model has no meshes");
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = Eigen::Vector3d::Constant(-1e300);
  for (const auto& m : scene.meshes) {
    for (const auto& p : m.positions) {
      lo = lo.cwiseMin(p.cast<double>());
      hi = hi.cwiseMax(p.cast<double>());
    }
  }
  const double w = hi.x() - lo.x(), h = hi.y() - lo.y(), d = hi.z() - lo.z();
  const double span = std::max({w, h, 0.3 * d, 1e-3});
  const Eigen::Vector3d target(0.5 * (lo.x() + hi.x()), lo.y() + 0.5 * h, lo.z() + 0.4 * d);
  const double back = hi.z() + 1.2 * span;
  report::ViewerScene view = report::ViewerSceneFromGltf(scene);
  // The paper's views of the twin (bottom, left and right rotated, front): looking into the
  // roadway through its open near end.
  view.presets = {
      {"front", Eigen::Vector3d(target.x(), lo.y() + 0.55 * h, back), target, Eigen::Vector3d::UnitY()},
      {"bottom", Eigen::Vector3d(target.x(), lo.y() - 0.9 * h, back), target, Eigen::Vector3d::UnitY()},
      {"left", Eigen::Vector3d(lo.x() - 1.0 * w, lo.y() + 0.6 * h, back - 0.3 * span), target, Eigen::Vector3d::UnitY()},
      {"right", Eigen::Vector3d(hi.x() + 1.0 * w, lo.y() + 0.6 * h, back - 0.3 * span), target, Eigen::Vector3d::UnitY()},
  };
  report::WriteViewerFolder(output_dir, options.title, view);
  nlohmann::json results;
  results["meshes"] = scene.meshes.size();
  results["textures"] = scene.textures_png.size();
  results["page"] = (output_dir / "index.html").string();
  nlohmann::json presets = nlohmann::json::array();
  for (const auto& p : view.presets) presets.push_back(p.name);
  results["presets"] = presets;
  return results;
}

}  // namespace tk::fusion
