#include "tk/tunnel/centreline.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <functional>
#include <numeric>
#include <queue>

#include "tk/core/error.hpp"
#include "tk/core/parallel.hpp"
#include "tk/geometry/point_index.hpp"
#include "tk/tunnel/preprocess.hpp"
#include "tk/tunnel/section.hpp"

namespace tk::tunnel {

const char* CentrelineMethodName(CentrelineMethod m) {
  switch (m) {
    case CentrelineMethod::kAuto: return "auto";
    case CentrelineMethod::kDistance: return "distance";
    case CentrelineMethod::kGraph: return "graph";
  }
  return "auto";
}

CentrelineMethod CentrelineMethodFromName(const std::string& name) {
  if (name == "auto") return CentrelineMethod::kAuto;
  if (name == "distance") return CentrelineMethod::kDistance;
  if (name == "graph") return CentrelineMethod::kGraph;
  throw UsageError("unknown centreline method '" + name + "' (auto, distance, graph)");
}

bool CentrelineOptions::Check(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!(bin_length_m > 0)) return fail("--bin-length must be > 0");
  if (!(min_centre_spacing_m >= 0)) return fail("--min-centre-spacing must be >= 0");
  if (!(smoothing >= 0)) return fail("--centreline-smoothing must be >= 0");
  if (!(control_spacing_m > 0)) return fail("--centreline-control-spacing must be > 0");
  if (refine_iterations < 0) return fail("--centreline-refine must be >= 0");
  if (!(graph_voxel_m > 0) || graph_k < 2) return fail("graph voxel must be > 0 and k >= 2");
  return true;
}

// ---------------------------------------------------------------- Centreline

Centreline::Centreline(CubicBSpline spline) : spline_(std::move(spline)) {
  // Arc-length table from a dense parameter sampling.
  const int n = 4000;
  double s = 0;
  Eigen::Vector3d prev = spline_.Evaluate(0.0);
  std::vector<double> ts, ss;
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i <= n; ++i) {
    const double t = static_cast<double>(i) / n;
    const Eigen::Vector3d p = spline_.Evaluate(t);
    s += (p - prev).norm();
    prev = p;
    ts.push_back(t);
    ss.push_back(s);
    pts.push_back(p);
  }
  // Resample every ~2 cm of arc length.
  std::vector<Eigen::Vector3d> samples;
  const int m = std::max(2, static_cast<int>(std::ceil(s / 0.02)) + 1);
  std::size_t j = 0;
  for (int i = 0; i < m; ++i) {
    const double si = s * i / (m - 1);
    while (j + 1 < ss.size() && ss[j + 1] < si) ++j;
    const std::size_t k = std::min(j + 1, ss.size() - 1);
    const double f = ss[k] > ss[j] ? (si - ss[j]) / (ss[k] - ss[j]) : 0.0;
    const double t = ts[j] + f * (ts[k] - ts[j]);
    t_.push_back(t);
    s_.push_back(si);
    samples.push_back(spline_.Evaluate(t));
  }
  index_ = geometry::PointIndex(std::move(samples));
}

Centreline::Centreline(const Centreline& other)
    : spline_(other.spline_),
      s_(other.s_),
      t_(other.t_),
      index_(std::vector<Eigen::Vector3d>(other.samples())) {}

Centreline& Centreline::operator=(const Centreline& other) {
  if (this != &other) *this = Centreline(other);
  return *this;
}

