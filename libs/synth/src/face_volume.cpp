#include "face_volume.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>

#include "tk/core/parallel.hpp"

namespace tk::synth::detail {
namespace {

using PhiValue = FaceModel::PhiValue;

// Blocks nearer than this enter Phi at a node: more than the longest tetrahedron edge (the cube
// diagonal, sqrt(3) steps), so both ends of an edge crossing a joint plane see that plane's term.
constexpr double kBandSteps = 2.0;
constexpr std::int64_t kMixedTerm = std::numeric_limits<std::int64_t>::min();
constexpr int kRefineIterations = 4;     // regula falsi on the curved terms (fracture, bottom)
constexpr double kBehindM = 1e-6;        // vertex_cell: the block this far behind the surface
constexpr double kMinTwiceAreaM2 = 1e-12;  // drop triangles of zero area (a node on the surface)

// Kuhn (Freudenthal) split of a cube into six tetrahedra 0 - e_x - e_x + e_y - 7 over the axis
// orders; corner bits: 1 = +a, 2 = +h, 4 = +s. The face diagonals of neighbouring cubes match.
constexpr int kTets[6][4] = {{0, 1, 3, 7}, {0, 1, 5, 7}, {0, 2, 3, 7},
                             {0, 2, 6, 7}, {0, 4, 5, 7}, {0, 4, 6, 7}};

}  // namespace

FaceSurfaceMesh MeshFaceSolid(FaceModel& model, const TunnelFrame& frame, const FaceGrid& g,
                              std::vector<std::uint64_t>* pulled_blocks,
                              tk::core::Progress& progress) {
  const int na = g.na, nh = g.nh;
  const double step = g.step;
  const std::size_t ncol = static_cast<std::size_t>(na) * nh;
  auto column = [&](int i, int j) { return static_cast<std::size_t>(j) * na + i; };

  // ---- Columns: fracture depth, marker clearance, and the pulled-out blocks the ray march
  // reaches from each column.
  std::vector<double> fracture(ncol, 0.0), bottom(ncol, 0.0), clearance(ncol, 0.0);
  std::vector<std::vector<std::uint64_t>> visited(nh);
  model.UsePulledBlocks(nullptr);
  progress.Start("face columns", static_cast<std::uint64_t>(nh));
  tk::core::ParallelFor(0, nh, [&](std::int64_t jj) {
    const int j = static_cast<int>(jj);
    for (int i = 0; i < na; ++i) {
      if (!g.column_active[column(i, j)]) continue;
      const double a = g.a_min + i * step, h = g.h_min + j * step;
      fracture[column(i, j)] = model.Fracture(a, h);
      bottom[column(i, j)] = model.Bottom(a, h);
      clearance[column(i, j)] = model.MarkerClearance(a, h);
      model.Surface(a, h, &visited[j]);
    }
    progress.Advance();
  });
  progress.Finish();
  pulled_blocks->clear();
  for (const auto& row : visited) pulled_blocks->insert(pulled_blocks->end(), row.begin(), row.end());
  std::sort(pulled_blocks->begin(), pulled_blocks->end());
  pulled_blocks->erase(std::unique(pulled_blocks->begin(), pulled_blocks->end()),
                       pulled_blocks->end());
  model.UsePulledBlocks(pulled_blocks);

  double s_lo = std::numeric_limits<double>::max(), s_hi = -s_lo;
  for (std::size_t c = 0; c < ncol; ++c) {
    if (!g.column_active[c]) continue;
    s_lo = std::min(s_lo, fracture[c]);
    s_hi = std::max(s_hi, bottom[c]);
  }
  FaceSurfaceMesh out;
  if (s_lo > s_hi) return out;
  s_lo -= 2.0 * step;
  s_hi += 2.0 * step;
  const int nl = static_cast<int>(std::ceil((s_hi - s_lo) / step)) + 1;
  const double band = kBandSteps * step;

  // ---- Phi on two layers at a time; marching tetrahedra on the slab between them.
  std::vector<PhiValue> lower(ncol), upper(ncol);
  auto compute_layer = [&](int l, std::vector<PhiValue>& values) {
    const double s = s_lo + l * step;
    tk::core::ParallelFor(0, nh, [&](std::int64_t jj) {
      const int j = static_cast<int>(jj);
      for (int i = 0; i < na; ++i) {
        const std::size_t c = column(i, j);
        if (!g.column_active[c]) continue;
        const Eigen::Vector3d p = frame.World(g.a_min + i * step, s, g.h_min + j * step);
        values[c] = model.Phi(p, s, fracture[c], bottom[c], clearance[c], band);
      }
    });
  };
  std::unordered_map<std::int64_t, int> vertex_of_edge;
  std::vector<std::int64_t> vertex_term;
  std::vector<Eigen::Vector3d> vertex_ash;  // tunnel coordinates (a, s, h) of each vertex
  auto node_key = [&](int i, int j, int l) {
    return (static_cast<std::int64_t>(l) * nh + j) * na + i;
  };

  progress.Start("face solid", static_cast<std::uint64_t>(nl));
  compute_layer(0, lower);
  for (int l = 0; l + 1 < nl; ++l) {
    compute_layer(l + 1, upper);
    for (int j = 0; j + 1 < nh; ++j) {
      for (int i = 0; i + 1 < na; ++i) {
        if (!g.column_active[column(i, j)] || !g.column_active[column(i + 1, j)] ||
            !g.column_active[column(i, j + 1)] || !g.column_active[column(i + 1, j + 1)]) {
          continue;
        }
        PhiValue value[8];
        int air_count = 0;
        for (int c = 0; c < 8; ++c) {
          const std::vector<PhiValue>& layer = (c & 4) ? upper : lower;
          value[c] = layer[column(i + (c & 1), j + ((c >> 1) & 1))];
          air_count += value[c].value > 0.0;
        }
        if (air_count == 0 || air_count == 8) continue;
        auto corner_ash = [&](int c) {
          return Eigen::Vector3d(g.a_min + (i + (c & 1)) * step, s_lo + (l + ((c >> 2) & 1)) * step,
                                 g.h_min + (j + ((c >> 1) & 1)) * step);
        };
        auto world = [&](const Eigen::Vector3d& ash) {
          return frame.World(ash.x(), ash.y(), ash.z());
        };
        // The vertex on the edge between corners c0 and c1 (one a subset of the other's bits).
        auto edge_vertex = [&](int c0, int c1) {
          if ((c0 & c1) != c0) std::swap(c0, c1);
          const std::int64_t key =
              node_key(i + (c0 & 1), j + ((c0 >> 1) & 1), l + ((c0 >> 2) & 1)) * 8 + (c0 ^ c1);
          auto [it, inserted] = vertex_of_edge.emplace(key, 0);
          if (!inserted) return it->second;
          const PhiValue& v0 = value[c0];
          const PhiValue& v1 = value[c1];
          const Eigen::Vector3d x0 = corner_ash(c0), x1 = corner_ash(c1);
          double lambda = v0.value / (v0.value - v1.value);
          std::int64_t term = kMixedTerm;
          if (v0.term == v1.term) {
            term = v0.term;
            if (!FaceModel::IsPlaneTerm(term)) {  // planes: exact already (linear along the edge)
              double l0 = 0.0, l1 = 1.0, f0 = v0.value, f1 = v1.value;
              for (int it_refine = 0; it_refine < kRefineIterations; ++it_refine) {
                const Eigen::Vector3d x = x0 + lambda * (x1 - x0);
                const double f = model.TermValue(term, world(x), x.x(), x.y(), x.z());
                if (f == 0.0) break;
                if ((f > 0.0) == (f0 > 0.0)) {
                  l0 = lambda, f0 = f;
                } else {
                  l1 = lambda, f1 = f;
                }
                lambda = l0 + (l1 - l0) * f0 / (f0 - f1);
              }
            }
          }
          lambda = std::clamp(lambda, 0.0, 1.0);
          const Eigen::Vector3d x = x0 + lambda * (x1 - x0);
          it->second = static_cast<int>(out.positions.size());
          out.positions.push_back(world(x));
          vertex_ash.push_back(x);
          vertex_term.push_back(term);
          return it->second;
        };
        for (const auto& tet : kTets) {
          int air[4], rock[4], n_air = 0, n_rock = 0;
          Eigen::Vector3d toward_air = Eigen::Vector3d::Zero();
          for (int q = 0; q < 4; ++q) {
            if (value[tet[q]].value > 0.0) {
              air[n_air++] = tet[q];
            } else {
              rock[n_rock++] = tet[q];
            }
          }
          if (n_air == 0 || n_rock == 0) continue;
          for (int q = 0; q < n_air; ++q) toward_air += world(corner_ash(air[q])) / n_air;
          for (int q = 0; q < n_rock; ++q) toward_air -= world(corner_ash(rock[q])) / n_rock;
          int poly[4], n_poly = 0;
          if (n_air == 1) {
            for (int q = 0; q < 3; ++q) poly[n_poly++] = edge_vertex(air[0], rock[q]);
          } else if (n_rock == 1) {
            for (int q = 0; q < 3; ++q) poly[n_poly++] = edge_vertex(rock[0], air[q]);
          } else {
            poly[0] = edge_vertex(air[0], rock[0]);
            poly[1] = edge_vertex(air[0], rock[1]);
            poly[2] = edge_vertex(air[1], rock[1]);
            poly[3] = edge_vertex(air[1], rock[0]);
            n_poly = 4;
          }
          for (int t = 0; t + 2 < n_poly; ++t) {
            Eigen::Vector3i tri(poly[0], poly[t + 1], poly[t + 2]);
            const Eigen::Vector3d n = (out.positions[tri[1]] - out.positions[tri[0]])
                                          .cross(out.positions[tri[2]] - out.positions[tri[0]]);
            if (n.norm() < kMinTwiceAreaM2) continue;
            if (n.dot(toward_air) < 0.0) std::swap(tri[1], tri[2]);
            out.faces.push_back(tri);
          }
        }
      }
    }
    std::swap(lower, upper);
    progress.Advance();
  }
  progress.Finish();

  // ---- Labels: a face lies on a joint plane when its three vertices do (same plane term).
  const std::size_t nv = out.positions.size();
  out.face_set.resize(out.faces.size());
  out.vertex_open.assign(nv, 0.0f);
  std::vector<Eigen::Vector3d> normal_sum(nv, Eigen::Vector3d::Zero());
  std::vector<double> vertex_area(nv, 0.0), curvature_sum(nv, 0.0);
  std::unordered_map<std::int64_t, std::pair<int, int>> edge_faces;  // first face, its 3rd vertex
  edge_faces.reserve(3 * out.faces.size() / 2 + 1);
  for (std::size_t f = 0; f < out.faces.size(); ++f) {
    const Eigen::Vector3i& tri = out.faces[f];
    const std::int64_t t0 = vertex_term[tri[0]];
    const bool plane = FaceModel::IsPlaneTerm(t0) && vertex_term[tri[1]] == t0 &&
                       vertex_term[tri[2]] == t0;
    out.face_set[f] = plane ? FaceModel::TermSet(t0) + 1 : kSetFaceOther;
    bool near_pullout = false;
    for (int c = 0; c < 3; ++c) near_pullout |= vertex_term[tri[c]] != FaceModel::kTermFront;
    const Eigen::Vector3d n = (out.positions[tri[1]] - out.positions[tri[0]])
                                  .cross(out.positions[tri[2]] - out.positions[tri[0]]);
    for (int c = 0; c < 3; ++c) {
      if (near_pullout) out.vertex_open[tri[c]] = 1.0f;
      normal_sum[tri[c]] += n;
      vertex_area[tri[c]] += n.norm() / 6.0;
    }
  }
  // Discrete mean curvature where no analytic one applies: sum over the edges at a vertex of
  // |e| theta_e / 4 (theta the signed dihedral angle, > 0 convex toward the air) over a third of
  // the area of its faces.
  const Eigen::Vector3d* pos = out.positions.data();
  for (std::size_t f = 0; f < out.faces.size(); ++f) {
    const Eigen::Vector3i& tri = out.faces[f];
    for (int c = 0; c < 3; ++c) {
      const int va = tri[c], vb = tri[(c + 1) % 3], vc = tri[(c + 2) % 3];
      const std::int64_t key =
          static_cast<std::int64_t>(std::min(va, vb)) * static_cast<std::int64_t>(nv) +
          std::max(va, vb);
      auto [it, inserted] = edge_faces.emplace(key, std::make_pair(static_cast<int>(f), vc));
      if (inserted) continue;
      const Eigen::Vector3i& other = out.faces[it->second.first];
      const Eigen::Vector3d n1 =
          (pos[other[1]] - pos[other[0]]).cross(pos[other[2]] - pos[other[0]]).normalized();
      const Eigen::Vector3d n2 =
          (pos[tri[1]] - pos[tri[0]]).cross(pos[tri[2]] - pos[tri[0]]).normalized();
      double theta = std::acos(std::clamp(n1.dot(n2), -1.0, 1.0));
      if ((pos[vc] - pos[va]).dot(n1) > 0.0) theta = -theta;  // concave
      const double contribution = 0.25 * (pos[vb] - pos[va]).norm() * theta;
      curvature_sum[va] += contribution;
      curvature_sum[vb] += contribution;
    }
  }
  out.curvature.assign(nv, 0.0);
  out.vertex_cell.resize(nv);
  tk::core::ParallelFor(0, static_cast<std::int64_t>(nv), [&](std::int64_t vv) {
    const std::size_t v = static_cast<std::size_t>(vv);
    const std::int64_t term = vertex_term[v];
    if (term == FaceModel::kTermFront) {
      out.curvature[v] = model.FractureMeanCurvature(vertex_ash[v].x(), vertex_ash[v].z());
    } else if (term == FaceModel::kTermBottom) {
      out.curvature[v] = model.BottomMeanCurvature(vertex_ash[v].x(), vertex_ash[v].z());
    } else if (FaceModel::IsPlaneTerm(term)) {
      out.curvature[v] = 0.0;
    } else if (vertex_area[v] > 0.0) {
      out.curvature[v] = curvature_sum[v] / vertex_area[v];
    }
    const double len = normal_sum[v].norm();
    const Eigen::Vector3d inward = len > 0 ? Eigen::Vector3d(-normal_sum[v] / len) : frame.t;
    out.vertex_cell[v] = model.Cell(out.positions[v] + kBehindM * inward);
  });
  out.vertex_term = std::move(vertex_term);
  return out;
}

}  // namespace tk::synth::detail
