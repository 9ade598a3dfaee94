#include "face_pullout_truth.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <map>

#include "tk/core/parallel.hpp"
#include "tk/geometry/nearest_on_triangles.hpp"

namespace tk::synth::detail {
namespace {

// A truth point may move up to this many grid cells onto its exact crease: a crease between
// surfaces a few tens of degrees apart lies that far across the chamfer from the last vertex on
// the facet (with two, 24 % of the points found none).
constexpr double kMaxMoveCells = 4.0;

// The mesh's labels of the face solid (face_volume.hpp): faces [0, face_faces) are the face's.
struct FaceSolidLabels {
  const std::vector<int>& face_set;
  const std::vector<std::int64_t>& vertex_term;
  const std::vector<int>& face_region;
  std::size_t face_faces;
};

// Segments filed in a uniform grid of cells as large as the query distance (under every cell
// their bounding box touches), for "is p nearer than that to one of them".
class SegmentsNear {
 public:
  static constexpr std::size_t kNoLine = static_cast<std::size_t>(-1);
  explicit SegmentsNear(double distance) : distance_(distance) {}
  // `line` and `along` (the arc length of b along it) identify the segment for Near's exclusion.
  void Add(const Eigen::Vector3d& a, const Eigen::Vector3d& b, std::size_t line = kNoLine,
           double along = 0.0) {
    segments_.push_back({a, b, line, along});
    const Cell lo = CellOf(a.cwiseMin(b)), hi = CellOf(a.cwiseMax(b));
    for (std::int64_t x = lo[0]; x <= hi[0]; ++x)
      for (std::int64_t y = lo[1]; y <= hi[1]; ++y)
        for (std::int64_t z = lo[2]; z <= hi[2]; ++z)
          cells_[{x, y, z}].push_back(segments_.size() - 1);
  }
  // Whether p lies nearer than the distance to a segment, leaving out the segments of `line`
  // whose `along` is less than `own_reach` from p's.
  bool Near(const Eigen::Vector3d& p, std::size_t line = kNoLine, double along = 0.0,
            double own_reach = 0.0) const {
    const Cell c = CellOf(p);
    for (std::int64_t dx = -1; dx <= 1; ++dx)
      for (std::int64_t dy = -1; dy <= 1; ++dy)
        for (std::int64_t dz = -1; dz <= 1; ++dz) {
          const auto it = cells_.find({c[0] + dx, c[1] + dy, c[2] + dz});
          if (it == cells_.end()) continue;
          for (std::size_t id : it->second) {
            const Segment& k = segments_[id];
            if (line != kNoLine && k.line == line && std::abs(k.along - along) < own_reach)
              continue;
            const Eigen::Vector3d ab = k.b - k.a;
            const double t =
                std::clamp((p - k.a).dot(ab) / std::max(ab.squaredNorm(), 1e-18), 0.0, 1.0);
            if ((k.a + t * ab - p).squaredNorm() < distance_ * distance_) return true;
          }
        }
    return false;
  }