Centreline Centreline::FromPolyline(const std::vector<Eigen::Vector3d>& points) {
  if (points.size() < 2) throw Error("a centreline polyline needs at least 2 points");
  std::vector<double> t{0.0};
  for (std::size_t i = 1; i < points.size(); ++i) t.push_back(t.back() + (points[i] - points[i - 1]).norm());
  const double len = t.back();
  if (!(len > 0)) throw Error("the centreline polyline has zero length");
  // Densify so the spline follows the straight pieces exactly.
  std::vector<double> tt;
  Eigen::MatrixXd v;
  std::vector<Eigen::Vector3d> dense;
  for (std::size_t i = 0; i + 1 < points.size(); ++i) {
    const int steps = std::max(1, static_cast<int>(std::ceil((t[i + 1] - t[i]) / 0.25)));
    for (int k = 0; k < steps; ++k) {
      const double f = static_cast<double>(k) / steps;
      dense.push_back(points[i] + f * (points[i + 1] - points[i]));
      tt.push_back((t[i] + f * (t[i + 1] - t[i])) / len);
    }
  }
  dense.push_back(points.back());
  tt.push_back(1.0);
  v.resize(static_cast<Eigen::Index>(dense.size()), 3);
  for (std::size_t i = 0; i < dense.size(); ++i) v.row(static_cast<Eigen::Index>(i)) = dense[i];
  const int k = std::max(4, static_cast<int>(std::ceil(len / 0.5)) + 3);
  return Centreline(CubicBSpline::Fit(tt, v, k, 1e-6 * static_cast<double>(dense.size()), false));
}

double Centreline::ParamAt(double s) const {
  s = std::clamp(s, 0.0, length());
  const auto it = std::upper_bound(s_.begin(), s_.end(), s);
  if (it == s_.begin()) return t_.front();
  if (it == s_.end()) return t_.back();
  const std::size_t j = static_cast<std::size_t>(it - s_.begin()) - 1;
  const double f = (s - s_[j]) / std::max(1e-12, s_[j + 1] - s_[j]);
  return t_[j] + f * (t_[j + 1] - t_[j]);
}

Eigen::Vector3d Centreline::Point(double s) const { return spline_.Evaluate(ParamAt(s)); }

Eigen::Vector3d Centreline::Tangent(double s) const {
  return spline_.Evaluate(ParamAt(s), 1).normalized();
}

double Centreline::Curvature(double s) const {
  const double t = ParamAt(s);
  const Eigen::Vector3d d1 = spline_.Evaluate(t, 1), d2 = spline_.Evaluate(t, 2);
  const double n = d1.norm();
  return n > 0 ? d1.cross(d2).norm() / (n * n * n) : 0.0;
}

double Centreline::Project(const Eigen::Vector3d& p, double* distance) const {
  std::vector<int> idx;
  std::vector<double> d2;
  const auto& samples_ = samples();
  index_.Nearest(p, 1, &idx, &d2);
  const std::size_t j = static_cast<std::size_t>(idx[0]);
  // Refine on the neighbouring segments.
  double best_s = s_[j], best_d = std::sqrt(d2[0]);
  for (std::size_t a : {j == 0 ? j : j - 1, j}) {
    const std::size_t b = a + 1;
    if (b >= samples_.size()) continue;
    const Eigen::Vector3d ab = samples_[b] - samples_[a];
    const double f = std::clamp((p - samples_[a]).dot(ab) / std::max(1e-12, ab.squaredNorm()), 0.0, 1.0);
    const double d = (samples_[a] + f * ab - p).norm();
    if (d < best_d) {
      best_d = d;
      best_s = s_[a] + f * (s_[b] - s_[a]);
    }
  }
  if (distance) *distance = best_d;
  return best_s;
}

// ---------------------------------------------------------------- extraction

Eigen::Vector3d GeometricMedian(const std::vector<Eigen::Vector3d>& points,
                                const std::vector<int>& indices) {
  Eigen::Vector3d y = Eigen::Vector3d::Zero();
  for (int i : indices) y += points[i];
  y /= static_cast<double>(indices.size());
  for (int it = 0; it < 100; ++it) {
    Eigen::Vector3d num = Eigen::Vector3d::Zero();
    double den = 0;
    for (int i : indices) {
      const double d = (points[i] - y).norm();
      if (d < 1e-9) continue;  // Weiszfeld's singular point: skip it
      num += points[i] / d;
      den += 1.0 / d;
    }
    if (den == 0) break;
    const Eigen::Vector3d next = num / den;
    const double step = (next - y).norm();
    y = next;
    if (step < 1e-6) break;
  }
  return y;
}

