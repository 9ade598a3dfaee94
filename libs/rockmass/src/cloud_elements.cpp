#include "tk/rockmass/cloud_elements.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <queue>

#include "tk/core/error.hpp"
#include "tk/core/parallel.hpp"
#include "tk/core/statistics.hpp"
#include "tk/geometry/point_index.hpp"
#include "local_plane.hpp"

namespace tk::rockmass {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kAreaNeighbours = 16;

using core::Median;

std::string Num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

}  // namespace

const char* NormalOrientationName(NormalOrientation o) {
  switch (o) {
    case NormalOrientation::kAwayFromRock: return "away";
    case NormalOrientation::kViewpoint: return "viewpoint";
    case NormalOrientation::kMst: return "mst";
  }
  return "away";
}

NormalOrientation NormalOrientationFromName(const std::string& name) {
  if (name == "away") return NormalOrientation::kAwayFromRock;
  if (name == "viewpoint") return NormalOrientation::kViewpoint;
  if (name == "mst") return NormalOrientation::kMst;
  throw UsageError("--orient must be away, viewpoint or mst (got '" + name + "')");
}

const char* NormalEstimatorName(NormalEstimator e) {
  return e == NormalEstimator::kRobust ? "robust" : "pca";
}

NormalEstimator NormalEstimatorFromName(const std::string& name) {
  if (name == "pca") return NormalEstimator::kPca;
  if (name == "robust") return NormalEstimator::kRobust;
  throw UsageError("--normals must be pca or robust (got '" + name + "')");
}

bool CloudElementOptions::Check(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!(radius_m >= 0) || !std::isfinite(radius_m)) return fail("--normal-radius must be >= 0");
  if (k != 0 && k < 5) return fail("--normal-k must be 0 (use the radius) or >= 5");
  if (graph_k < 3) return fail("--graph-k must be >= 3");
  if (robust_trials < 1) return fail("the robust normals need at least one trial");
  if (!viewpoint.allFinite() || !out_direction.allFinite()) return fail("--viewpoint must be finite");
  return true;
}

double DefaultPatchAngleDeg(double normal_noise_deg) {
  return std::clamp(3.0 * normal_noise_deg, 5.0, 20.0);
}

