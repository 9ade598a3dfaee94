#include "tk/rockmass/sphere_clustering.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "tk/core/error.hpp"
#include "tk/geometry/point_index.hpp"
#include "weighted_median.hpp"

namespace tk::rockmass {
namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr int kDensityGridNodes = 20000;  // full-sphere Fibonacci grid, ~1.4 deg spacing
// Spread floor of a cluster in that likelihood: exact planes would otherwise give K = infinity.
constexpr double kMinSpreadDeg = 1.0;
// The RMS angle of a Gaussian cap (Rayleigh-distributed angles) over its median:
// sqrt(2) / sqrt(2 ln 2).
constexpr double kRmsPerMedian = 1.2011;
// The kernel of the robust mean, in per-axis spreads: 1 made the noisy resampled mesh's
// sub-horizontal set follow its largest patches (0.65-0.75 deg off against 0.15 with the axial
// mean), 2 and 3 gave the same sets within 0.1 deg on the synth scenes; 2 rejects more of a tail.
constexpr double kKernelSpreads = 2.0;

double AxialCos(const Eigen::Vector3d& a, const Eigen::Vector3d& b) { return std::abs(a.dot(b)); }

double AxialAngle(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::min(1.0, AxialCos(a, b)));
}

Eigen::Vector3d Upward(Eigen::Vector3d v) { return v.z() < 0 ? Eigen::Vector3d(-v) : v; }

double Chord(double angle) { return 2.0 * std::sin(std::min(M_PI, angle) / 2.0); }

struct Members {
  std::vector<Eigen::Vector3d> axes;  // unit
  std::vector<double> weights;
  std::vector<std::size_t> source;  // index into the caller's arrays
};

// Principal axis of the weighted orientation tensor of the vectors with label == c.
Eigen::Vector3d AxialMean(const Members& m, const std::vector<int>& label, int c, double* weight) {
  Eigen::Matrix3d t = Eigen::Matrix3d::Zero();
  double w = 0;
  for (std::size_t i = 0; i < m.axes.size(); ++i) {
    if (label[i] != c) continue;
    t += m.weights[i] * m.axes[i] * m.axes[i].transpose();
    w += m.weights[i];
  }
  *weight = w;
  if (w <= 0) return Eigen::Vector3d::UnitZ();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(t);
  return Upward(solver.eigenvectors().col(2));
}

// Weighted median of the angles [rad] of cluster c's members to `mean`.
double MedianAngle(const Members& m, const std::vector<int>& label, int c, const Eigen::Vector3d& mean) {
  std::vector<std::pair<double, double>> angle_weight;
  for (std::size_t i = 0; i < m.axes.size(); ++i) {
    if (label[i] == c) angle_weight.emplace_back(AxialAngle(m.axes[i], mean), m.weights[i]);
  }
  return WeightedMedian(&angle_weight);
}

// Mode-seeking mean (mean shift): the principal axis of the members' tensor weighted by a Gaussian
// kernel of width `sigma` [rad] around the current mean, iterated from `mean`.
Eigen::Vector3d KernelMean(const Members& m, const std::vector<int>& label, int c, Eigen::Vector3d mean,
                           double sigma) {
  constexpr int kMaxSteps = 100;
  constexpr double kConvergedRad = 1e-9;
  for (int step = 0; step < kMaxSteps; ++step) {
    Eigen::Matrix3d t = Eigen::Matrix3d::Zero();
    double w = 0;
    for (std::size_t i = 0; i < m.axes.size(); ++i) {
      if (label[i] != c) continue;
      const double a = AxialAngle(m.axes[i], mean);
      const double k = m.weights[i] * std::exp(-0.5 * a * a / (sigma * sigma));
      t += k * m.axes[i] * m.axes[i].transpose();
      w += k;
    }
    if (!(w > 0)) return mean;
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(t);
    const Eigen::Vector3d next = Upward(solver.eigenvectors().col(2));
    const double moved = AxialAngle(next, mean);
    mean = next;
    if (moved < kConvergedRad) break;
  }
  return mean;
}