namespace {

struct Graph {
  std::vector<Eigen::Vector3d> nodes;
  std::vector<std::vector<std::pair<int, double>>> adj;
};

Graph BuildGraph(const std::vector<Eigen::Vector3d>& points, double voxel, int k) {
  Graph g;
  g.nodes = VoxelDownsample(points, voxel);
  geometry::PointIndex index(g.nodes);
  g.adj.resize(g.nodes.size());
  std::vector<int> idx;
  std::vector<double> d2;
  for (std::size_t i = 0; i < g.nodes.size(); ++i) {
    index.Nearest(g.nodes[i], k + 1, &idx, &d2);
    for (std::size_t j = 1; j < idx.size(); ++j) {
      const double w = std::sqrt(d2[j]);
      g.adj[i].push_back({idx[j], w});
      g.adj[static_cast<std::size_t>(idx[j])].push_back({static_cast<int>(i), w});
    }
  }
  return g;
}

std::vector<double> Dijkstra(const Graph& g, int source, std::vector<int>* prev) {
  std::vector<double> dist(g.nodes.size(), std::numeric_limits<double>::infinity());
  prev->assign(g.nodes.size(), -1);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> q;
  dist[static_cast<std::size_t>(source)] = 0;
  q.push({0.0, source});
  while (!q.empty()) {
    const auto [d, u] = q.top();
    q.pop();
    if (d > dist[static_cast<std::size_t>(u)]) continue;
    for (const auto& [v, w] : g.adj[static_cast<std::size_t>(u)]) {
      if (d + w < dist[static_cast<std::size_t>(v)]) {
        dist[static_cast<std::size_t>(v)] = d + w;
        (*prev)[static_cast<std::size_t>(v)] = u;
        q.push({d + w, v});
      }
    }
  }
  return dist;
}

int Farthest(const std::vector<double>& dist) {
  int best = 0;
  for (std::size_t i = 0; i < dist.size(); ++i) {
    if (std::isfinite(dist[i]) && dist[i] > dist[static_cast<std::size_t>(best)]) best = static_cast<int>(i);
  }
  return best;
}

// The longest shortest path of the graph's largest component, as a polyline from one end.
std::vector<Eigen::Vector3d> GraphSpine(const Graph& g) {
  std::vector<int> prev;
  // Start from the node of the largest component: run from node 0, then restart from the farthest
  // reached node (the double sweep); unreachable nodes are ignored.
  auto d0 = Dijkstra(g, 0, &prev);
  const int a = Farthest(d0);
  auto da = Dijkstra(g, a, &prev);
  const int b = Farthest(da);
  std::vector<Eigen::Vector3d> path;
  for (int v = b; v >= 0; v = prev[static_cast<std::size_t>(v)]) path.push_back(g.nodes[static_cast<std::size_t>(v)]);
  std::reverse(path.begin(), path.end());
  return path;
}

// Arc length of the nearest spine node for every point.
std::vector<double> SpineKeys(const std::vector<Eigen::Vector3d>& points,
                              const std::vector<Eigen::Vector3d>& spine) {
  std::vector<double> arc(spine.size(), 0.0);
  for (std::size_t i = 1; i < spine.size(); ++i) arc[i] = arc[i - 1] + (spine[i] - spine[i - 1]).norm();
  geometry::PointIndex index(spine);
  std::vector<double> keys(points.size());
  core::ParallelFor(0, static_cast<std::int64_t>(points.size()), [&](std::int64_t i) {
    thread_local std::vector<int> idx;
    thread_local std::vector<double> d2;
    index.Nearest(points[i], 1, &idx, &d2);
    keys[i] = arc[static_cast<std::size_t>(idx[0])];
  });
  return keys;
}

struct BinPass {
  std::vector<Eigen::Vector3d> centres;
  double radius = 0.0;
};

// `drop_caps`: the first distance shells about p0 are caps on one side of the tube whose medians
// lie off the axis; bins that end within two tube radii of the start are dropped.
BinPass CentresFromKeys(const std::vector<Eigen::Vector3d>& points, const std::vector<double>& keys,
                        const CentrelineOptions& options, bool drop_caps = false) {
  std::vector<int> order(points.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return keys[a] < keys[b]; });
  const double range = keys[order.back()] - keys[order.front()];
  const int bins = std::max(4, static_cast<int>(std::lround(range / options.bin_length_m)));
  BinPass pass;
  std::vector<std::vector<int>> members(static_cast<std::size_t>(bins));
  for (int b = 0; b < bins; ++b) {
    const std::size_t lo = order.size() * static_cast<std::size_t>(b) / static_cast<std::size_t>(bins);
    const std::size_t hi = order.size() * static_cast<std::size_t>(b + 1) / static_cast<std::size_t>(bins);
    members[static_cast<std::size_t>(b)].assign(order.begin() + static_cast<std::ptrdiff_t>(lo), order.begin() + static_cast<std::ptrdiff_t>(hi));
  }
  std::vector<Eigen::Vector3d> medians(static_cast<std::size_t>(bins));
  std::vector<double> radii(static_cast<std::size_t>(bins), 0.0);
  core::ParallelFor(0, bins, [&](std::int64_t b) {
    const auto& m = members[static_cast<std::size_t>(b)];
    if (m.empty()) return;
    medians[static_cast<std::size_t>(b)] = GeometricMedian(points, m);
    std::vector<double> d;
    for (int i : m) d.push_back((points[i] - medians[static_cast<std::size_t>(b)]).norm());
    std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2), d.end());
    radii[static_cast<std::size_t>(b)] = d[d.size() / 2];
  });
  std::vector<double> sorted_radii = radii;
  std::nth_element(sorted_radii.begin(), sorted_radii.begin() + bins / 2, sorted_radii.end());
  const double radius = sorted_radii[static_cast<std::size_t>(bins / 2)];
  const double key0 = keys[static_cast<std::size_t>(order.front())];
  for (int b = 0; b < bins; ++b) {
    const auto& mb = members[static_cast<std::size_t>(b)];
    if (mb.empty()) continue;
    if (drop_caps && keys[static_cast<std::size_t>(mb.back())] - key0 < 2 * radius) continue;
    const auto& c = medians[static_cast<std::size_t>(b)];
    if (!pass.centres.empty() && (c - pass.centres.back()).norm() < options.min_centre_spacing_m) continue;
    pass.centres.push_back(c);
  }
  pass.radius = radius;
  return pass;
}

