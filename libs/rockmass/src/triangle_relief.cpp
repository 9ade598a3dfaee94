#include "tk/rockmass/triangle_relief.hpp"

#include <algorithm>
#include <cstdint>
#include <utility>

#include "relief.hpp"
#include "tk/core/error.hpp"
#include "tk/core/parallel.hpp"

namespace tk::rockmass {

std::vector<double> TriangleReliefs(const io::TriangleMesh& mesh, const MeshMeasures& measures,
                                    const std::vector<std::vector<int>>& neighbours, double radius_m) {
  const std::size_t nf = mesh.faces.size();
  if (neighbours.size() != nf || measures.face_areas.size() != nf) {
    throw Error("triangle reliefs: one neighbour list and one measure per face needed");
  }
  const double r2 = radius_m * radius_m;
  const std::size_t nv = mesh.vertices.positions.size();
  std::vector<double> relief(nf, 0.0);
  // Blocks of faces, each with its own scratch (marks of the face whose neighbourhood last held
  // each face and vertex), freed at the end.
  const std::int64_t blocks = std::min<std::int64_t>(4 * std::max(1, core::ThreadCount()), static_cast<std::int64_t>(nf));
  core::ParallelFor(0, blocks, [&](std::int64_t block) {
    const auto begin = static_cast<std::size_t>(block * static_cast<std::int64_t>(nf) / blocks);
    const auto end = static_cast<std::size_t>((block + 1) * static_cast<std::int64_t>(nf) / blocks);
    std::vector<int> face_seen(nf, -1), vertex_seen(nv, -1), faces, nodes;
    std::vector<std::pair<int, int>> edges;
    for (std::size_t f = begin; f < end; ++f) {
      if (!(measures.face_areas[f] > 0)) continue;
      const int mark = static_cast<int>(f);
      const Eigen::Vector3d& c = measures.face_centroids[f];
      // Breadth first over shared edges.
      faces.assign(1, mark);
      face_seen[f] = mark;
      for (std::size_t k = 0; k < faces.size(); ++k) {
        for (int g : neighbours[static_cast<std::size_t>(faces[k])]) {
          if (face_seen[g] == mark || !(measures.face_areas[g] > 0) ||
              (measures.face_centroids[g] - c).squaredNorm() > r2) {
            continue;
          }
          face_seen[g] = mark;
          faces.push_back(g);
        }
      }
      // Each edge once: an edge shared with a neighbourhood face of a lower index is that face's.
      edges.clear();
      nodes.clear();
      for (int g : faces) {
        const auto& t = mesh.faces[g];
        for (int k = 0; k < 3; ++k) {
          const int a = t[k], b = t[(k + 1) % 3];
          bool counted = false;
          for (int h : neighbours[static_cast<std::size_t>(g)]) {
            if (h >= g || face_seen[h] != mark) continue;
            const auto& u = mesh.faces[h];
            const bool has_a = u[0] == a || u[1] == a || u[2] == a, has_b = u[0] == b || u[1] == b || u[2] == b;
            if (has_a && has_b) {
              counted = true;
              break;
            }
          }
          if (!counted) edges.emplace_back(a, b);
          if (vertex_seen[a] != mark) vertex_seen[a] = mark, nodes.push_back(a);
        }
      }
      relief[f] = ReliefOf(edges, nodes, [&](int v) -> const Eigen::Vector3d& { return mesh.vertices.positions[v]; });
    }
  });
  return relief;
}

}  // namespace tk::rockmass