// The robust centre of cluster c: its mean and spread [rad] as the likelihood relabelling and the
// reported sets use them. A joint set is a sharp peak of planar elements; the elements of a
// broad neighbour that reach into it (fracture patches tilted towards a joint set 20 deg from the
// face-parallel fracture) sit on one side of the peak, several spreads out. The plain axial mean
// follows them and their RMS widens the cluster's K, which lets them in: a fixed point that on
// `synth face` pulled the 80/340 set 0.8 deg towards the fracture and swelled its share from
// 6.7 to 7.9 % (patches) or 9.0 % (triangles). Here the spread is the weighted median angle
// times the RMS/median ratio of a Gaussian cap, and the mean is the mode of the members under a
// kernel of kKernelSpreads per-axis spreads, started from the axial mean. `weight` (when given)
// receives the cluster's total weight.
Eigen::Vector3d RobustCentre(const Members& m, const std::vector<int>& label, int c, double* spread,
                             double* weight) {
  double w = 0;
  const Eigen::Vector3d start = AxialMean(m, label, c, &w);
  if (weight) *weight = w;
  const double sigma = std::max(kRmsPerMedian * MedianAngle(m, label, c, start), kMinSpreadDeg * kDeg) /
                       std::sqrt(2.0);  // per axis
  const Eigen::Vector3d mean = KernelMean(m, label, c, start, kKernelSpreads * sigma);
  if (spread) *spread = kRmsPerMedian * MedianAngle(m, label, c, mean);
  return mean;
}

// Assigns each vector to its nearest mean; -1 when farther than the noise angle.
bool Assign(const Members& m, const std::vector<Eigen::Vector3d>& means, double noise_cos,
            std::vector<int>* label) {
  bool changed = false;
  for (std::size_t i = 0; i < m.axes.size(); ++i) {
    int best = -1;
    double best_cos = noise_cos;
    for (std::size_t c = 0; c < means.size(); ++c) {
      const double cs = AxialCos(m.axes[i], means[c]);
      if (cs >= best_cos) {
        best_cos = cs;
        best = static_cast<int>(c);
      }
    }
    if ((*label)[i] != best) changed = true;
    (*label)[i] = best;
  }
  return changed;
}

// Weighted k-means++ seeding with the axial distance 1 - |a . c|.
std::vector<Eigen::Vector3d> SeedMeans(const Members& m, int k, core::Rng& rng) {
  std::vector<Eigen::Vector3d> means;
  std::vector<double> d(m.axes.size(), 1.0);
  for (int c = 0; c < k && c < static_cast<int>(m.axes.size()); ++c) {
    double total = 0;
    for (std::size_t i = 0; i < d.size(); ++i) total += m.weights[i] * d[i];
    if (total <= 0) break;
    double pick = rng.Uniform() * total;
    std::size_t chosen = d.size() - 1;
    for (std::size_t i = 0; i < d.size(); ++i) {
      pick -= m.weights[i] * d[i];
      if (pick <= 0) {
        chosen = i;
        break;
      }
    }
    means.push_back(Upward(m.axes[chosen]));
    for (std::size_t i = 0; i < d.size(); ++i) {
      d[i] = std::min(d[i], 1.0 - AxialCos(m.axes[i], means.back()));
    }
  }
  return means;
}

double RmsAngle(const Members& m, const std::vector<int>& label, int c,
                const Eigen::Vector3d& mean, Eigen::Vector3d* spread_axis) {
  double sum = 0, w = 0;
  Eigen::Matrix3d t = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < m.axes.size(); ++i) {
    if (label[i] != c) continue;
    const double a = AxialAngle(m.axes[i], mean);
    sum += m.weights[i] * a * a;
    w += m.weights[i];
    t += m.weights[i] * m.axes[i] * m.axes[i].transpose();
  }
  if (spread_axis) {
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(t);
    *spread_axis = solver.eigenvectors().col(1);  // direction of the largest spread about the mean
  }
  return w > 0 ? std::sqrt(sum / w) : 0.0;
}

