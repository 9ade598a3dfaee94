#include "tk/rockmass/mesh_selection.hpp"

#include <cstdlib>

#include "tk/core/error.hpp"

namespace tk::rockmass {

std::pair<std::string, double> ParseFaceSelection(const std::string& text) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == text.size()) {
    throw UsageError("--only takes FIELD=VALUE (e.g. region=0), not '" + text + "'");
  }
  const std::string value_text = text.substr(eq + 1);
  char* end = nullptr;
  const double value = std::strtod(value_text.c_str(), &end);
  if (*end != '\0') throw UsageError("--only: '" + value_text + "' is not a number");
  return {text.substr(0, eq), value};
}

io::TriangleMesh SelectFaces(const io::TriangleMesh& mesh, const std::string& name, double value,
                             const std::string& source) {
  const io::ScalarField* field = mesh.FindFaceField(name);
  if (!field) throw Error(source + ": has no per-face field '" + name + "' to select by");
  const std::size_t nv = mesh.vertices.size();
  std::vector<int> new_index(nv, -1);
  std::vector<std::size_t> kept_faces;
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    if (field->values[f] != value) continue;
    kept_faces.push_back(f);
    for (int k = 0; k < 3; ++k) new_index[mesh.faces[f][k]] = 0;
  }
  if (kept_faces.empty()) {
    throw Error(source + ": no face has " + name + " = " + std::to_string(value));
  }
  std::vector<std::size_t> kept_vertices;
  for (std::size_t v = 0; v < nv; ++v) {
    if (new_index[v] < 0) continue;
    new_index[v] = static_cast<int>(kept_vertices.size());
    kept_vertices.push_back(v);
  }
  io::TriangleMesh out;
  const auto& in = mesh.vertices;
  out.vertices.origin = in.origin;
  out.vertices.coordinate_type = in.coordinate_type;
  for (std::size_t v : kept_vertices) {
    out.vertices.positions.push_back(in.positions[v]);
    if (in.has_normals()) out.vertices.normals.push_back(in.normals[v]);
    if (in.has_colors()) out.vertices.colors.push_back(in.colors[v]);
  }
  for (const auto& f : in.fields) {
    io::ScalarField copy{f.name, f.type, {}};
    for (std::size_t v : kept_vertices) copy.values.push_back(f.values[v]);
    out.vertices.fields.push_back(std::move(copy));
  }
  for (std::size_t f : kept_faces) {
    const auto& t = mesh.faces[f];
    out.faces.emplace_back(new_index[t[0]], new_index[t[1]], new_index[t[2]]);
  }
  for (const auto& f : mesh.face_fields) {
    io::ScalarField copy{f.name, f.type, {}};
    for (std::size_t k : kept_faces) copy.values.push_back(f.values[k]);
    out.face_fields.push_back(std::move(copy));
  }
  return out;
}

}  // namespace tk::rockmass
