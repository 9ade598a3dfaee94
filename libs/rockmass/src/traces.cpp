#include "tk/rockmass/traces.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <queue>
#include <unordered_map>

#include "tk/core/error.hpp"
#include "tk/rockmass/mesh_measures.hpp"
#include "tk/rockmass/planar_patches.hpp"
#include "tk/rockmass/triangle_normals.hpp"
#include "trace_graph.hpp"
#include "trace_skeleton.hpp"

namespace tk::rockmass {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Min-max (eq. 6) or quantile-clipped normalisation to [0, 1], its span at least `floor` and, when
// `cap` > 0, at most `cap` (values above lo + cap clip to 1).
std::vector<double> Normalise(const std::vector<double>& x, const TraceOptions& o, double floor,
                              double cap = 0) {
  std::vector<double> out(x.size(), 0.0);
  if (x.empty()) return out;
  double lo = *std::min_element(x.begin(), x.end());
  double hi = *std::max_element(x.begin(), x.end());
  if (o.normalisation == TraceNormalisation::kQuantile) {
    std::vector<double> sorted = x;
    const std::size_t k = std::min(sorted.size() - 1,
                                   static_cast<std::size_t>(o.quantile * (sorted.size() - 1)));
    std::nth_element(sorted.begin(), sorted.begin() + k, sorted.end());
    hi = sorted[k];
  }
  double span = std::max(hi - lo, floor);
  if (cap > 0) span = std::min(span, std::max(cap, floor));
  span += o.delta;
  for (std::size_t i = 0; i < x.size(); ++i) out[i] = std::clamp((x[i] - lo) / span, 0.0, 1.0);
  return out;
}

// Per vertex the area-weighted mean of the unit vertex normals within `radius` (straight-line
// from the vertex, flooded over the mesh graph, so the two sides of a thin plate do not mix).
std::vector<Eigen::Vector3d> AveragedNormals(const TraceGraph& g,
                                             const std::vector<Eigen::Vector3d>& pos,
                                             const MeshMeasures& measures, double radius) {
  const int nv = static_cast<int>(pos.size());
  std::vector<Eigen::Vector3d> out = measures.vertex_normals;
  std::vector<int> stamp(nv, -1), queue;
  for (int v = 0; v < nv; ++v) {
    Eigen::Vector3d n = Eigen::Vector3d::Zero();
    queue.assign(1, v);
    stamp[v] = v;
    for (std::size_t q = 0; q < queue.size(); ++q) {
      const int x = queue[q];
      if (measures.vertex_normals[x].norm() > 0) {
        n += measures.vertex_areas[x] * measures.vertex_normals[x].normalized();
      }
      for (int i = g.start[x]; i < g.start[x + 1]; ++i) {
        const int u = g.to[i];
        if (stamp[u] == v || (pos[u] - pos[v]).norm() > radius) continue;
        stamp[u] = v;
        queue.push_back(u);
      }
    }
    if (n.norm() > 0) out[v] = n.normalized();
  }
  return out;
}

// Dijkstra with reusable arrays: only touched entries are reset between searches.
class PathSearch {
 public:
  PathSearch(const TraceGraph& g, const std::vector<double>& cost)
      : g_(g), cost_(cost), dist_(g.start.size() - 1, kInf), prev_(g.start.size() - 1, -1),
        allowed_(g.start.size() - 1, 0), target_(g.start.size() - 1, 0) {}

  // The candidate paths of one connected vertex set: the two ends of its longest geodesic joined
  // by a min-cost path, then, branch by branch, the set's vertex farthest from the paths so far
  // joined to them, while it lies at least `min_branch_m` away. The paths stay in the set unless
  // `o.free_paths`.
  void AddSetPaths(const std::vector<int>& members, double min_branch_m, const TraceOptions& o,
                   std::vector<std::vector<int>>* paths) {
    if (members.size() < 3) return;
    for (int v : members) allowed_[v] = 1;
    const std::vector<char>* within = o.free_paths ? nullptr : &allowed_;
    double extent = 0;
    const int end_a = Farthest({members.front()}, allowed_, &extent);
    const int end_b = Farthest({end_a}, allowed_, &extent);
    if (extent >= o.min_length_m) {
      target_[end_b] = 1;
      std::vector<int> path = Run(end_a, target_, within);
      target_[end_b] = 0;
      std::vector<int> tree = path;
      if (!path.empty()) paths->push_back(std::move(path));
      for (int branch = 0; branch < o.max_branches && !tree.empty(); ++branch) {
        double reach = 0;
        const int tip = Farthest(tree, allowed_, &reach);
        if (reach < min_branch_m) break;
        for (int v : tree) target_[v] = 1;
        std::vector<int> arm = Run(tip, target_, within);
        for (int v : tree) target_[v] = 0;
        if (arm.empty()) break;
        tree.insert(tree.end(), arm.begin(), arm.end());
        paths->push_back(std::move(arm));
      }
    }
    for (int v : members) allowed_[v] = 0;
  }