// The axis of the densest cap of `cap_cos` (around one of up to 500 candidates) among the
// members whose axial cosine to every mean is below `outside_cos`, when the cap holds at least
// `min_weight`. ISODATA uses it twice:
// - beyond the noise angle, capped at the merge angle: a set that no seed reached (a set absorbed
//   by a large neighbour keeps that neighbour's spread below the split threshold);
// - beyond the merge angle, capped at half a bandwidth: a tight set beside a broad one (on a
//   scanned face a joint set 20 deg from the rough fresh fracture), which lies inside the broad
//   one's noise cone and is only a shoulder of the density at either bandwidth, so no peak
//   seeds it.
// (The cap is a part of the members outside, so their total weight needs no test of its own.)
bool SeedOutside(const Members& m, const std::vector<Eigen::Vector3d>& means, double outside_cos,
                 double cap_cos, double min_weight, Eigen::Vector3d* seed) {
  constexpr std::size_t kMaxCandidates = 500;
  std::vector<std::size_t> outside;
  for (std::size_t i = 0; i < m.axes.size(); ++i) {
    double best = -1;
    for (const auto& c : means) best = std::max(best, AxialCos(m.axes[i], c));
    if (best < outside_cos) outside.push_back(i);
  }
  if (outside.empty()) return false;
  const std::size_t stride = std::max<std::size_t>(1, outside.size() / kMaxCandidates);
  double best_mass = -1;
  Eigen::Vector3d best_axis;
  for (std::size_t k = 0; k < outside.size(); k += stride) {
    const auto& candidate = m.axes[outside[k]];
    double mass = 0;
    for (std::size_t j : outside) {
      if (AxialCos(candidate, m.axes[j]) >= cap_cos) mass += m.weights[j];
    }
    if (mass > best_mass) {
      best_mass = mass;
      best_axis = candidate;
    }
  }
  if (best_mass < min_weight) return false;
  *seed = Upward(best_axis);
  return true;
}

// Gaussian kernel density of the members (both signs) on a Fibonacci grid over the sphere.
class SphereDensity {
 public:
  SphereDensity(const Members& m, double bandwidth_deg);
  double At(const Eigen::Vector3d& x) const {
    index_.Nearest(x, 1, &nearest_, &d2_);
    return density_[nearest_[0]];
  }
  std::vector<Eigen::Vector3d> Peaks(const Members& m, const SphereClusterOptions& o) const;

 private:
  std::vector<Eigen::Vector3d> grid_;
  geometry::PointIndex index_;
  std::vector<double> density_;
  mutable std::vector<int> nearest_;
  mutable std::vector<double> d2_;
};

// The split history of ISODATA's clusters, by id. A split that the later steps undo (the halves'
// descendants merged back into one cluster, or discarded but for one) showed a single set wider
// than the split spread: the cluster it leaves is not split again. Without this the triangles of
// the noisy resampled meshes, whose joint sets spread 16-18 deg (3 cm triangles, 2 mm of vertex
// noise), were split and merged back in turn until the iteration cap.
class SplitHistory {
 public:
  int Add() {
    parent_.push_back(-1);
    frozen_.push_back(false);
    return static_cast<int>(parent_.size()) - 1;
  }
  std::pair<int, int> Split(int id) {
    const int a = Add(), b = Add();
    parent_[a] = parent_[b] = id;
    return {a, b};
  }
  bool Frozen(int id) const { return frozen_[id]; }
  // The id of the cluster that merging x and y gives, `alive` the ids before the merge: their
  // nearest common ancestor when no other cluster descends from it (the split undone), else new.
  int Merged(int x, int y, const std::vector<int>& alive) {
    for (int a = x; a >= 0; a = parent_[a]) {
      if (!Descends(y, a)) continue;
      for (int other : alive) {
        if (other != x && other != y && Descends(other, a)) return Add();
      }
      frozen_[a] = true;
      return a;
    }
    return Add();
  }
  // `gone` was discarded; when one cluster of `alive` alone descends from its parent, that split
  // is undone: the cluster takes the parent's id. When none does (a split whose halves were all
  // discarded), the same holds one generation up: a cluster split, one half split again and both
  // quarters discarded leaves the other half alone, which would otherwise split anew.
  void Discarded(int gone, std::vector<int>* alive) {
    for (int p = parent_[gone]; p >= 0; p = parent_[p]) {
      int heir = -1, count = 0;
      for (std::size_t c = 0; c < alive->size(); ++c) {
        if (Descends((*alive)[c], p)) heir = static_cast<int>(c), ++count;
      }
      if (count == 0) continue;
      if (count == 1) {
        (*alive)[heir] = p;
        frozen_[p] = true;
      }
      return;
    }
  }

 private:
  bool Descends(int id, int ancestor) const {
    for (int a = id; a >= 0; a = parent_[a]) {
      if (a == ancestor) return true;
    }
    return false;
  }
  std::vector<int> parent_;
  std::vector<char> frozen_;
};

