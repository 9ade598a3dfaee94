#include "tk/rockmass/mesh_measures.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cstdint>

#include "tk/core/error.hpp"

namespace tk::rockmass {
namespace {

std::uint64_t EdgeKey(int a, int b) {
  if (a > b) std::swap(a, b);
  return (static_cast<std::uint64_t>(a) << 32) | static_cast<std::uint32_t>(b);
}

}  // namespace

MeshMeasures ComputeMeshMeasures(const io::TriangleMesh& mesh) {
  const auto& p = mesh.vertices.positions;
  const std::size_t nf = mesh.faces.size();
  const std::size_t nv = p.size();
  MeshMeasures m;
  m.face_normals.resize(nf, Eigen::Vector3d::Zero());
  m.face_areas.resize(nf, 0.0);
  m.face_centroids.resize(nf);
  m.vertex_areas.assign(nv, 0.0);
  m.vertex_normals.assign(nv, Eigen::Vector3d::Zero());
  m.vertex_faces.resize(nv);
  m.boundary_vertices.assign(nv, false);

  std::vector<std::uint64_t> edges;
  edges.reserve(3 * nf);
  for (std::size_t f = 0; f < nf; ++f) {
    const auto& t = mesh.faces[f];
    const Eigen::Vector3d cross = (p[t[1]] - p[t[0]]).cross(p[t[2]] - p[t[0]]);
    const double norm = cross.norm();
    m.face_centroids[f] = (p[t[0]] + p[t[1]] + p[t[2]]) / 3.0;
    if (norm > 0.0 && std::isfinite(norm)) {
      m.face_normals[f] = cross / norm;
      m.face_areas[f] = 0.5 * norm;
    } else {
      ++m.degenerate_faces;
    }
    m.total_area += m.face_areas[f];
    for (int k = 0; k < 3; ++k) {
      m.vertex_faces[t[k]].push_back(static_cast<int>(f));
      m.vertex_areas[t[k]] += m.face_areas[f] / 3.0;
      m.vertex_normals[t[k]] += cross * 0.5;  // area-weighted
      edges.push_back(EdgeKey(t[k], t[(k + 1) % 3]));
    }
  }
  for (auto& n : m.vertex_normals) {
    const double len = n.norm();
    if (len > 0) n /= len;
  }
  for (std::size_t v = 0; v < nv; ++v) {
    if (m.vertex_faces[v].empty()) ++m.unreferenced_vertices;
  }
  std::sort(edges.begin(), edges.end());
  for (std::size_t i = 0; i < edges.size();) {
    std::size_t j = i;
    while (j < edges.size() && edges[j] == edges[i]) ++j;
    const std::size_t uses = j - i;
    if (uses == 1) {
      m.boundary_vertices[edges[i] >> 32] = true;
      m.boundary_vertices[edges[i] & 0xffffffffu] = true;
    } else if (uses > 2) {
      ++m.nonmanifold_edges;
    }
    i = j;
  }
  return m;
}

FaceAxes FaceAxesSeenFromTunnel(const MeshMeasures& measures, const Eigen::Vector3d& level_up,
                                const Eigen::Vector3d& out_hint) {
  Eigen::Vector3d out = out_hint;
  if (out.norm() == 0) {
    for (std::size_t f = 0; f < measures.face_normals.size(); ++f) {
      out += measures.face_areas[f] * measures.face_normals[f];
    }
  }
  if (!(out.norm() > 0)) throw Error("cannot tell which side of the mesh faces the tunnel");
  FaceAxes axes;
  axes.out = out.normalized();
  Eigen::Vector3d right = level_up.cross(axes.out);
  if (right.norm() < 1e-9) right = axes.out.unitOrthogonal();
  axes.right = right.normalized();
  axes.up = axes.out.cross(axes.right).normalized();
  return axes;
}

}  // namespace tk::rockmass