  // Min-cost path from `source` to the first vertex with target[v] set; `allowed` (when given)
  // restricts the vertices entered. Returns the path source..target, empty when unreachable.
  std::vector<int> Run(int source, const std::vector<char>& target,
                       const std::vector<char>* allowed = nullptr, const std::vector<double>* w = nullptr) {
    Reset();
    const std::vector<double>& weight = w ? *w : cost_;
    using Item = std::pair<double, int>;
    std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
    Touch(source);
    dist_[source] = 0;
    queue.emplace(0.0, source);
    int reached = -1;
    while (!queue.empty()) {
      const auto [d, v] = queue.top();
      queue.pop();
      if (d > dist_[v]) continue;
      if (target[v] && v != source) {
        reached = v;
        break;
      }
      for (int i = g_.start[v]; i < g_.start[v + 1]; ++i) {
        const int u = g_.to[i];
        if (allowed && !(*allowed)[u]) continue;
        const double nd = d + weight[g_.edge[i]];
        if (nd < dist_[u]) {
          Touch(u);
          dist_[u] = nd;
          prev_[u] = v;
          queue.emplace(nd, u);
        }
      }
    }
    std::vector<int> path;
    if (reached < 0) return path;
    for (int v = reached; v >= 0; v = prev_[v]) path.push_back(v);
    std::reverse(path.begin(), path.end());
    return path;
  }

  // Distances (by edge length) from `sources` within `allowed`; returns the farthest vertex.
  int Farthest(const std::vector<int>& sources, const std::vector<char>& allowed, double* best) {
    Reset();
    using Item = std::pair<double, int>;
    std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
    for (int s : sources) {
      Touch(s);
      dist_[s] = 0;
      queue.emplace(0.0, s);
    }
    int far = sources.empty() ? -1 : sources.front();
    *best = 0;
    while (!queue.empty()) {
      const auto [d, v] = queue.top();
      queue.pop();
      if (d > dist_[v]) continue;
      if (d > *best) {
        *best = d;
        far = v;
      }
      for (int i = g_.start[v]; i < g_.start[v + 1]; ++i) {
        const int u = g_.to[i];
        if (!allowed[u]) continue;
        const double nd = d + g_.length[g_.edge[i]];
        if (nd < dist_[u]) {
          Touch(u);
          dist_[u] = nd;
          queue.emplace(nd, u);
        }
      }
    }
    return far;
  }

 private:
  void Touch(int v) {
    if (dist_[v] == kInf && prev_[v] == -1) touched_.push_back(v);
  }
  void Reset() {
    for (int v : touched_) {
      dist_[v] = kInf;
      prev_[v] = -1;
    }
    touched_.clear();
  }
  const TraceGraph& g_;
  const std::vector<double>& cost_;
  std::vector<double> dist_;
  std::vector<int> prev_;
  std::vector<int> touched_;
  std::vector<char> allowed_, target_;  // AddSetPaths' scratch, all 0 between calls
};

// The vertices within `reach` metres (straight-line) of an accepted trace's vertex, flooded over
// the mesh from the trace, grown trace by trace.
class NearTraces {
 public:
  NearTraces(const TraceGraph& g, const std::vector<Eigen::Vector3d>& pos, double reach)
      : g_(g), pos_(pos), reach_(reach), dist_(pos.size(), kInf),
        dir_(pos.size(), Eigen::Vector3d::Zero()) {}
  // Within reach of a trace and running alongside it: the trace's direction at its nearest vertex
  // within acos(cos_min) of `dir` (either way).
  bool Alongside(int v, const Eigen::Vector3d& dir, double cos_min) const {
    return dist_[v] <= reach_ && std::abs(dir_[v].dot(dir)) >= cos_min;
  }
  void Add(const std::vector<int>& vertices) {
    std::vector<std::pair<int, int>> queue;  // vertex, the trace vertex it was reached from
    for (std::size_t k = 0; k < vertices.size(); ++k) {
      const int v = vertices[k];
      dist_[v] = 0;
      dir_[v] = Direction(vertices, k);
      queue.emplace_back(v, v);
    }
    for (std::size_t q = 0; q < queue.size(); ++q) {
      const auto [v, from] = queue[q];
      for (int i = g_.start[v]; i < g_.start[v + 1]; ++i) {
        const int u = g_.to[i];
        const double d = (pos_[u] - pos_[from]).norm();
        if (d <= reach_ && d < dist_[u]) {
          dist_[u] = d;
          dir_[u] = dir_[from];
          queue.emplace_back(u, from);
        }
      }
    }
  }
  // Unit direction of `path` at its k-th vertex, over four vertices either side (a path on mesh
  // edges zigzags from edge to edge).
  Eigen::Vector3d Direction(const std::vector<int>& path, std::size_t k) const {
    constexpr std::size_t kSpan = 4;
    const Eigen::Vector3d d = pos_[path[std::min(path.size() - 1, k + kSpan)]] -
                              pos_[path[k >= kSpan ? k - kSpan : 0]];
    return d.norm() > 0 ? Eigen::Vector3d(d.normalized()) : Eigen::Vector3d::Zero();
  }