// ISODATA iterations; k-means when `adapt` is false. `centre`: the members as the robust centres
// weigh them (ClusterAxes centre_weights), which also measure the spread of the split test.
std::vector<Eigen::Vector3d> Iterate(const Members& m, const Members& centre, const SphereClusterOptions& o, bool adapt,
                                     core::Rng& rng, std::vector<int>* label, int* iterations) {
  // ISODATA starts from the density peaks topped up to `initial_clusters` by k-means++ seeds: a
  // random start alone can leave a set unseeded, which no later split recovers when a larger
  // neighbour has absorbed it.
  std::vector<Eigen::Vector3d> means;
  if (adapt) {
    // Peaks at the bandwidth, then those of a twice sharper density that no peak is near: a
    // small planar set beside a broad cluster (a joint set next to the face-parallel fresh
    // fracture) is only a shoulder at the full bandwidth.
    means = SphereDensity(m, o.bandwidth_deg).Peaks(m, o);
    for (const auto& peak : SphereDensity(m, 0.5 * o.bandwidth_deg).Peaks(m, o)) {
      bool near = false;
      for (const auto& c : means) near = near || AxialAngle(c, peak) < o.merge_angle_deg * kDeg;
      if (!near && static_cast<int>(means.size()) < o.max_clusters) means.push_back(peak);
    }
  }
  if (static_cast<int>(means.size()) < o.initial_clusters) {
    for (const auto& seed : SeedMeans(m, o.initial_clusters, rng)) {
      if (static_cast<int>(means.size()) >= o.initial_clusters) break;
      bool near = false;
      for (const auto& c : means) near = near || AxialAngle(c, seed) < o.merge_angle_deg * kDeg;
      if (!near) means.push_back(seed);
    }
  }
  // During the iterations every vector joins its nearest mean (plain k-means); the noise cut is
  // applied to the final labels only, so a poor start cannot starve every cluster.
  const double noise_cos = -1.0;
  const double total_weight = std::accumulate(m.weights.begin(), m.weights.end(), 0.0);
  label->assign(m.axes.size(), -2);
  bool tight_seeded = false;
  SplitHistory history;
  std::vector<int> ids;  // per mean, its id in `history`
  for (std::size_t c = 0; c < means.size(); ++c) ids.push_back(history.Add());
  for (*iterations = 0; *iterations < o.max_iterations; ++*iterations) {
    bool changed = Assign(m, means, noise_cos, label);
    std::vector<Eigen::Vector3d> next;
    std::vector<double> next_weight;
    std::vector<int> next_ids, discarded;
    for (std::size_t c = 0; c < means.size(); ++c) {
      double w = 0;
      const Eigen::Vector3d mean = AxialMean(m, *label, static_cast<int>(c), &w);
      if (w <= 0 || (adapt && w < o.min_cluster_share * total_weight)) {
        changed = true;  // discarded: its members join other clusters next round
        discarded.push_back(ids[c]);
        continue;
      }
      next.push_back(mean);
      next_weight.push_back(w);
      next_ids.push_back(ids[c]);
    }
    for (int gone : discarded) history.Discarded(gone, &next_ids);
    if (adapt) {
      // Merge the closest pair below the merge angle (one per iteration keeps it stable).
      double best = o.merge_angle_deg * kDeg;
      int bi = -1, bj = -1;
      for (std::size_t i = 0; i < next.size(); ++i) {
        for (std::size_t j = i + 1; j < next.size(); ++j) {
          const double a = AxialAngle(next[i], next[j]);
          if (a < best) {
            best = a;
            bi = static_cast<int>(i);
            bj = static_cast<int>(j);
          }
        }
      }
      if (bi >= 0) {
        const Eigen::Matrix3d t = next_weight[bi] * next[bi] * next[bi].transpose() +
                                  next_weight[bj] * next[bj] * next[bj].transpose();
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(t);
        next[bi] = Upward(solver.eigenvectors().col(2));
        next_weight[bi] += next_weight[bj];
        next_ids[bi] = history.Merged(next_ids[bi], next_ids[bj], next_ids);
        next.erase(next.begin() + bj);
        next_weight.erase(next_weight.begin() + bj);
        next_ids.erase(next_ids.begin() + bj);
        changed = true;
      } else if (static_cast<int>(next.size()) < o.max_clusters) {
        Eigen::Vector3d seed;
        // A set that no seed reached.
        if (SeedOutside(m, next, std::cos(o.noise_angle_deg * kDeg),
                        std::cos(o.merge_angle_deg * kDeg), o.min_cluster_share * total_weight,
                        &seed)) {
          next.push_back(seed);
          next_ids.push_back(history.Add());
          means = std::move(next);
          ids = std::move(next_ids);
          continue;
        }
        // A tight set beside a broad one; once per run: a seed that the iterations merge back is
        // not offered again.
        if (!tight_seeded && SeedOutside(m, next, std::cos(o.merge_angle_deg * kDeg),
                                         std::cos(0.5 * o.bandwidth_deg * kDeg),
                                         o.min_cluster_share * total_weight, &seed)) {
          tight_seeded = true;
          next.push_back(seed);
          next_ids.push_back(history.Add());
          means = std::move(next);
          ids = std::move(next_ids);
          continue;
        }
        // Split the widest cluster whose spread exceeds the threshold. The spread weighs the
        // members as the robust centres do: a joint set's cluster is not split for the tail of
        // fresh fracture it holds, to be merged back and split again (weighed by area, the
        // triangles of `synth face` ran all 100 iterations so, and on the face of seed 2 ended
        // with 70/030 lost to noise; weighed by their relief, 1-2 iterations).
        Assign(m, next, noise_cos, label);
        int widest = -1;
        double widest_rms = o.split_spread_deg * kDeg;
        Eigen::Vector3d widest_axis;
        for (std::size_t c = 0; c < next.size(); ++c) {
          Eigen::Vector3d axis;
          if (history.Frozen(next_ids[c])) continue;  // its split was undone once
          const double rms = RmsAngle(centre, *label, static_cast<int>(c), next[c], &axis);
          if (rms > widest_rms) {
            widest_rms = rms;
            widest = static_cast<int>(c);
            widest_axis = axis;
          }
        }
        if (widest >= 0) {
          const Eigen::Vector3d mean = next[widest];
          next[widest] = Upward(std::cos(widest_rms) * mean + std::sin(widest_rms) * widest_axis);
          next.push_back(Upward(std::cos(widest_rms) * mean - std::sin(widest_rms) * widest_axis));
          const auto [a, b] = history.Split(next_ids[widest]);
          next_ids[widest] = a;
          next_ids.push_back(b);
          changed = true;
        }
      }
    }
    means = std::move(next);
    ids = std::move(next_ids);
    if (means.empty()) break;
    if (!changed) break;
  }
  // The labels of the means returned (also when the cap ended the iterations after a split or a
  // merge; converged, they are the last round's).
  if (!means.empty()) Assign(m, means, noise_cos, label);
  return means;
}