// Smoothing (m^4) of the lines that only place the refinement's slabs: damps wiggles shorter
// than about 2.5 m, so that the coarse first centres give straight slabs and steady end tangents.
constexpr double kCoarseSmoothing = 40.0;

CubicBSpline SmoothCentres(const std::vector<Eigen::Vector3d>& centres,
                           const CentrelineOptions& options) {
  std::vector<double> t{0.0};
  for (std::size_t i = 1; i < centres.size(); ++i) t.push_back(t.back() + (centres[i] - centres[i - 1]).norm());
  const double len = t.back();
  for (auto& v : t) v /= len;
  Eigen::MatrixXd v(static_cast<Eigen::Index>(centres.size()), 3);
  for (std::size_t i = 0; i < centres.size(); ++i) v.row(static_cast<Eigen::Index>(i)) = centres[i];
  const int k = std::clamp(static_cast<int>(std::ceil(len / options.control_spacing_m)) + 3, 4,
                           static_cast<int>(centres.size()) + 2);
  // The penalty is on second differences of the control points (spacing h), so per metre of
  // tunnel it weighs about h^3 f''^2 against (centres per metre) squared residuals: scaling lambda
  // by (centres per metre) / h^3 makes `smoothing` a physical constant, independent of the
  // tunnel's length and of the control spacing. The line then runs inside a bend of radius R by
  // about smoothing / R^3.
  const double h = len / static_cast<double>(k - 3);
  const double per_metre = static_cast<double>(centres.size()) / len;
  return CubicBSpline::Fit(t, v, k, options.smoothing * per_metre / (h * h * h), false);
}

