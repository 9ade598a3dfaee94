#include "local_plane.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

namespace tk::rockmass {

namespace {

constexpr int kMinRobustNeighbours = 8;  // below this a median says little; PCA instead
constexpr double kInlierSigmas = 2.5;
constexpr int kRefits = 2;

// The plane through `centre` with normal `n`: squared residuals of points[idx].
void SquaredResiduals(const Eigen::Vector3d* points, const std::vector<int>& idx, const Eigen::Vector3d& centre,
                      const Eigen::Vector3d& n, std::vector<double>* r2) {
  r2->resize(idx.size());
  for (std::size_t a = 0; a < idx.size(); ++a) {
    const double d = (points[static_cast<std::size_t>(idx[a])] - centre).dot(n);
    (*r2)[a] = d * d;
  }
}

// The median-rank squared residual (the smallest that a majority of the points stays within).
double MajorityResidual2(std::vector<double> r2) {
  const auto h = r2.begin() + static_cast<std::ptrdiff_t>(r2.size() / 2);
  std::nth_element(r2.begin(), h, r2.end());
  return *h;
}

}  // namespace

LocalPlane PcaPlane(const Eigen::Vector3d* points, const std::vector<int>& idx) {
  LocalPlane out;
  const int c = static_cast<int>(idx.size());
  out.fitted = c;
  if (c < 3) return out;
  // Centred on the first point before the mean, so UTM-size coordinates keep their precision.
  const Eigen::Vector3d origin = points[static_cast<std::size_t>(idx[0])];
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (int j : idx) mean += points[static_cast<std::size_t>(j)] - origin;
  mean /= c;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (int j : idx) {
    const Eigen::Vector3d d = points[static_cast<std::size_t>(j)] - origin - mean;
    cov += d * d.transpose();
  }
  cov /= c;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
  es.computeDirect(cov);
  const Eigen::Vector3d ev = es.eigenvalues().cwiseMax(0.0);  // increasing
  out.centre = origin + mean;
  out.eigenvalues = ev;
  if (!(ev(1) > 1e-12 * std::max(ev.sum(), 1e-300))) return out;  // a line of points: no normal
  out.normal = es.eigenvectors().col(0).normalized();
  return out;
}

LocalPlane RobustPlane(const Eigen::Vector3d* points, const std::vector<int>& idx, const Eigen::Vector3d& query,
                       const LocalPlane& pca, int trials, core::Rng& rng) {
  const std::size_t c = idx.size();
  if (c < static_cast<std::size_t>(kMinRobustNeighbours) || pca.normal.norm() == 0) return pca;
  // Rousseeuw's small-sample correction of the median-based standard deviation.
  const double scale = 1.4826 * (1.0 + 5.0 / static_cast<double>(c - 3));
  const double limit2 = kInlierSigmas * kInlierSigmas * scale * scale;
  std::vector<double> r2;
  double best = std::numeric_limits<double>::infinity();
  Eigen::Vector3d best_n = Eigen::Vector3d::Zero(), best_centre = Eigen::Vector3d::Zero();
  auto consider = [&](const Eigen::Vector3d& centre, const Eigen::Vector3d& n) {
    SquaredResiduals(points, idx, centre, n, &r2);
    const double score = MajorityResidual2(r2);
    const double q = (query - centre).dot(n);
    if (score < best && q * q <= limit2 * score) {
      best = score;
      best_n = n;
      best_centre = centre;
    }
  };
  consider(pca.centre, pca.normal);
  for (int t = 0; t < trials; ++t) {
    const auto a = rng.Index(c), b = rng.Index(c), d = rng.Index(c);
    if (a == b || b == d || a == d) continue;
    const Eigen::Vector3d& pa = points[static_cast<std::size_t>(idx[a])];
    const Eigen::Vector3d n = (points[static_cast<std::size_t>(idx[b])] - pa)
                                  .cross(points[static_cast<std::size_t>(idx[d])] - pa);
    if (!(n.norm() > 0)) continue;
    consider(pa, n.normalized());
  }
  if (best_n.norm() == 0) return pca;
  // Refit to the inliers of the chosen plane.
  LocalPlane fit;
  fit.centre = best_centre;
  fit.normal = best_n;
  double threshold2 = limit2 * best;
  std::vector<int> inliers;
  for (int refit = 0; refit < kRefits; ++refit) {
    SquaredResiduals(points, idx, fit.centre, fit.normal, &r2);
    inliers.clear();
    for (std::size_t a = 0; a < c; ++a) {
      if (r2[a] <= threshold2) inliers.push_back(idx[a]);
    }
    const LocalPlane next = PcaPlane(points, inliers);
    if (next.normal.norm() == 0) break;
    fit = next;
    // The threshold from the refitted plane's majority residual, as for the candidates.
    SquaredResiduals(points, idx, fit.centre, fit.normal, &r2);
    threshold2 = limit2 * MajorityResidual2(r2);
  }
  if (fit.fitted == 0) return pca;
  return fit;
}

}  // namespace tk::rockmass