SphereDensity::SphereDensity(const Members& m, double bandwidth_deg)
    : grid_(kDensityGridNodes), index_([&] {
        const double golden = M_PI * (3.0 - std::sqrt(5.0));
        for (int i = 0; i < kDensityGridNodes; ++i) {
          const double z = 1.0 - (i + 0.5) * 2.0 / kDensityGridNodes;
          const double r = std::sqrt(1.0 - z * z);
          grid_[i] = Eigen::Vector3d(r * std::cos(golden * i), r * std::sin(golden * i), z);
        }
        return geometry::PointIndex(grid_);
      }()) {
  // Bin the axes (both signs) onto the grid, then smooth bin masses over the kernel support.
  std::vector<double> mass(grid_.size(), 0.0);
  std::vector<int> nearest;
  std::vector<double> d2;
  for (std::size_t i = 0; i < m.axes.size(); ++i) {
    for (double sign : {1.0, -1.0}) {
      index_.Nearest(sign * m.axes[i], 1, &nearest, &d2);
      mass[nearest[0]] += m.weights[i];
    }
  }
  const double bw = bandwidth_deg * kDeg;
  // Scatter each occupied node's mass over the kernel support (3 sigma): cost grows with the
  // occupied nodes, which clustered data keeps few.
  density_.assign(grid_.size(), 0.0);
  std::vector<int> around;
  for (std::size_t j = 0; j < grid_.size(); ++j) {
    if (mass[j] == 0) continue;
    index_.Radius(grid_[j], Chord(3.0 * bw), &around);
    for (int g : around) {
      const double a = std::acos(std::clamp(grid_[g].dot(grid_[j]), -1.0, 1.0));
      density_[g] += mass[j] * std::exp(-0.5 * a * a / (bw * bw));
    }
  }
}