// The area centroid of the profile fitted to a slab (section frame at c with normal t); the
// geometric median when the fit fails. The median of wall points scatters by about
// R sqrt(2 / N) (R the tube radius, N the points) and follows density changes; the centroid of the
// fitted curve does not depend on the density.
Eigen::Vector3d SlabCentre(const std::vector<Eigen::Vector3d>& points, const std::vector<int>& members,
                           const Eigen::Vector3d& c, const Eigen::Vector3d& t) {
  SectionFrame f;
  f.origin = c;
  f.normal = t;
  Eigen::Vector3d right = t.cross(Eigen::Vector3d::UnitZ());
  if (right.norm() < 1e-6) right = t.unitOrthogonal();
  f.right = right.normalized();
  f.up = f.right.cross(t).normalized();
  std::vector<Eigen::Vector2d> q;
  q.reserve(members.size());
  for (int i : members) q.push_back(f.ToSection(points[static_cast<std::size_t>(i)]));
  ProfileFitOptions fo;
  fo.control_spacing_m = 0.25;
  fo.smoothing = 0.05;
  fo.curve_samples = 360;
  try {
    const Profile p = FitProfile(f, q, fo);
    return f.ToLocal(PolygonCentroid(p.curve));
  } catch (const Error&) {
    return GeometricMedian(points, members);
  }
}

// Refinement (ours): a slab of one bin length normal to the current line every bin length, the
// geometric median of its points (within 3 tube radii) as the new centre. The line is extended
// along its end tangents while the end slabs still hold at least half the usual count, so the
// centreline reaches the ends of the cloud.
BinPass RecentreSlabs(const std::vector<Eigen::Vector3d>& points, const geometry::PointIndex& index,
                      const Centreline& line, const CentrelineOptions& options, double radius) {
  const double step = options.bin_length_m, half = std::min(0.25, 0.5 * step);
  const double len = line.length();
  const double reach = std::sqrt(9 * radius * radius + half * half);
  auto slab = [&](const Eigen::Vector3d& c, const Eigen::Vector3d& t, std::vector<int>* members) {
    std::vector<int> idx;
    index.Radius(c, reach, &idx);
    members->clear();
    for (int i : idx) {
      if (std::abs((points[static_cast<std::size_t>(i)] - c).dot(t)) < half) members->push_back(i);
    }
    std::sort(members->begin(), members->end());
  };
  const int n = std::max(2, static_cast<int>(std::floor(len / step)) + 1);
  std::vector<Eigen::Vector3d> inner(static_cast<std::size_t>(n));
  std::vector<std::size_t> counts(static_cast<std::size_t>(n), 0);
  core::ParallelFor(0, n, [&](std::int64_t i) {
    const double s = std::min(len, (static_cast<double>(i) + 0.5) * len / n);
    std::vector<int> m;
    slab(line.Point(s), line.Tangent(s), &m);
    counts[static_cast<std::size_t>(i)] = m.size();
    inner[static_cast<std::size_t>(i)] = m.empty() ? line.Point(s) : SlabCentre(points, m, line.Point(s), line.Tangent(s));
  });
  std::vector<std::size_t> sorted = counts;
  std::nth_element(sorted.begin(), sorted.begin() + n / 2, sorted.end());
  const std::size_t typical = sorted[static_cast<std::size_t>(n / 2)];
  auto extend = [&](double s_end, double sign, std::vector<Eigen::Vector3d>* out) {
    const Eigen::Vector3d p = line.Point(s_end), t = line.Tangent(s_end);
    std::vector<int> m;
    for (int k = 1; k < 1000; ++k) {
      const Eigen::Vector3d c = p + sign * (k * step - half) * t;
      slab(c, t, &m);
      if (m.size() * 2 < typical) break;
      out->push_back(SlabCentre(points, m, c, t));
    }
  };
  std::vector<Eigen::Vector3d> before, after;
  extend(0.0, -1.0, &before);
  extend(len, 1.0, &after);
  BinPass pass;
  pass.radius = radius;
  std::vector<Eigen::Vector3d> all(before.rbegin(), before.rend());
  for (int i = 0; i < n; ++i) {
    if (counts[static_cast<std::size_t>(i)] * 2 >= typical) all.push_back(inner[static_cast<std::size_t>(i)]);
  }
  all.insert(all.end(), after.begin(), after.end());
  for (const auto& c : all) {
    if (!pass.centres.empty() && (c - pass.centres.back()).norm() < options.min_centre_spacing_m) continue;
    pass.centres.push_back(c);
  }
  return pass;
}

}  // namespace

