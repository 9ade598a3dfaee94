#include "tk/rockmass/planar_patches.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <deque>

#include "tk/core/error.hpp"
#include "relief.hpp"

namespace tk::rockmass {

// Faces sharing each edge, from a sorted list of (edge key, face).
std::vector<std::vector<int>> FaceNeighbours(const io::TriangleMesh& mesh) {
  std::vector<std::pair<std::uint64_t, int>> edges;
  edges.reserve(3 * mesh.faces.size());
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    for (int k = 0; k < 3; ++k) {
      auto a = static_cast<std::uint32_t>(mesh.faces[f][k]);
      auto b = static_cast<std::uint32_t>(mesh.faces[f][(k + 1) % 3]);
      if (a > b) std::swap(a, b);
      edges.emplace_back((static_cast<std::uint64_t>(a) << 32) | b, static_cast<int>(f));
    }
  }
  std::sort(edges.begin(), edges.end());
  std::vector<std::vector<int>> neighbours(mesh.faces.size());
  for (std::size_t i = 0; i < edges.size();) {
    std::size_t j = i;
    while (j < edges.size() && edges[j].first == edges[i].first) ++j;
    for (std::size_t x = i; x < j; ++x) {
      for (std::size_t y = i; y < j; ++y) {
        if (x != y) neighbours[edges[x].second].push_back(edges[y].second);
      }
    }
    i = j;
  }
  return neighbours;
}

bool PlanarPatchOptions::Check(std::string* why) const {
  if (!(max_angle_deg > 0 && max_angle_deg < 90)) {
    *why = "--patch-angle must lie in (0, 90) degrees";
    return false;
  }
  if (!(max_distance_m > 0) || !(min_area_m2 >= 0)) {
    *why = "--patch-distance must be > 0 and --min-patch-area >= 0";
    return false;
  }
  if (rim_rings < 0 || rim_rings > 10) {
    *why = "--rim-rings must lie in [0, 10]";
    return false;
  }
  return true;
}

namespace {

// After growing: elements outside every kept patch join the neighbouring patch whose plane they
// lie on, ring by ring (options.rim_rings); the patches keep their grown part's normal.
void AbsorbRims(const std::vector<std::vector<int>>& neighbours, const MeshMeasures& measures,
                const PlanarPatchOptions& options, PlanarPatches* patches) {
  const std::size_t nf = measures.face_areas.size();
  for (int ring = 0; ring < options.rim_rings; ++ring) {
    // Decided on the state at the start of the ring, so the order of the elements does not matter.
    std::vector<std::pair<int, int>> joins;  // element, patch
    for (std::size_t f = 0; f < nf; ++f) {
      if (patches->face_patch[f] >= 0 || measures.face_areas[f] <= 0) continue;
      int best = -1;
      double best_distance = options.max_distance_m;
      for (int g : neighbours[f]) {
        const int p = patches->face_patch[g];
        if (p < 0) continue;
        const double d = std::abs((measures.face_centroids[f] - measures.face_centroids[g])
                                      .dot(patches->patches[static_cast<std::size_t>(p)].normal));
        // The nearest plane; of equally near ones the patch grown first.
        if (d < best_distance || (d == best_distance && (best < 0 || p < best))) {
          best = p;
          best_distance = d;
        }
      }
      if (best >= 0) joins.emplace_back(static_cast<int>(f), best);
    }
    if (joins.empty()) break;
    for (const auto& [f, p] : joins) {
      PlanarPatch& patch = patches->patches[static_cast<std::size_t>(p)];
      patches->face_patch[static_cast<std::size_t>(f)] = p;
      patch.faces.push_back(f);
      patch.area_m2 += measures.face_areas[static_cast<std::size_t>(f)];
      patches->small_patch_area_m2 -= measures.face_areas[static_cast<std::size_t>(f)];
    }
  }
}

}  // namespace