// Peaks of the density.
std::vector<Eigen::Vector3d> SphereDensity::Peaks(const Members& /*m*/,
                                                  const SphereClusterOptions& o) const {
  const double bw = o.bandwidth_deg * kDeg;
  const std::vector<double>& density = density_;
  const std::vector<Eigen::Vector3d>& grid = grid_;
  std::vector<int> around;
  // A peak is a node of the upper hemisphere that no node within one bandwidth exceeds, and that
  // stands above `min_peak_density` times the density a uniform spread of the same mass gives
  // (the mean over the sphere): this keeps noise bumps and set tails out.
  const double mean_density =
      std::accumulate(density.begin(), density.end(), 0.0) / static_cast<double>(grid.size());
  std::vector<std::size_t> candidates;
  for (std::size_t g = 0; g < grid.size(); ++g) {
    if (grid[g].z() < -1e-9 || density[g] < o.min_peak_density * mean_density) continue;
    index_.Radius(grid[g], Chord(bw), &around);
    bool is_max = true;
    for (int j : around) {
      if (density[j] > density[g] || (density[j] == density[g] && static_cast<std::size_t>(j) < g)) {
        is_max = false;
        break;
      }
    }
    if (is_max) candidates.push_back(g);
  }
  std::sort(candidates.begin(), candidates.end(), [&](auto a, auto b) {
    return density[a] != density[b] ? density[a] > density[b] : a < b;
  });
  // Peaks closer than the merge angle (also across the horizon, axially) keep the higher one.
  std::vector<Eigen::Vector3d> peaks;
  for (std::size_t g : candidates) {
    if (static_cast<int>(peaks.size()) >= o.max_clusters) break;
    bool near = false;
    for (const auto& p : peaks) near = near || AxialAngle(p, grid[g]) < o.merge_angle_deg * kDeg;
    if (!near) peaks.push_back(Upward(grid[g]));
  }
  return peaks;
}

}  // namespace

const char* ClusterMethodName(ClusterMethod method) {
  switch (method) {
    case ClusterMethod::kIsodata: return "isodata";
    case ClusterMethod::kKMeans: return "kmeans";
    case ClusterMethod::kDensityPeaks: return "density";
  }
  return "?";
}

ClusterMethod ClusterMethodFromName(const std::string& name) {
  for (auto m : {ClusterMethod::kIsodata, ClusterMethod::kKMeans, ClusterMethod::kDensityPeaks}) {
    if (name == ClusterMethodName(m)) return m;
  }
  throw UsageError("unknown clustering method '" + name + "' (use isodata, kmeans or density)");
}

bool SphereClusterOptions::Check(std::string* why) const {
  if (initial_clusters < 1 || max_clusters < initial_clusters) {
    *why = "need 1 <= --initial-sets <= --max-sets";
    return false;
  }
  for (double a : {split_spread_deg, merge_angle_deg, noise_angle_deg, bandwidth_deg}) {
    if (!(a > 0 && a <= 90)) {
      *why = "clustering angles must lie in (0, 90] degrees";
      return false;
    }
  }
  if (!(min_cluster_share >= 0 && min_cluster_share < 1)) {
    *why = "--min-set-share must lie in [0, 1)";
    return false;
  }
  if (max_iterations < 1) {
    *why = "--max-iterations must be >= 1";
    return false;
  }
  return true;
}

namespace {

// The axes of positive finite length and positive weight, normalised.
Members UsableAxes(const std::vector<Eigen::Vector3d>& axes, const std::vector<double>& weights) {
  Members m;
  for (std::size_t i = 0; i < axes.size(); ++i) {
    const double n = axes[i].norm();
    if (!(n > 0) || !(weights[i] > 0) || !std::isfinite(n)) continue;
    m.axes.push_back(axes[i] / n);
    m.weights.push_back(weights[i]);
    m.source.push_back(i);
  }
  return m;
}

}  // namespace