Centreline SmoothCentreline(const std::vector<Eigen::Vector3d>& centres, const CentrelineOptions& options) {
  if (centres.size() < 2) throw Error("a centreline needs at least 2 centres");
  return Centreline(SmoothCentres(centres, options));
}

CentrelineResult ExtractCentreline(const std::vector<Eigen::Vector3d>& points,
                                   const CentrelineOptions& options, core::Progress& progress) {
  if (points.size() < 100) {
    throw Error("too few points for a centreline (" + std::to_string(points.size()) +
                ", need at least 100)");
  }
  progress.Start("centreline", 3 + static_cast<std::uint64_t>(options.refine_iterations));
  CentrelineResult result;
  // The paper's key: distance from the point farthest from the centroid.
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const auto& p : points) centroid += p;
  centroid /= static_cast<double>(points.size());
  std::size_t far = 0;
  double far_d = -1;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const double d = (points[i] - centroid).squaredNorm();
    if (d > far_d) {
      far_d = d;
      far = i;
    }
  }
  const Eigen::Vector3d p0 = points[far];
  std::vector<double> keys(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) keys[i] = (points[i] - p0).norm();
  BinPass pass = CentresFromKeys(points, keys, options, true);
  progress.Advance();
  result.method_used = CentrelineMethod::kDistance;
  if (options.method != CentrelineMethod::kDistance) {
    const Graph g = BuildGraph(points, options.graph_voxel_m, options.graph_k);
    std::vector<Eigen::Vector3d> spine = GraphSpine(g);
    if (spine.size() >= 2 && (spine.front() - p0).norm() > (spine.back() - p0).norm()) {
      std::reverse(spine.begin(), spine.end());
    }
    double running = 0, drop = 0;
    for (const auto& s : spine) {
      const double d = (s - p0).norm();
      running = std::max(running, d);
      drop = std::max(drop, running - d);
    }
    result.fold_drop_m = drop;
    const double tolerance = options.fold_tolerance_m > 0 ? options.fold_tolerance_m
                                                          : std::max(1.0, pass.radius);
    result.fold_detected = drop > tolerance;
    if (options.method == CentrelineMethod::kGraph || result.fold_detected) {
      keys = SpineKeys(points, spine);
      pass = CentresFromKeys(points, keys, options);
      result.method_used = CentrelineMethod::kGraph;
    }
  }
  progress.Advance();
  if (pass.centres.size() < 4) {
    throw Error("not a tunnel: the points give only " + std::to_string(pass.centres.size()) +
                " distinct centres along their extent");
  }
  // The first centres (bins of a distance or graph key) are coarse, so the lines that only place
  // the next slabs are smoothed more; the last line, through slab centres, gets `smoothing`.
  CentrelineOptions coarse = options;
  coarse.smoothing = std::max(options.smoothing, kCoarseSmoothing);
  Centreline line(SmoothCentres(pass.centres, options.refine_iterations > 0 ? coarse : options));
  const geometry::PointIndex point_index(points);
  for (int it = 0; it < options.refine_iterations; ++it) {
    pass = RecentreSlabs(points, point_index, line, options, pass.radius);
    if (pass.centres.size() < 4) break;
    line = Centreline(SmoothCentres(pass.centres, it + 1 < options.refine_iterations ? coarse : options));
    progress.Advance();
  }
  result.radius_estimate_m = pass.radius;
  if (line.length() < 2.0 * pass.radius) {
    throw Error("not a tunnel: the points extend " + std::to_string(line.length()) +
                " m along their centreline but " + std::to_string(2 * pass.radius) +
                " m across (need a longer than wide, tube-like cloud)");
  }
  result.centres = pass.centres;
  result.centreline = std::move(line);
  progress.Finish();
  return result;
}

}  // namespace tk::tunnel