 private:
  const TraceGraph& g_;
  const std::vector<Eigen::Vector3d>& pos_;
  double reach_;
  std::vector<double> dist_;
  std::vector<Eigen::Vector3d> dir_;  // the direction of the trace that reached the vertex
};

double PolylineLength(const std::vector<Eigen::Vector3d>& line) {
  double len = 0;
  for (std::size_t i = 1; i < line.size(); ++i) len += (line[i] - line[i - 1]).norm();
  return len;
}

// Uniform grid hash of segments for nearest-distance queries.
class SegmentGrid {
 public:
  SegmentGrid(const std::vector<std::vector<Eigen::Vector3d>>& lines, double cell)
      : cell_(cell) {
    for (const auto& line : lines) {
      for (std::size_t i = 1; i < line.size(); ++i) {
        const int id = static_cast<int>(a_.size());
        a_.push_back(line[i - 1]);
        b_.push_back(line[i]);
        const Eigen::Vector3d lo = line[i - 1].cwiseMin(line[i]), hi = line[i - 1].cwiseMax(line[i]);
        const Eigen::Vector3i l = Key(lo), h = Key(hi);
        for (int x = l.x(); x <= h.x(); ++x)
          for (int y = l.y(); y <= h.y(); ++y)
            for (int z = l.z(); z <= h.z(); ++z) cells_[Hash(x, y, z)].push_back(id);
      }
    }
  }
  // Whether a segment lies within `tol` (tol <= cell) of p.
  bool Near(const Eigen::Vector3d& p, double tol) const {
    const Eigen::Vector3i k = Key(p);
    for (int x = k.x() - 1; x <= k.x() + 1; ++x)
      for (int y = k.y() - 1; y <= k.y() + 1; ++y)
        for (int z = k.z() - 1; z <= k.z() + 1; ++z) {
          const auto it = cells_.find(Hash(x, y, z));
          if (it == cells_.end()) continue;
          for (int id : it->second) {
            const Eigen::Vector3d ab = b_[id] - a_[id];
            const double len2 = ab.squaredNorm();
            const double t = len2 > 0 ? std::clamp((p - a_[id]).dot(ab) / len2, 0.0, 1.0) : 0.0;
            if ((a_[id] + t * ab - p).squaredNorm() <= tol * tol) return true;
          }
        }
    return false;
  }

 private:
  Eigen::Vector3i Key(const Eigen::Vector3d& p) const {
    return Eigen::Vector3i(static_cast<int>(std::floor(p.x() / cell_)),
                           static_cast<int>(std::floor(p.y() / cell_)),
                           static_cast<int>(std::floor(p.z() / cell_)));
  }
  static std::int64_t Hash(int x, int y, int z) {
    return (static_cast<std::int64_t>(x) * 73856093) ^ (static_cast<std::int64_t>(y) * 19349663) ^
           (static_cast<std::int64_t>(z) * 83492791);
  }
  double cell_;
  std::vector<Eigen::Vector3d> a_, b_;
  std::unordered_map<std::int64_t, std::vector<int>> cells_;
};

// Length of segment a-b within `tol` of `other`, sampled every tol / 4.
double LengthNear(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const SegmentGrid& other,
                  double tol) {
  const Eigen::Vector3d ab = b - a;
  const double len = ab.norm();
  const int n = std::max(1, static_cast<int>(std::ceil(len / (tol / 4))));
  double near = 0;
  for (int s = 0; s < n; ++s) {
    if (other.Near(a + ((s + 0.5) / n) * ab, tol)) near += len / n;
  }
  return near;
}

// Share of the length of `lines` within `tol` of `other`.
double ShareNear(const std::vector<std::vector<Eigen::Vector3d>>& lines, const SegmentGrid& other,
                 double tol, double* total) {
  double near = 0;
  *total = 0;
  for (const auto& line : lines) {
    for (std::size_t i = 1; i < line.size(); ++i) {
      near += LengthNear(line[i - 1], line[i], other, tol);
      *total += (line[i] - line[i - 1]).norm();
    }
  }
  return *total > 0 ? near / *total : 0.0;
}

}  // namespace