 private:
  using Cell = std::array<std::int64_t, 3>;
  struct Segment {
    Eigen::Vector3d a, b;
    std::size_t line;
    double along;
  };
  Cell CellOf(const Eigen::Vector3d& p) const {
    return {std::llround(std::floor(p.x() / distance_)),
            std::llround(std::floor(p.y() / distance_)),
            std::llround(std::floor(p.z() / distance_))};
  }
  double distance_;
  std::vector<Segment> segments_;
  std::map<Cell, std::vector<std::size_t>> cells_;
};

// A run of a line's points is a line of its own where it is at least `min_length` long: appended
// to `out` with its length.
void KeepRun(TracePolyline run, double min_length, std::vector<TracePolyline>* out) {
  run.length_m = 0;
  for (std::size_t i = 1; i < run.points.size(); ++i) {
    run.length_m += (run.points[i] - run.points[i - 1]).norm();
  }
  if (run.points.size() >= 2 && run.length_m >= min_length) out->push_back(std::move(run));
}

// KeepRun, then `run` empty for the next run of the same line (its ids and kind kept).
void FlushRun(TracePolyline* run, double min_length, std::vector<TracePolyline>* out) {
  KeepRun(*run, min_length, out);
  run->points.clear();
  run->crease_angles_deg.clear();
  run->crease_points.clear();
}

// The runs of `line`'s points i with keep(i) (with their crease angles and points, where the line
// has them), each a line where it is at least `min_length` long.
void KeepRunsWhere(const TracePolyline& line, const std::function<bool(std::size_t)>& keep,
                   double min_length, std::vector<TracePolyline>* out) {
  const bool creases = line.crease_points.size() == line.points.size();
  TracePolyline run = line;
  run.points.clear();
  run.crease_angles_deg.clear();
  run.crease_points.clear();
  for (std::size_t i = 0; i < line.points.size(); ++i) {
    if (!keep(i)) {
      FlushRun(&run, min_length, out);
      continue;
    }
    run.points.push_back(line.points[i]);
    if (creases) {
      run.crease_angles_deg.push_back(line.crease_angles_deg[i]);
      run.crease_points.push_back(line.crease_points[i]);
    }
  }
  FlushRun(&run, min_length, out);
}

// Pull-out lines closer than `near` to a longer one (or to their own course farther along) are
// the two sides of a facet narrower than a grid cell, or a line folding back across one: the mesh
// holds one crease there, so only the longer line's points stay. Each run of a line's points
// that remain is a line, where it is at least `min_length` long.
std::vector<TracePolyline> MergeCoincidentLines(std::vector<TracePolyline> lines, double near,
                                                double min_length) {
  std::stable_sort(lines.begin(), lines.end(), [](const TracePolyline& a, const TracePolyline& b) {
    return a.length_m > b.length_m;
  });
  SegmentsNear kept(near);
  const double own_reach =
      4 * near;  // a line's own points nearer than this along it are its course
  std::vector<TracePolyline> out;
  for (std::size_t l = 0; l < lines.size(); ++l) {
    const TracePolyline& line = lines[l];
    TracePolyline run;
    run.set_id = line.set_id;
    run.plane_index = line.plane_index;
    run.kind = line.kind;
    double along = 0;
    for (std::size_t i = 0; i < line.points.size(); ++i) {
      if (i > 0) along += (line.points[i] - line.points[i - 1]).norm();
      if (kept.Near(line.points[i], l, along, own_reach)) {
        FlushRun(&run, min_length, &out);
        continue;
      }
      if (!run.points.empty()) kept.Add(run.points.back(), line.points[i], l, along);
      run.points.push_back(line.points[i]);
      run.crease_angles_deg.push_back(line.crease_angles_deg[i]);
      run.crease_points.push_back(line.crease_points[i]);
    }
    FlushRun(&run, min_length, &out);
  }
  return out;
}

// The boundary lines of the labelled facets a pull-out exposes (faces whose three vertices lie on
// one joint plane): the rim where a facet meets the fracture, the corners where it meets another
// facet or the pull-out bottom. Two facets of different sets meet across the one-cell chamfer:
// that line (the two planes' intersection) is written once, for the lower set id. The points are
// the nearest points of the mesh to the exact crease: the mesh is the true surface every other
// tool sees (and the photos show), and it cuts a sharp crease off by up to a few cells.
std::vector<TracePolyline> FacetBoundaryLines(const FaceScene& scene, const FaceModel& model,
                                              const FaceSolidLabels& labels,
                                              const tk::geometry::NearestOnTriangles& onto_mesh) {
  const std::vector<int>& face_set = labels.face_set;
  const std::vector<std::int64_t>& vertex_term = labels.vertex_term;
  const std::vector<int>& face_region = labels.face_region;
  const std::size_t face_faces = labels.face_faces;
  const tk::io::TriangleMesh& mesh = scene.mesh;
  const auto& positions = mesh.vertices.positions;
  std::vector<TracePolyline> found;
  // Mesh edges of the face region with the faces on either side.
  struct EdgeFace {
    std::int64_t key;
    int face;
  };
  const auto nvert = static_cast<std::int64_t>(positions.size());
  std::vector<EdgeFace> edge_faces;
  for (std::size_t f = 0; f < face_faces; ++f) {
    if (face_region[f] != kRegionFace) continue;
    const Eigen::Vector3i& tri = mesh.faces[f];
    for (int c = 0; c < 3; ++c) {
      const std::int64_t a = tri[c], b = tri[(c + 1) % 3];
      edge_faces.push_back({std::min(a, b) * nvert + std::max(a, b), static_cast<int>(f)});
    }
  }
  std::sort(edge_faces.begin(), edge_faces.end(),
            [](const EdgeFace& x, const EdgeFace& y) { return x.key < y.key; });
  // Boundary edges per set (index k - 1).
  std::vector<std::vector<Eigen::Vector2i>> boundary(scene.sets.size());
  for (std::size_t i = 0; i + 1 < edge_faces.size(); ++i) {
    if (edge_faces[i].key != edge_faces[i + 1].key) continue;
    if (i + 2 < edge_faces.size() && edge_faces[i + 2].key == edge_faces[i].key) continue;
    const int l0 = face_set[edge_faces[i].face], l1 = face_set[edge_faces[i + 1].face];
    if (l0 == l1 || std::max(l0, l1) <= 0) continue;
    const int k = l0 > 0 && l1 > 0 ? std::min(l0, l1) : std::max(l0, l1);
    const std::int64_t key = edge_faces[i].key;
    boundary[k - 1].emplace_back(static_cast<int>(key / nvert), static_cast<int>(key % nvert));
  }
  std::vector<std::vector<int>> vertex_faces(positions.size());
  for (std::size_t f = 0; f < face_faces; ++f) {
    if (face_region[f] != kRegionFace) continue;
    for (int c = 0; c < 3; ++c) vertex_faces[mesh.faces[f][c]].push_back(static_cast<int>(f));
  }
  auto on_facet = [&](int u, int k) {
    for (int f : vertex_faces[u]) {
      if (face_set[f] == k) return true;
    }
    return false;
  };
  // The crease itself lies across the one-cell chamfer marching tetrahedra cut along it: the
  // truth point is the nearest point of the exact intersection of the facet's plane (the one its
  // boundary vertex lies on) with the surface across the chamfer. Mesh points alone (a boundary
  // vertex moved half-way to its neighbours off the facet) make a staircase of the grid's cells
  // where the line runs across the grid; they stay the fallback where no intersection is found.
  const double max_move = kMaxMoveCells * scene.options.mesh_step_m;
  struct CreasePoint {
    Eigen::Vector3d mesh, exact;
    Eigen::Vector3d facet_side = Eigen::Vector3d::Zero(), other_side = Eigen::Vector3d::Zero();
    std::int64_t term = 0, partner = 0;
    bool on_crease = false;
    const Eigen::Vector3d& best() const { return on_crease ? exact : mesh; }
  };
  auto crease_point = [&](int v, int k) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    int n = 0;
    for (int f : vertex_faces[v]) {
      if (face_set[f] == k) continue;
      for (int c = 0; c < 3; ++c) {
        const int u = mesh.faces[f][c];
        if (u != v && !on_facet(u, k)) {
          sum += positions[u];
          ++n;
        }
      }
    }
    // The mesh's normals on either side: the facet's own faces, and the faces beyond its edge
    // (the chamfer's and the other surface's: their mean leans to the other surface's side).
    auto face_normal = [&](int f) {
      const Eigen::Vector3i& t = mesh.faces[f];
      const Eigen::Vector3d e1 = positions[t[1]] - positions[t[0]];
      return Eigen::Vector3d(e1.cross(positions[t[2]] - positions[t[0]]));
    };
    CreasePoint out;
    for (int f : vertex_faces[v]) {
      if (face_set[f] == k) out.facet_side += face_normal(f);
      for (int c = 0; c < 3; ++c) {
        const int u = mesh.faces[f][c];
        if (face_set[f] == k || u == v || on_facet(u, k)) continue;
        for (int g : vertex_faces[u]) {
          if (face_set[g] != k) out.other_side += face_normal(g);
        }
      }
    }
    out.mesh = n > 0 ? Eigen::Vector3d(0.5 * (positions[v] + sum / n)) : positions[v];
    out.term = vertex_term[v];
    out.on_crease =
        model.NearestCreasePoint(out.term, out.mesh, max_move, &out.exact, &out.partner);
    return out;
  };
  // A facet's boundary across the chamfer from an earlier set's facet is that set's line.
  const double near = scene.options.mesh_step_m;
  SegmentsNear kept(near);
  for (std::size_t k = 0; k < boundary.size(); ++k) {
    std::vector<Eigen::Vector2i> edges;
    std::map<int, CreasePoint> point;  // boundary vertex -> crease point
    for (const Eigen::Vector2i& e : boundary[k]) {
      for (int c = 0; c < 2; ++c) {
        if (!point.count(e[c])) point[e[c]] = crease_point(e[c], static_cast<int>(k) + 1);
      }
      if (!kept.Near(0.5 * (point[e[0]].best() + point[e[1]].best()))) edges.push_back(e);
    }
    // Chains: from vertices where the boundary ends or branches, then closed loops.
    std::map<int, std::vector<int>> at;  // vertex -> edge ids
    for (std::size_t e = 0; e < edges.size(); ++e) {
      at[edges[e][0]].push_back(static_cast<int>(e));
      at[edges[e][1]].push_back(static_cast<int>(e));
    }
    std::vector<char> used(edges.size(), 0);
    auto walk = [&](int start_vertex, int first_edge) {
      std::vector<int> chain{start_vertex};
      int v = start_vertex, e = first_edge;
      while (e >= 0) {
        used[e] = 1;
        v = edges[e][0] == v ? edges[e][1] : edges[e][0];
        chain.push_back(v);
        e = -1;
        const std::vector<int>& next = at[v];
        if (next.size() != 2) break;  // an end or a branch point
        for (int x : next) {
          if (!used[x]) e = x;
        }
      }
      TracePolyline line;
      line.set_id = static_cast<int>(k) + 1;
      line.kind = "pullout";
      // One crease along a run of the chain: a point whose nearest crease is not the one most of
      // its four chain neighbours and itself lie on (a corner's other line, one cell away) moves
      // to that one where it can.
      const int m = static_cast<int>(chain.size());
      double coordinate = 0.0;
      for (int i = 0; i < m; ++i) {
        std::map<std::int64_t, int> votes;
        for (int j = std::max(0, i - 2); j <= std::min(m - 1, i + 2); ++j) {
          if (point[chain[j]].on_crease) ++votes[point[chain[j]].partner];
        }
        const CreasePoint& here = point[chain[i]];
        Eigen::Vector3d p = here.best();
        std::int64_t partner = here.on_crease ? here.partner : 0;
        bool exact = here.on_crease;
        for (const auto& [other, count] : votes) {
          if (count >= 3 && (!here.on_crease || other != here.partner)) {
            Eigen::Vector3d q;
            if (model.CreasePointWith(here.term, other, here.mesh, max_move, &q)) {
              p = q;
              partner = other;
              exact = true;
            }
          }
        }
        line.crease_angles_deg.push_back(
            exact ? model.CreaseAngleDeg(here.term, partner, p, here.facet_side, here.other_side)
                  : -1.0);
        line.points.push_back(onto_mesh.Nearest(p));
        line.crease_points.push_back(p);
        coordinate += model.PlaneCoordinate(static_cast<int>(k), positions[chain[i]]);
      }
      line.plane_index = std::llround(coordinate / static_cast<double>(chain.size()));
      KeepRun(std::move(line), scene.options.trace_min_m, &found);
    };
    for (int pass = 0; pass < 2; ++pass) {
      for (const auto& [v, ids] : at) {
        if (pass == 0 && ids.size() == 2) continue;
        for (int e : ids) {
          if (!used[e]) walk(v, e);
        }
      }
    }
    for (const Eigen::Vector2i& e : edges) kept.Add(point[e[0]].best(), point[e[1]].best());
  }
  return found;
}

// The boundaries of the exact solid's planes: each face vertex takes the term of Phi that is
// largest at its own position (the surface it lies on), and a plane's line is the boundary of the
// vertices on it, drawn across the triangles as an iso-line is. These reach the creases of walls
// too small to hold a labelled face: a wall lower than a grid cell, a step between two blocks.
std::vector<TracePolyline> PlaneBoundaryLines(const FaceScene& scene, const FaceModel& model,
                                              const FaceSolidLabels& labels,
                                              const tk::geometry::NearestOnTriangles& onto_mesh) {
  const std::vector<int>& face_region = labels.face_region;
  const std::size_t face_faces = labels.face_faces;
  const tk::io::TriangleMesh& mesh = scene.mesh;
  const auto& positions = mesh.vertices.positions;
  const auto nvert = static_cast<std::int64_t>(positions.size());
  std::vector<char> on_face(positions.size(), 0);
  for (std::size_t f = 0; f < face_faces; ++f) {
    if (face_region[f] != kRegionFace) continue;
    for (int c = 0; c < 3; ++c) on_face[mesh.faces[f][c]] = 1;
  }
  std::vector<TracePolyline> lines;
  const double max_move = kMaxMoveCells * scene.options.mesh_step_m;
  // A plane's two sides are one surface: the side bit of its term is dropped.
  auto surface_of = [](std::int64_t term) {
    return FaceModel::IsPlaneTerm(term)
               ? FaceModel::PlaneTerm(FaceModel::TermSet(term), FaceModel::TermPlane(term), true)
               : term;
  };
  std::vector<std::int64_t> active(positions.size(), 0);
  tk::core::ParallelFor(0, nvert, [&](std::int64_t v) {
    if (!on_face[v]) return;
    const Eigen::Vector3d& p = positions[v];
    const double a = p.dot(scene.frame.r), depth = p.dot(scene.frame.t), h = p.dot(scene.frame.u);
    active[v] = surface_of(model
                               .Phi(p, depth, model.Fracture(a, h), model.Bottom(a, h),
                                    model.MarkerClearance(a, h), max_move)
                               .term);
  });
  // Each plane's trace is the boundary of the vertices on it: a segment across every triangle with
  // one or two of its vertices there, between the middles of its two edges that leave the plane.
  // A node is such an edge; its partner is the surface at the edge's other end.
  struct Node {
    Eigen::Vector3d seed, plane_side, other_side;
    std::int64_t partner = 0;
  };
  std::map<std::int64_t, std::map<std::int64_t, Node>> nodes;  // plane -> edge key -> node
  std::map<std::int64_t, std::vector<std::pair<std::int64_t, std::int64_t>>> segments;  // per plane
  const auto& normals = mesh.vertices.normals;
  for (std::size_t f = 0; f < face_faces; ++f) {
    if (face_region[f] != kRegionFace) continue;
    const Eigen::Vector3i& tri = mesh.faces[f];
    for (int c0 = 0; c0 < 3; ++c0) {
      const std::int64_t plane = active[tri[c0]];
      if (!FaceModel::IsPlaneTerm(plane)) continue;
      bool first_of_plane = true;
      for (int c = 0; c < c0; ++c) first_of_plane &= active[tri[c]] != plane;
      if (!first_of_plane) continue;
      std::vector<std::int64_t> ends;
      for (int c = 0; c < 3; ++c) {
        const int va = tri[c], vb = tri[(c + 1) % 3];
        if ((active[va] == plane) == (active[vb] == plane)) continue;
        const int on = active[va] == plane ? va : vb, off = on == va ? vb : va;
        const std::int64_t key = std::min(va, vb) * nvert + std::max(va, vb);
        nodes[plane].try_emplace(
            key, Node{0.5 * (positions[va] + positions[vb]), normals[on].cast<double>(),
                      normals[off].cast<double>(), active[off]});
        ends.push_back(key);
      }
      if (ends.size() == 2) segments[plane].emplace_back(ends[0], ends[1]);
    }
  }
  for (const auto& [plane, segs] : segments) {
    const int k = FaceModel::TermSet(plane);
    const std::map<std::int64_t, Node>& plane_nodes = nodes.at(plane);
    std::multimap<std::int64_t, std::size_t> at;
    for (std::size_t i = 0; i < segs.size(); ++i) {
      at.emplace(segs[i].first, i);
      at.emplace(segs[i].second, i);
    }
    std::vector<char> used(segs.size(), 0);
    TracePolyline line;
    line.set_id = k + 1;
    line.kind = "pullout";
    line.plane_index = FaceModel::TermPlane(plane);
    auto add = [&](const Node& n) {
      Eigen::Vector3d q;
      const bool exact = model.CreasePointWith(plane, n.partner, n.seed, max_move, &q);
      const Eigen::Vector3d p = exact ? q : n.seed;
      line.crease_angles_deg.push_back(
          exact ? model.CreaseAngleDeg(plane, n.partner, p, n.plane_side, n.other_side) : -1.0);
      line.points.push_back(onto_mesh.Nearest(p));
      line.crease_points.push_back(p);
    };
    auto walk = [&](std::size_t first, std::int64_t from) {
      std::vector<std::int64_t> chain{from};
      std::size_t e = first;
      std::int64_t node = from;
      for (;;) {
        used[e] = 1;
        node = segs[e].first == node ? segs[e].second : segs[e].first;
        chain.push_back(node);
        bool next = false;
        for (auto [it, end] = at.equal_range(node); it != end; ++it) {
          if (!used[it->second]) {
            e = it->second;
            next = true;
            break;
          }
        }
        if (!next) break;
      }
      // Where the other side is a plane of an earlier set, the line is that set's: along runs
      // of such nodes (most of the five around a node), not at a single chamfer vertex.
      const int m = static_cast<int>(chain.size());
      std::vector<char> earlier(m);
      for (int i = 0; i < m; ++i) {
        const std::int64_t partner = plane_nodes.at(chain[i]).partner;
        earlier[i] = FaceModel::IsPlaneTerm(partner) && FaceModel::TermSet(partner) < k;
      }
      for (int i = 0; i < m; ++i) {
        int votes = 0;
        for (int j = std::max(0, i - 2); j <= std::min(m - 1, i + 2); ++j) votes += earlier[j];
        if (votes >= 3) {
          FlushRun(&line, scene.options.trace_min_m, &lines);
        } else {
          add(plane_nodes.at(chain[i]));
        }
      }
      FlushRun(&line, scene.options.trace_min_m, &lines);
    };
    for (int pass = 0; pass < 2; ++pass) {
      for (const auto& [node, id] : at) {
        if (used[id] || (pass == 0 && at.count(node) != 1)) continue;
        walk(id, node);
      }
    }
  }
  return lines;
}

}  // namespace