PlanarPatches GrowPlanarPatches(const io::TriangleMesh& mesh, const MeshMeasures& measures,
                                const PlanarPatchOptions& options) {
  PlanarPatches out = GrowPlanarPatches(FaceNeighbours(mesh), measures, options, false);
  // Vertices, not face centroids: faces sharing an edge share two vertices and their noise.
  std::vector<std::pair<int, int>> edges;
  std::vector<int> nodes;
  for (auto& patch : out.patches) {
    edges.clear();
    for (int f : patch.faces) {
      for (int k = 0; k < 3; ++k) {
        const int a = mesh.faces[f][k], b = mesh.faces[f][(k + 1) % 3];
        edges.emplace_back(std::min(a, b), std::max(a, b));
      }
    }
    std::sort(edges.begin(), edges.end());
    edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
    patch.relief_m = Relief(edges, [&](int v) -> const Eigen::Vector3d& { return mesh.vertices.positions[v]; }, &nodes);
  }
  return out;
}

PlanarPatches GrowPlanarPatches(const std::vector<std::vector<int>>& neighbours, const MeshMeasures& measures,
                                const PlanarPatchOptions& options, bool unsigned_normals) {
  std::string why;
  if (!options.Check(&why)) throw UsageError(why);
  const std::size_t nf = measures.face_areas.size();
  if (neighbours.size() != nf) throw Error("planar patches: one neighbour list per element needed");
  const double cos_max = std::cos(options.max_angle_deg * M_PI / 180.0);
  std::vector<int> grown(nf, -1);  // index of the grown region, kept or not
  PlanarPatches out;
  out.face_patch.assign(nf, -1);
  std::deque<int> queue;
  int region = 0;
  for (std::size_t seed = 0; seed < nf; ++seed) {
    if (grown[seed] >= 0 || measures.face_areas[seed] <= 0) continue;
    PlanarPatch patch;
    Eigen::Vector3d weighted_normal = measures.face_areas[seed] * measures.face_normals[seed];
    Eigen::Vector3d weighted_centroid = measures.face_areas[seed] * measures.face_centroids[seed];
    patch.area_m2 = measures.face_areas[seed];
    patch.faces.push_back(static_cast<int>(seed));
    grown[seed] = region;
    queue.assign(1, static_cast<int>(seed));
    while (!queue.empty()) {
      const int f = queue.front();
      queue.pop_front();
      const Eigen::Vector3d normal = weighted_normal.normalized();
      const Eigen::Vector3d centroid = weighted_centroid / patch.area_m2;
      for (int g : neighbours[f]) {
        if (grown[g] >= 0 || measures.face_areas[g] <= 0) continue;
        Eigen::Vector3d ng = measures.face_normals[g];
        if (unsigned_normals && ng.dot(normal) < 0) ng = -ng;
        if (ng.dot(normal) < cos_max) continue;
        if (std::abs((measures.face_centroids[g] - centroid).dot(normal)) > options.max_distance_m) {
          continue;
        }
        grown[g] = region;
        weighted_normal += measures.face_areas[g] * ng;
        weighted_centroid += measures.face_areas[g] * measures.face_centroids[g];
        patch.area_m2 += measures.face_areas[g];
        patch.faces.push_back(g);
        queue.push_back(g);
      }
    }
    ++region;
    if (patch.area_m2 < options.min_area_m2) {
      out.small_patch_area_m2 += patch.area_m2;
      continue;
    }
    patch.normal = weighted_normal.normalized();
    patch.centroid = weighted_centroid / patch.area_m2;
    patch.grown_area_m2 = patch.area_m2;
    for (int f : patch.faces) out.face_patch[f] = static_cast<int>(out.patches.size());
    out.patches.push_back(std::move(patch));
  }
  AbsorbRims(neighbours, measures, options, &out);
  std::vector<std::pair<int, int>> pairs;
  std::vector<int> nodes;
  for (std::size_t p = 0; p < out.patches.size(); ++p) {
    pairs.clear();
    for (int f : out.patches[p].faces) {
      for (int g : neighbours[f]) {
        if (f < g && out.face_patch[g] == static_cast<int>(p)) pairs.emplace_back(f, g);
      }
    }
    out.patches[p].relief_m =
        Relief(pairs, [&](int e) -> const Eigen::Vector3d& { return measures.face_centroids[e]; }, &nodes);
  }
  return out;
}

}  // namespace tk::rockmass