const char* TraceCostFormName(TraceCostForm form) {
  return form == TraceCostForm::kProduct ? "product" : "inverse";
}
TraceCostForm TraceCostFormFromName(const std::string& name) {
  if (name == "product") return TraceCostForm::kProduct;
  if (name == "inverse") return TraceCostForm::kInverse;
  throw UsageError("--cost: unknown form '" + name + "' (product or inverse)");
}
const char* TraceCandidatesName(TraceCandidates c) {
  switch (c) {
    case TraceCandidates::kSkeleton: return "skeleton";
    case TraceCandidates::kRegions: return "regions";
    case TraceCandidates::kBoth: break;
  }
  return "both";
}
TraceCandidates TraceCandidatesFromName(const std::string& name) {
  if (name == "both") return TraceCandidates::kBoth;
  if (name == "skeleton") return TraceCandidates::kSkeleton;
  if (name == "regions") return TraceCandidates::kRegions;
  throw UsageError("--candidates: unknown '" + name + "' (both, skeleton or regions)");
}
const char* TraceNormalisationName(TraceNormalisation n) {
  return n == TraceNormalisation::kMinMax ? "minmax" : "quantile";
}
TraceNormalisation TraceNormalisationFromName(const std::string& name) {
  if (name == "minmax") return TraceNormalisation::kMinMax;
  if (name == "quantile") return TraceNormalisation::kQuantile;
  throw UsageError("--normalisation: unknown '" + name + "' (minmax or quantile)");
}

bool TraceOptions::Check(std::string* why) const {
  auto fail = [&](const char* text) {
    *why = text;
    return false;
  };
  if (!(weight_curvature >= 0 && weight_normal >= 0 && weight_curvature + weight_normal > 0)) {
    return fail("--weight-curvature and --weight-normal must be >= 0, not both 0");
  }
  if (cost == TraceCostForm::kProduct && (weight_curvature > 1 || weight_normal > 1)) {
    return fail("with --cost product the weights must be in [0, 1]");
  }
  if (!(epsilon > 0 && epsilon <= 10)) return fail("--epsilon must be in (0, 10]");
  if (!(quantile > 0.5 && quantile <= 1)) return fail("--quantile must be in (0.5, 1]");
  if (!(delta > 0)) return fail("delta must be > 0");
  if (!(min_curvature_span >= 0) || !(min_angle_span_deg >= 0 && min_angle_span_deg <= 180)) {
    return fail("--min-curvature-span must be >= 0 and --min-angle-span-deg in [0, 180]");
  }
  if (!(max_angle_span_deg >= 0 && max_angle_span_deg <= 180)) {
    return fail("--max-angle-span-deg must be in [0, 180] (0 = no cap)");
  }
  if (!(path_angle_span_deg >= 0 && path_angle_span_deg <= 180)) {
    return fail("--path-angle-span-deg must be in [0, 180] (0 = no cap)");
  }
  if (!(response_threshold > 0 && response_threshold < 1)) {
    return fail("--threshold must be in (0, 1)");
  }
  if (!(min_length_m >= 0)) return fail("--min-length-m must be >= 0");
  if (!(normal_radius_m >= 0) && normal_radius_m != kAutoNormalRadius) {
    return fail("--normal-radius-m must be >= 0, or -1 (from the mesh's normal noise)");
  }
  if (!(min_branch_m >= 0)) return fail("--min-branch-m must be >= 0");
  if (!(skeleton_branch_m >= 0)) return fail("--skeleton-branch-m must be >= 0");
  if (!(min_support >= 0 && min_support <= 1)) return fail("--min-support must be in [0, 1]");
  if (!(duplicate_m >= 0 && duplicate_m <= 10)) return fail("--duplicate-m must be in [0, 10]");
  if (!(duplicate_angle_deg >= 0 && duplicate_angle_deg <= 90)) {
    return fail("--duplicate-angle-deg must be in [0, 90]");
  }
  if (!(duplicate_share > 0 && duplicate_share <= 1)) {
    return fail("--duplicate-share must be in (0, 1]");
  }
  if (!(end_trim >= 0 && end_trim <= 1)) return fail("--end-trim must be in [0, 1]");
  if (!(grow_threshold >= 0 && grow_threshold < 1)) return fail("--grow-threshold must be in [0, 1)");
  if (max_branches < 0 || max_branches > 1000) return fail("--max-branches must be in [0, 1000]");
  if (smooth_half_window < 0 || smooth_half_window > 50) return fail("--smooth must be in [0, 50]");
  if (!(up.norm() > 0) || !up.allFinite()) return fail("--up must be a non-zero vector");
  return curvature.Check(why);
}