CloudElements ComputeCloudElements(const std::vector<Eigen::Vector3d>& points,
                                   const CloudElementOptions& options, const std::string& source) {
  std::string why;
  if (!options.Check(&why)) throw UsageError(why);
  const std::size_t n = points.size();
  for (std::size_t i = 0; i < n; ++i) {
    if (!points[i].allFinite()) {
      throw Error(source + ": point " + std::to_string(i) + " has a NaN or infinite coordinate");
    }
  }
  CloudElements out;
  // Exact duplicates: the first of each position stands for all.
  std::vector<int> first(n);
  {
    std::vector<int> order(n);
    std::iota(order.begin(), order.end(), 0);
    auto less = [&](int a, int b) {
      const auto &p = points[static_cast<std::size_t>(a)], &q = points[static_cast<std::size_t>(b)];
      if (p.x() != q.x()) return p.x() < q.x();
      if (p.y() != q.y()) return p.y() < q.y();
      if (p.z() != q.z()) return p.z() < q.z();
      return a < b;
    };
    std::sort(order.begin(), order.end(), less);
    for (std::size_t j = 0; j < n; ++j) {
      const int i = order[j];
      if (j > 0 && points[static_cast<std::size_t>(order[j - 1])] == points[static_cast<std::size_t>(i)]) {
        first[static_cast<std::size_t>(i)] = first[static_cast<std::size_t>(order[j - 1])];
        ++out.duplicates;
      } else {
        first[static_cast<std::size_t>(i)] = i;
      }
    }
  }
  std::vector<int> unique_of;  // index into `distinct` per point
  std::vector<Eigen::Vector3d> distinct;
  std::vector<int> distinct_point;
  unique_of.assign(n, -1);
  for (std::size_t i = 0; i < n; ++i) {
    if (first[i] == static_cast<int>(i)) {
      unique_of[i] = static_cast<int>(distinct.size());
      distinct.push_back(points[i]);
      distinct_point.push_back(static_cast<int>(i));
    }
  }
  for (std::size_t i = 0; i < n; ++i) unique_of[i] = unique_of[static_cast<std::size_t>(first[i])];
  const std::size_t m = distinct.size();
  if (m < 10) {
    throw Error(source + ": only " + std::to_string(m) + " distinct points; a surface needs at least 10");
  }
  if (out.duplicates > 0) {
    out.warnings.push_back(std::to_string(out.duplicates) + " duplicate points (same position as an earlier "
                           "point) count once");
  }
  // The whole cloud on a line?
  {
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& p : distinct) mean += p;
    mean /= static_cast<double>(m);
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (const auto& p : distinct) cov += (p - mean) * (p - mean).transpose();
    cov /= static_cast<double>(m);
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
    const Eigen::Vector3d ev = es.eigenvalues().cwiseMax(0.0);
    if (!(std::sqrt(ev(1)) > 1e-6 * std::sqrt(ev(2)))) {
      throw Error(source + ": all points lie on a line; no surface to analyse");
    }
  }
  const geometry::PointIndex index(distinct);
  // Spacing: the side of the square each point stands for, sqrt(pi d8^2 / 8) with d8 the distance
  // to the 8th nearest point (the nearest-neighbour distance would say 1 cm where random sampling
  // puts one point per 2 x 2 cm).
  std::vector<double> nn(m, 0.0);
  core::ParallelFor(0, static_cast<std::int64_t>(m), [&](std::int64_t i) {
    thread_local std::vector<int> idx;
    thread_local std::vector<double> d2;
    index.Nearest(distinct[static_cast<std::size_t>(i)], 9, &idx, &d2);
    nn[static_cast<std::size_t>(i)] = std::sqrt(kPi * d2.back() / static_cast<double>(d2.size() - 1));
  });
  out.spacing_m = Median(nn);
  out.k = options.k;
  const double spacings =
      options.estimator == NormalEstimator::kRobust ? kRobustRadiusSpacings : kDefaultRadiusSpacings;
  out.radius_m = options.k > 0 ? 0.0 : (options.radius_m > 0 ? options.radius_m : spacings * out.spacing_m);
  if (out.spacing_m > 0.5) {
    out.warnings.push_back("the median point spacing is " + Num(out.spacing_m) +
                           " units: if the cloud is in millimetres or centimetres, scale it to metres "
                           "(the patch distance and minimum patch area are in metres)");
  }

  // The local plane per distinct point.
  std::vector<Eigen::Vector3d> normal(m, Eigen::Vector3d::Zero());
  std::vector<double> area(m, 0.0), variation(m, 0.0), resid(m, 0.0), angle(m, 0.0);
  std::vector<int> count(m, 0);
  core::ParallelFor(0, static_cast<std::int64_t>(m), [&](std::int64_t ii) {
    const auto i = static_cast<std::size_t>(ii);
    thread_local std::vector<int> idx;
    thread_local std::vector<double> d2;
    if (options.k > 0) {
      index.Nearest(distinct[i], options.k, &idx, &d2);
    } else {
      index.Radius(distinct[i], out.radius_m, &idx, geometry::PointIndex::Order::kAny);
    }
    const int c = static_cast<int>(idx.size());
    count[i] = c;
    const LocalPlane all = PcaPlane(distinct.data(), idx);
    if (all.normal.norm() == 0) {  // fewer than 3 points or a line of them: no normal
      area[i] = out.spacing_m * out.spacing_m;
      return;
    }
    // The surface variation describes the whole neighbourhood (an edge is curvature); the
    // normal and its noise come from the plane the estimator picks.
    const double sum = all.eigenvalues.sum();
    variation[i] = sum > 0 ? all.eigenvalues(0) / sum : 0.0;
    LocalPlane plane = all;
    if (options.estimator == NormalEstimator::kRobust) {
      core::Rng rng = core::Rng::ForStream(options.seed, static_cast<std::uint64_t>(i));
      plane = RobustPlane(distinct.data(), idx, distinct[i], all, options.robust_trials, rng);
    }
    const Eigen::Vector3d& ev = plane.eigenvalues;
    normal[i] = plane.normal;
    resid[i] = std::sqrt(ev(0));
    angle[i] = std::sqrt(ev(0) / plane.fitted * (1.0 / ev(1) + 1.0 / ev(2))) * 180.0 / kPi;
  });
  out.noise_m = Median(resid);
  // The angular noise that sets the patch angle. PCA: that of the flattest quarter (the joint
  // surfaces; elsewhere the rims tilted by the edges and the rough rest add to it). Robust: the
  // rims no longer tilt, so the upper tail is the noisiest plane surface (the sparse, noisy far
  // side of a scan), which the patch angle has to cover: the 90th percentile.
  {
    std::vector<double> a;
    for (std::size_t i = 0; i < m; ++i) {
      if (count[i] >= 3 && normal[i].norm() > 0) a.push_back(angle[i]);
    }
    if (!a.empty()) {
      const std::size_t rank = options.estimator == NormalEstimator::kRobust ? a.size() * 9 / 10 : a.size() / 4;
      const auto q = a.begin() + static_cast<std::ptrdiff_t>(std::min(rank, a.size() - 1));
      std::nth_element(a.begin(), q, a.end());
      out.normal_noise_deg = *q;
    }
  }

  // The neighbour graph, and the area of each point from its kAreaNeighbours nearest: their
  // occupied surface over their count. A fixed count makes the small-sample bias of the estimate
  // the same everywhere, so it cancels in the shares whatever the density.
  std::vector<std::vector<int>> graph(m);
  {
    std::vector<std::vector<int>> knn(m);
    const int kn = std::max(options.graph_k, kAreaNeighbours) + 1;
    core::ParallelFor(0, static_cast<std::int64_t>(m), [&](std::int64_t ii) {
      const auto i = static_cast<std::size_t>(ii);
      std::vector<int> idx;
      std::vector<double> d2;
      index.Nearest(distinct[i], kn, &idx, &d2);
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      const std::size_t na = std::min<std::size_t>(idx.size(), kAreaNeighbours + 1);
      for (std::size_t a = 0; a < na; ++a) mean += distinct[static_cast<std::size_t>(idx[a])];
      mean /= static_cast<double>(na);
      Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
      for (std::size_t a = 0; a < na; ++a) {
        const Eigen::Vector3d d = distinct[static_cast<std::size_t>(idx[a])] - mean;
        cov += d * d.transpose();
      }
      cov /= static_cast<double>(na);
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
      es.computeDirect(cov, Eigen::EigenvaluesOnly);
      const Eigen::Vector3d ev = es.eigenvalues().cwiseMax(0.0);
      area[i] = normal[i].norm() > 0 ? 4.0 * kPi * std::sqrt(ev(1) * ev(2)) / static_cast<double>(na) : 0.0;
      for (std::size_t a = 0; a < idx.size() && knn[i].size() < static_cast<std::size_t>(options.graph_k); ++a) {
        if (idx[a] != static_cast<int>(i)) knn[i].push_back(idx[a]);
      }
    });
    for (std::size_t i = 0; i < m; ++i) {
      for (int j : knn[i]) {
        graph[i].push_back(j);
        graph[static_cast<std::size_t>(j)].push_back(static_cast<int>(i));
      }
    }
    for (auto& g : graph) {
      std::sort(g.begin(), g.end());
      g.erase(std::unique(g.begin(), g.end()), g.end());
    }
  }

  // Orientation.
  Eigen::Vector3d outdir = options.out_direction;
  if (options.orientation != NormalOrientation::kViewpoint && outdir.norm() == 0) {
    // The dominant normal axis (area-weighted), signed to point up, else north, else east.
    Eigen::Matrix3d s = Eigen::Matrix3d::Zero();
    for (std::size_t i = 0; i < m; ++i) s += area[i] * normal[i] * normal[i].transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(s);
    outdir = es.eigenvectors().col(2);
    const Eigen::Vector3d a = outdir.cwiseAbs();
    const int axis = a.z() > 0.2 ? 2 : (a.y() > 0.2 ? 1 : 0);
    if (outdir(axis) < 0) outdir = -outdir;
    out.warnings.push_back("no --out-direction or --viewpoint: normals point to the side of (" +
                           Num(outdir.x()) + ", " + Num(outdir.y()) + ", " + Num(outdir.z()) +
                           "); the face's left and right assume the tunnel is on that side");
  }
  if (outdir.norm() > 0) outdir.normalize();
  if (options.orientation == NormalOrientation::kViewpoint) {
    for (std::size_t i = 0; i < m; ++i) {
      if (normal[i].dot(options.viewpoint - distinct[i]) < 0) normal[i] = -normal[i];
    }
  } else if (options.orientation == NormalOrientation::kAwayFromRock) {
    for (std::size_t i = 0; i < m; ++i) {
      if (normal[i].dot(outdir) < 0) normal[i] = -normal[i];
    }
  } else {
    // Prim's algorithm on the graph, from the point farthest along the out direction; every
    // component gets its own seed.
    std::vector<char> done(m, 0);
    std::vector<std::size_t> by_height(m);
    std::iota(by_height.begin(), by_height.end(), 0);
    std::sort(by_height.begin(), by_height.end(), [&](std::size_t a, std::size_t b) {
      return distinct[a].dot(outdir) > distinct[b].dot(outdir);
    });
    using Item = std::pair<double, std::pair<int, int>>;  // weight, (from, to)
    for (std::size_t seed : by_height) {
      if (done[seed]) continue;
      if (normal[seed].dot(outdir) < 0) normal[seed] = -normal[seed];
      done[seed] = 1;
      std::priority_queue<Item, std::vector<Item>, std::greater<Item>> heap;
      auto push = [&](std::size_t from) {
        for (int to : graph[from]) {
          if (!done[static_cast<std::size_t>(to)]) {
            heap.push({1.0 - std::abs(normal[from].dot(normal[static_cast<std::size_t>(to)])),
                       {static_cast<int>(from), to}});
          }
        }
      };
      push(seed);
      while (!heap.empty()) {
        const auto [w, e] = heap.top();
        heap.pop();
        const auto to = static_cast<std::size_t>(e.second);
        if (done[to]) continue;
        done[to] = 1;
        if (normal[to].dot(normal[static_cast<std::size_t>(e.first)]) < 0) normal[to] = -normal[to];
        push(to);
      }
    }
  }

  // Per point (duplicates: area 0, the normal of their first).
  auto& me = out.measures;
  me.face_normals.resize(n);
  me.face_areas.assign(n, 0.0);
  me.face_centroids = points;
  out.surface_variation.resize(n);
  out.neighbourhood_size.resize(n);
  out.neighbours.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const auto u = static_cast<std::size_t>(unique_of[i]);
    me.face_normals[i] = normal[u];
    out.surface_variation[i] = variation[u];
    out.neighbourhood_size[i] = count[u];
    if (first[i] == static_cast<int>(i)) {
      me.face_areas[i] = normal[u].norm() > 0 ? area[u] : 0.0;
      for (int j : graph[u]) out.neighbours[i].push_back(distinct_point[static_cast<std::size_t>(j)]);
    } else {
      me.degenerate_faces += 1;
    }
    me.total_area += me.face_areas[i];
  }
  if (!(me.total_area > 0)) throw Error(source + ": no point has a surface neighbourhood");
  return out;
}

}  // namespace tk::rockmass