Eigen::Vector3d RobustMeanAxis(const std::vector<Eigen::Vector3d>& axes, const std::vector<double>& weights) {
  if (axes.size() != weights.size()) throw Error("RobustMeanAxis: axes and weights differ in size");
  const Members m = UsableAxes(axes, weights);
  if (m.axes.empty()) return Eigen::Vector3d::UnitZ();
  return RobustCentre(m, std::vector<int>(m.axes.size(), 0), 0, nullptr, nullptr);
}

SphereClustering ClusterAxes(const std::vector<Eigen::Vector3d>& axes,
                             const std::vector<double>& weights,
                             const SphereClusterOptions& options, core::Rng& rng,
                             const std::vector<double>* centre_weights) {
  std::string why;
  if (!options.Check(&why)) throw UsageError(why);
  if (axes.size() != weights.size()) throw Error("ClusterAxes: axes and weights differ in size");
  if (centre_weights && centre_weights->size() != axes.size()) {
    throw Error("ClusterAxes: axes and centre weights differ in size");
  }
  const Members m = UsableAxes(axes, weights);
  // The members as the robust centres weigh them.
  Members centre = m;
  if (centre_weights) {
    for (std::size_t i = 0; i < m.axes.size(); ++i) {
      const double w = (*centre_weights)[m.source[i]];
      if (!(w > 0) || !std::isfinite(w)) throw Error("ClusterAxes: centre weights must be positive");
      centre.weights[i] = w;
    }
  }
  SphereClustering out;
  out.label.assign(axes.size(), -1);
  if (m.axes.empty()) return out;

  std::vector<int> label;
  std::vector<Eigen::Vector3d> means;
  const double noise_cos = std::cos(options.noise_angle_deg * kDeg);
  if (options.method == ClusterMethod::kDensityPeaks) {
    means = SphereDensity(m, options.bandwidth_deg).Peaks(m, options);
    label.assign(m.axes.size(), -2);
    Assign(m, means, noise_cos, &label);
    // Refine each peak to the axial mean of its members, then drop small ones.
    for (std::size_t c = 0; c < means.size(); ++c) {
      double w;
      means[c] = AxialMean(m, label, static_cast<int>(c), &w);
    }
    Assign(m, means, noise_cos, &label);
    out.iterations = 1;
  } else {
    means = Iterate(m, centre, options, options.method == ClusterMethod::kIsodata, rng, &label,
                    &out.iterations);
  }

  // Drop clusters under the minimum share, order the rest by weight, reassign, then measure.
  const double total = std::accumulate(m.weights.begin(), m.weights.end(), 0.0);
  std::vector<std::pair<double, Eigen::Vector3d>> kept;
  for (std::size_t c = 0; c < means.size(); ++c) {
    double w = 0;
    const Eigen::Vector3d mean = AxialMean(m, label, static_cast<int>(c), &w);
    if (w > 0 && w >= options.min_cluster_share * total) kept.emplace_back(w, mean);
  }
  std::stable_sort(kept.begin(), kept.end(),
                   [](const auto& a, const auto& b) { return a.first > b.first; });
  means.clear();
  for (const auto& k : kept) means.push_back(k.second);
  Assign(m, means, noise_cos, &label);
  if (options.method != ClusterMethod::kKMeans) {
    // Nearest-mean labels let a broad cluster's tail swell a tight neighbour (a joint set beside
    // the face-parallel fresh fracture): relabel by the likelihood under a mixture of Fisher
    // distributions, log share + log K + K (|cos| - 1) with K = 1 / rms^2, in rounds until the
    // labels stop changing (kMaxLikelihoodRounds), each cluster at its robust centre and spread
    // (RobustCentre) of the labels of the round before.
    // With the uniform background (options.uniform_background) an element may also be labelled
    // noise inside a set's noise angle, where the uniform density over the hemisphere, at the
    // share the background held in the round before, explains it better than every set. Near its
    // mean a set's density is K / (2 pi) exp(K (|cos| - 1)) per steradian and the uniform one
    // 1 / (2 pi): the background scores log(share). It starts at the weight the nearest-mean
    // labels leave beyond the noise angle (a background that starts empty stays empty).
    auto noise_weight = [&] {
      double w = 0;
      for (std::size_t i = 0; i < m.axes.size(); ++i) {
        if (label[i] < 0) w += m.weights[i];
      }
      return w;
    };
    double background = noise_weight();
    std::vector<char> taken(m.axes.size(), 0);  // by the background from a set within the noise angle
    for (int round = 0; round < kMaxLikelihoodRounds; ++round) {
      bool changed = false;
      const double background_score = options.uniform_background && background > 0
                                          ? std::log(background / total)
                                          : -std::numeric_limits<double>::infinity();
      std::vector<double> score_offset(means.size()), kappa(means.size());
      for (std::size_t c = 0; c < means.size(); ++c) {
        double w = 0, spread = 0;
        AxialMean(m, label, static_cast<int>(c), &w);
        means[c] = RobustCentre(centre, label, static_cast<int>(c), &spread, nullptr);
        const double rms = std::max(spread, kMinSpreadDeg * kDeg);
        kappa[c] = 1.0 / (rms * rms);
        score_offset[c] = std::log(std::max(w, 1e-300) / total) + std::log(kappa[c]);
      }
      for (std::size_t i = 0; i < m.axes.size(); ++i) {
        int best = -1;
        double best_score = background_score;
        bool near = false;
        for (std::size_t c = 0; c < means.size(); ++c) {
          const double cs = AxialCos(m.axes[i], means[c]);
          if (cs < noise_cos) continue;
          near = true;
          const double score = score_offset[c] + kappa[c] * (cs - 1.0);
          if (score > best_score) {
            best_score = score;
            best = static_cast<int>(c);
          }
        }
        taken[i] = near && best < 0;
        changed = changed || label[i] != best;
        label[i] = best;
      }
      ++out.likelihood_rounds;
      // A cluster that the relabelling left under the minimum share is dropped as before it, its
      // members relabelled among the rest in the next round.
      std::vector<double> share(means.size(), 0.0);
      for (std::size_t i = 0; i < m.axes.size(); ++i) {
        if (label[i] >= 0) share[label[i]] += m.weights[i];
      }
      int smallest = -1;
      for (std::size_t c = 0; c < means.size() && means.size() > 1; ++c) {
        if (share[c] < options.min_cluster_share * total && (smallest < 0 || share[c] < share[smallest])) {
          smallest = static_cast<int>(c);
        }
      }
      if (smallest >= 0) {
        std::fill(taken.begin(), taken.end(), 0);  // relabelled in the next round
        means.erase(means.begin() + smallest);
        for (int& l : label) l = l == smallest ? -1 : l > smallest ? l - 1 : l;
        changed = true;
      }
      background = noise_weight();
      if (!changed) break;
    }
    for (std::size_t i = 0; i < m.axes.size(); ++i) {
      if (taken[i]) out.background_share += m.weights[i] / total;
    }
  }
  for (std::size_t c = 0; c < means.size(); ++c) {
    SphereCluster sc;
    sc.mean_axis = options.method == ClusterMethod::kKMeans
                       ? AxialMean(m, label, static_cast<int>(c), &sc.weight)
                       : RobustCentre(m, label, static_cast<int>(c), nullptr, &sc.weight);
    Eigen::Vector3d resultant = Eigen::Vector3d::Zero();
    for (std::size_t i = 0; i < m.axes.size(); ++i) {
      if (label[i] != static_cast<int>(c)) continue;
      ++sc.members;
      resultant += m.weights[i] * (m.axes[i].dot(sc.mean_axis) >= 0 ? m.axes[i] : -m.axes[i]);
    }
    sc.rms_angle_deg = RmsAngle(m, label, static_cast<int>(c), sc.mean_axis, nullptr) / kDeg;
    // Fisher K with the weights rescaled to the member count: (N - 1) / (N (1 - Rbar)).
    const double rbar = sc.weight > 0 ? resultant.norm() / sc.weight : 0.0;
    const double n = static_cast<double>(sc.members);
    sc.fisher_k = (n > 1 && rbar < 1) ? (n - 1) / (n * (1 - rbar)) : 0.0;
    sc.cone63_deg = sc.fisher_k > 0 ? 81.0 / std::sqrt(sc.fisher_k) : 0.0;
    out.clusters.push_back(sc);
  }
  for (std::size_t i = 0; i < m.axes.size(); ++i) {
    out.label[m.source[i]] = label[i];
    if (label[i] < 0) out.noise_share += m.weights[i] / total;
  }
  return out;
}

}  // namespace tk::rockmass