TraceStatistics ComputeTraceStatistics(
    const io::TriangleMesh& mesh, const std::vector<std::vector<Eigen::Vector3d>>& polylines) {
  TraceStatistics st;
  const MeshMeasures measures = ComputeMeshMeasures(mesh);
  Eigen::Vector3d n = Eigen::Vector3d::Zero();
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    n += measures.face_areas[f] * measures.face_normals[f];
  }
  if (n.norm() > 0) st.mean_normal = n.normalized();
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    st.projected_area_m2 += measures.face_areas[f] * std::abs(measures.face_normals[f].dot(st.mean_normal));
  }
  std::vector<double> lengths;
  const Eigen::Matrix3d project = Eigen::Matrix3d::Identity() - st.mean_normal * st.mean_normal.transpose();
  for (const auto& line : polylines) {
    lengths.push_back(PolylineLength(line));
    for (std::size_t i = 1; i < line.size(); ++i) {
      st.projected_length_m += (project * (line[i] - line[i - 1])).norm();
    }
  }
  st.count = lengths.size();
  st.histogram.assign(25, 0);
  if (!lengths.empty()) {
    std::sort(lengths.begin(), lengths.end());
    st.total_length_m = std::accumulate(lengths.begin(), lengths.end(), 0.0);
    st.mean_m = st.total_length_m / lengths.size();
    st.min_m = lengths.front();
    st.max_m = lengths.back();
    const std::size_t n2 = lengths.size() / 2;
    st.median_m = lengths.size() % 2 ? lengths[n2] : 0.5 * (lengths[n2 - 1] + lengths[n2]);
    double var = 0;
    std::size_t mid = 0, over = 0;
    for (double l : lengths) {
      var += (l - st.mean_m) * (l - st.mean_m);
      if (l >= 0.1 && l <= 0.9) ++mid;
      if (l > 1.0) ++over;
      const auto bin = std::min<std::size_t>(st.histogram.size() - 1,
                                             static_cast<std::size_t>(l / st.histogram_bin_m));
      ++st.histogram[bin];
    }
    st.std_m = std::sqrt(var / lengths.size());
    st.share_0p1_to_0p9 = static_cast<double>(mid) / lengths.size();
    st.share_over_1 = static_cast<double>(over) / lengths.size();
  }
  st.density_per_m = st.projected_area_m2 > 0 ? st.projected_length_m / st.projected_area_m2 : 0;
  return st;
}