void PulloutTraceTruth(FaceScene& scene, const FaceModel& model, const std::vector<int>& face_set,
                       const std::vector<std::int64_t>& vertex_term,
                       const std::vector<int>& face_region, std::size_t face_faces) {
  const FaceSolidLabels labels{face_set, vertex_term, face_region, face_faces};
  std::vector<Eigen::Vector3i> face_triangles;
  for (std::size_t f = 0; f < face_faces; ++f) {
    if (face_region[f] == kRegionFace) face_triangles.push_back(scene.mesh.faces[f]);
  }
  const tk::geometry::NearestOnTriangles onto_mesh(scene.mesh.vertices.positions, face_triangles);
  std::vector<TracePolyline> found = FacetBoundaryLines(scene, model, labels, onto_mesh);
  // A plane boundary where it runs along a facet's line (its exact crease points within a cell of
  // that line's) is the same crease: only its stretches beyond the facets' lines are added.
  const double near = scene.options.mesh_step_m;
  SegmentsNear facet_creases(near);
  for (const TracePolyline& line : found) {
    for (std::size_t i = 1; i < line.points.size(); ++i) {
      facet_creases.Add(line.crease_points[i - 1], line.crease_points[i]);
    }
  }
  for (const TracePolyline& line : PlaneBoundaryLines(scene, model, labels, onto_mesh)) {
    KeepRunsWhere(
        line, [&](std::size_t i) { return !facet_creases.Near(line.crease_points[i]); },
        scene.options.trace_min_m, &found);
  }
  std::vector<double> moved;
  for (TracePolyline& line :
       MergeCoincidentLines(std::move(found), near, scene.options.trace_min_m)) {
    for (std::size_t i = 0; i < line.points.size(); ++i) {
      ++(line.crease_angles_deg[i] >= 0 ? scene.pullout_truth_exact : scene.pullout_truth_fallback);
      moved.push_back((line.points[i] - line.crease_points[i]).norm());
    }
    scene.trace_length_m += line.length_m;
    scene.traces.push_back(std::move(line));
  }
  if (!moved.empty()) {
    double sum = 0;
    for (double d : moved) sum += d;
    scene.pullout_onto_mesh_mean_m = sum / static_cast<double>(moved.size());
    const std::size_t k95 = (moved.size() - 1) * 95 / 100;
    std::nth_element(moved.begin(), moved.begin() + static_cast<std::ptrdiff_t>(k95), moved.end());
    scene.pullout_onto_mesh_p95_m = moved[k95];
    scene.pullout_onto_mesh_max_m = *std::max_element(moved.begin(), moved.end());
  }
}

void DropGroovesAlongTheirPullouts(FaceScene& scene, double reach, double min_length) {
  std::map<std::pair<int, std::int64_t>, SegmentsNear> pullouts;
  for (const TracePolyline& line : scene.traces) {
    if (line.kind != "pullout") continue;
    SegmentsNear& near = pullouts.try_emplace({line.set_id, line.plane_index}, reach).first->second;
    for (std::size_t i = 1; i < line.points.size(); ++i)
      near.Add(line.points[i - 1], line.points[i]);
  }
  std::vector<TracePolyline> kept;
  for (TracePolyline& line : scene.traces) {
    const auto it = pullouts.find({line.set_id, line.plane_index});
    if (line.kind != "groove" || it == pullouts.end()) {
      kept.push_back(std::move(line));
      continue;
    }
    KeepRunsWhere(
        line, [&](std::size_t i) { return !it->second.Near(line.points[i]); }, min_length, &kept);
  }
  scene.traces = std::move(kept);
  scene.trace_length_m = 0;
  for (const TracePolyline& line : scene.traces) scene.trace_length_m += line.length_m;
}

}  // namespace tk::synth::detail