TraceResult ExtractTraces(const io::TriangleMesh& mesh, const TraceOptions& options,
                          core::Progress& progress) {
  std::string why;
  if (!options.Check(&why)) throw UsageError(why);
  const MeshMeasures measures = ComputeMeshMeasures(mesh);
  if (mesh.faces.empty() || !(measures.total_area > 0)) {
    throw Error("the mesh has no faces of positive area: traces need a surface mesh");
  }
  TraceResult result;
  const int nv = static_cast<int>(mesh.vertices.size());
  const auto& pos = mesh.vertices.positions;

  // Curvature per vertex (absolute: ridges and grooves both trace).
  std::vector<double> curvature(nv, 0.0);
  if (const io::ScalarField* field = mesh.vertices.FindField(options.curvature_field)) {
    for (int v = 0; v < nv; ++v) curvature[v] = std::abs(field->values[v]);
    result.curvature_source = "field " + options.curvature_field;
  } else {
    const CurvatureField computed = ComputeCurvature(mesh, measures, options.curvature, progress);
    for (int v = 0; v < nv; ++v) curvature[v] = std::abs(computed.vertex[v]);
    result.curvature_source = std::string("computed (") + CurvatureMeasureName(options.curvature.measure) + ")";
  }
  for (double& k : curvature) {
    if (!std::isfinite(k)) k = 0.0;
  }

  const TraceGraph g = BuildTraceGraph(mesh);
  result.edges = g.edges.size();
  result.normal_noise_deg = TriangleNormalNoiseDeg(measures, FaceNeighbours(mesh));
  result.normal_radius_m = options.normal_radius_m;
  if (options.normal_radius_m == kAutoNormalRadius) {
    result.normal_radius_m = result.normal_noise_deg > kNoisyMeshNormalDeg ? kNoisyMeshNormalRadiusM : 0.0;
  }
  const std::vector<Eigen::Vector3d> normals =
      result.normal_radius_m > 0 ? AveragedNormals(g, pos, measures, result.normal_radius_m)
                                 : measures.vertex_normals;
  std::vector<double> theta(g.edges.size(), 0.0);
  for (std::size_t e = 0; e < g.edges.size(); ++e) {
    const Eigen::Vector3d& a = normals[g.edges[e][0]];
    const Eigen::Vector3d& b = normals[g.edges[e][1]];
    if (a.norm() > 0 && b.norm() > 0) {
      theta[e] = std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0));
    }
  }
  const std::vector<double> kn = Normalise(curvature, options, options.min_curvature_span);
  const std::vector<double> tn =
      Normalise(theta, options, options.min_angle_span_deg * M_PI / 180.0,
                options.max_angle_span_deg * M_PI / 180.0);
  const std::vector<double> tn_path =
      Normalise(theta, options, options.min_angle_span_deg * M_PI / 180.0,
                options.path_angle_span_deg * M_PI / 180.0);
  const double a = options.weight_curvature, b = options.weight_normal;
  std::vector<double> cost(g.edges.size());
  double edge_sum = 0;
  for (std::size_t e = 0; e < g.edges.size(); ++e) {
    const double k = 0.5 * (kn[g.edges[e][0]] + kn[g.edges[e][1]]);
    const double d = g.length[e];
    edge_sum += d;
    cost[e] = options.cost == TraceCostForm::kProduct
                  ? d * (options.epsilon + (1 - a * k) * (1 - b * tn_path[e]))
                  : d / (options.epsilon + a * k + b * tn_path[e]);
  }
  result.mean_edge_length_m = g.edges.empty() ? 0 : edge_sum / g.edges.size();

  // Combined response and the high-response regions.
  result.response.assign(nv, 0.0);
  std::vector<char> high(nv, 0);
  for (int v = 0; v < nv; ++v) {
    double tmax = 0;
    for (int i = g.start[v]; i < g.start[v + 1]; ++i) tmax = std::max(tmax, tn[g.edge[i]]);
    const double k = std::min(1.0, a * kn[v]), t = std::min(1.0, b * tmax);
    result.response[v] = 1 - (1 - k) * (1 - t);
    high[v] = result.response[v] >= options.response_threshold;
  }
  // Hysteresis: a region also holds the vertices above the lower threshold connected to it, so a
  // crease whose response dips between mesh vertices (a jagged, chamfered edge) stays one region.
  if (options.grow_threshold > 0 && options.grow_threshold < options.response_threshold) {
    std::vector<int> queue;
    for (int v = 0; v < nv; ++v) {
      if (high[v]) queue.push_back(v);
    }
    for (std::size_t q = 0; q < queue.size(); ++q) {
      const int x = queue[q];
      for (int i = g.start[x]; i < g.start[x + 1]; ++i) {
        const int u = g.to[i];
        if (!high[u] && result.response[u] >= options.grow_threshold) {
          high[u] = 1;
          queue.push_back(u);
        }
      }
    }
  }
  for (int v = 0; v < nv; ++v) result.high_vertices += high[v];
  const std::vector<std::vector<int>> regions = ConnectedSets(g, high);
  result.regions = regions.size();

  // Candidate paths: in each region, then along the skeleton the high set thins to. The filters
  // below take the regions' paths first: the skeleton adds what they left out (the chords of a
  // crease network), never a loop round a groove's responding rim in place of the groove itself.
  PathSearch search(g, cost);
  std::vector<std::vector<int>> paths;
  progress.Start("traces: paths", 2);
  if (options.candidates != TraceCandidates::kSkeleton) {
    for (const std::vector<int>& members : regions) {
      search.AddSetPaths(members, options.min_branch_m, options, &paths);
    }
  }
  const std::size_t region_paths = paths.size();
  progress.Advance();
  if (options.candidates != TraceCandidates::kRegions) {
    const std::vector<char> skeleton = ThinToSkeleton(g, pos, high, result.response,
                                                      options.min_length_m, options.min_branch_m);
    for (const std::vector<int>& members : ConnectedSets(g, skeleton)) {
      search.AddSetPaths(members, options.skeleton_branch_m, options, &paths);
    }
  }
  progress.Finish();
  result.candidate_paths = paths.size();

  // Filters: short, unsupported, duplicate (longest first, the regions' paths before the
  // skeleton's).
  auto path_length = [&](const std::vector<int>& p) {
    double len = 0;
    for (std::size_t i = 1; i < p.size(); ++i) len += (pos[p[i]] - pos[p[i - 1]]).norm();
    return len;
  };
  std::vector<std::tuple<bool, double, std::size_t>> order;
  for (std::size_t i = 0; i < paths.size(); ++i) {
    order.emplace_back(i >= region_paths, -path_length(paths[i]), i);
  }
  std::sort(order.begin(), order.end());
  std::vector<char> covered(nv, 0);
  NearTraces near_traces(g, pos, options.duplicate_m);
  const double cos_alongside = std::cos(options.duplicate_angle_deg * M_PI / 180.0);
  for (const auto& [skeleton_path, neg_len, i] : order) {
    const std::vector<int>& p = paths[i];
    const double len = -neg_len;
    if (len < options.min_length_m || p.size() < 2) {
      ++result.removed_short;
      continue;
    }
    std::size_t support = 0, dup = 0;
    for (std::size_t k = 0; k < p.size(); ++k) {
      support += high[p[k]];
      dup += near_traces.Alongside(p[k], near_traces.Direction(p, k), cos_alongside);
    }
    if (support < options.min_support * p.size()) {
      ++result.removed_unsupported;
      continue;
    }
    if (dup > options.duplicate_share * p.size()) {
      ++result.removed_duplicate;
      continue;
    }
    std::size_t first = 0, last = p.size();
    // Trim the ends where the response falls off: a region's extremities lie on the rim of the
    // crease's end cap, up to a groove half-width beyond where the crease itself ends.
    if (options.end_trim > 0) {
      std::vector<double> r;
      r.reserve(p.size());
      for (int v : p) r.push_back(result.response[v]);
      std::nth_element(r.begin(), r.begin() + r.size() / 2, r.end());
      const double floor = options.end_trim * r[r.size() / 2];
      while (first + 1 < last && result.response[p[first]] < floor) ++first;
      while (last - 1 > first + 1 && result.response[p[last - 1]] < floor) --last;
    }
    // Trim the parts that run along an accepted trace (a branch's junction end).
    while (first + 1 < last && covered[p[first]] && covered[p[first + 1]]) ++first;
    while (last - 1 > first + 1 && covered[p[last - 1]] && covered[p[last - 2]]) --last;
    Trace t;
    t.vertices.assign(p.begin() + first, p.begin() + last);
    const int n = static_cast<int>(t.vertices.size());
    for (int s = 0; s < n; ++s) {
      const int k = std::min({options.smooth_half_window, s, n - 1 - s});
      Eigen::Vector3d q = Eigen::Vector3d::Zero();
      for (int j = s - k; j <= s + k; ++j) q += pos[t.vertices[j]];
      t.points.push_back(q / (2 * k + 1));
    }
    t.length_m = PolylineLength(t.points);
    if (t.length_m < options.min_length_m) {
      ++result.removed_short;
      continue;
    }
    for (int v : t.vertices) {
      covered[v] = 1;
      for (int k = g.start[v]; k < g.start[v + 1]; ++k) covered[g.to[k]] = 1;
    }
    near_traces.Add(t.vertices);
    // Best-fit line (PCA) and its trend / plunge, pointing down.
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (int v : t.vertices) c += pos[v];
    c /= static_cast<double>(t.vertices.size());
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    double r = 0;
    for (int v : t.vertices) {
      cov += (pos[v] - c) * (pos[v] - c).transpose();
      r += result.response[v];
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
    Eigen::Vector3d dir = eig.eigenvectors().col(2);
    const Eigen::Vector3d up = options.up.normalized();
    if (dir.dot(up) > 0) dir = -dir;
    t.centroid = c;
    t.direction = dir;
    t.plunge_deg = std::asin(std::clamp(-dir.dot(up), -1.0, 1.0)) * 180.0 / M_PI;
    t.trend_deg = std::fmod(std::atan2(dir.x(), dir.y()) * 180.0 / M_PI + 360.0, 360.0);
    t.mean_response = r / t.vertices.size();
    result.traces.push_back(std::move(t));
  }
  std::stable_sort(result.traces.begin(), result.traces.end(),
                   [](const Trace& x, const Trace& y) { return x.length_m > y.length_m; });
  result.stats = ComputeTraceStatistics(mesh, TracePolylines(mesh, result));

  // Per band densities.
  const FaceAxes axes = FaceAxesSeenFromTunnel(measures, options.up);
  double umin = kInf, umax = -kInf;
  for (const Eigen::Vector3d& c : measures.face_centroids) {
    umin = std::min(umin, c.dot(axes.up));
    umax = std::max(umax, c.dot(axes.up));
  }
  const double uspan = std::max(umax - umin, 1e-12);
  auto band = [&](const Eigen::Vector3d& p) {
    return std::clamp(static_cast<int>((1.0 - (p.dot(axes.up) - umin) / uspan) * 4.0), 0, 3);
  };
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    result.zone_area_m2[band(measures.face_centroids[f])] += measures.face_areas[f];
  }
  for (const Trace& t : result.traces) {
    for (std::size_t i = 1; i < t.points.size(); ++i) {
      const Eigen::Vector3d& p0 = t.points[i - 1];
      const Eigen::Vector3d& p1 = t.points[i];
      result.zone_length_m[band(0.5 * (p0 + p1))] += (p1 - p0).norm();
    }
  }
  for (int z = 0; z < 4; ++z) {
    result.zone_density_per_m[z] =
        result.zone_area_m2[z] > 0 ? result.zone_length_m[z] / result.zone_area_m2[z] : 0.0;
  }
  return result;
}

std::vector<std::vector<Eigen::Vector3d>> TracePolylines(const io::TriangleMesh& mesh,
                                                         const TraceResult& result) {
  std::vector<std::vector<Eigen::Vector3d>> lines;
  for (const Trace& t : result.traces) {
    (void)mesh;
    lines.push_back(t.points);
  }
  return lines;
}

TraceTruthComparison CompareWithTruth(const io::TriangleMesh& mesh,
                                      const std::vector<std::vector<Eigen::Vector3d>>& extracted,
                                      const std::vector<std::vector<Eigen::Vector3d>>& truth,
                                      double tolerance_m) {
  if (!(tolerance_m > 0)) throw UsageError("the truth tolerance must be > 0");
  TraceTruthComparison c;
  c.tolerance_m = tolerance_m;
  c.true_count = truth.size();
  c.extracted_count = extracted.size();
  const SegmentGrid truth_grid(truth, tolerance_m), extracted_grid(extracted, tolerance_m);
  c.recall = ShareNear(truth, extracted_grid, tolerance_m, &c.true_length_m);
  c.precision = ShareNear(extracted, truth_grid, tolerance_m, &c.extracted_length_m);
  c.length_ratio = c.true_length_m > 0 ? c.extracted_length_m / c.true_length_m : 0;
  const TraceStatistics se = ComputeTraceStatistics(mesh, extracted);
  const TraceStatistics st = ComputeTraceStatistics(mesh, truth);
  c.density_ratio = st.density_per_m > 0 ? se.density_per_m / st.density_per_m : 0;
  if (extracted.empty()) c.precision = 0;
  return c;
}

std::vector<TraceRecallClass> RecallByClass(
    const std::vector<std::vector<Eigen::Vector3d>>& extracted,
    const std::vector<std::vector<Eigen::Vector3d>>& truth,
    const std::vector<std::vector<int>>& segment_class, const std::vector<std::string>& names,
    double tolerance_m) {
  if (!(tolerance_m > 0)) throw UsageError("the truth tolerance must be > 0");
  if (segment_class.size() != truth.size()) throw Error("one class list per true line expected");
  std::vector<TraceRecallClass> out(names.size());
  std::vector<double> near(names.size(), 0.0);
  for (std::size_t c = 0; c < names.size(); ++c) out[c].name = names[c];
  const SegmentGrid grid(extracted, tolerance_m);
  for (std::size_t l = 0; l < truth.size(); ++l) {
    const auto& line = truth[l];
    if (segment_class[l].size() + 1 != std::max<std::size_t>(line.size(), 1)) {
      throw Error("true line " + std::to_string(l) + ": one class per segment expected");
    }
    for (std::size_t i = 1; i < line.size(); ++i) {
      const int c = segment_class[l][i - 1];
      if (c < 0 || c >= static_cast<int>(names.size())) throw Error("segment class out of range");
      out[c].true_length_m += (line[i] - line[i - 1]).norm();
      near[c] += LengthNear(line[i - 1], line[i], grid, tolerance_m);
    }
  }
  for (std::size_t c = 0; c < names.size(); ++c) {
    out[c].recall = out[c].true_length_m > 0 ? near[c] / out[c].true_length_m : 0.0;
  }
  return out;
}

}  // namespace tk::rockmass
