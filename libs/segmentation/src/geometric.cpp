#include "tk/segmentation/geometric.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "tk/core/parallel.hpp"

namespace tk::segmentation {
namespace {
constexpr double kPi = 3.14159265358979323846;
}

bool GeometricOptions::Check(std::string* why) const {
  if (!(slab_m > 0)) return *why = "geometric: --slab must be > 0", false;
  if (angle_bins < 8) return *why = "geometric: --angle-bins >= 8", false;
  if (!(quantile > 0 && quantile <= 1)) return *why = "geometric: quantile in (0, 1]", false;
  if (harmonics < 1 || 2 * harmonics + 1 > angle_bins / 2) return *why = "geometric: 1 <= harmonics <= angle bins / 4", false;
  if (!(threshold_m > 0)) return *why = "geometric: --threshold must be > 0", false;
  if (iterations < 1) return *why = "geometric: iterations >= 1", false;
  return true;
}

BinaryPrediction PredictGeometric(const TunnelCoordinates& coords, const GeometricOptions& o) {
  const std::size_t n = coords.shv.size();
  BinaryPrediction out;
  out.label.assign(n, 0);
  out.confidence.assign(n, 0.5f);
  out.residual_m.assign(n, 0.0f);
  if (n == 0) return out;
  float lo = coords.shv[0].x(), hi = lo;
  for (const auto& p : coords.shv) {
    lo = std::min(lo, p.x());
    hi = std::max(hi, p.x());
  }
  const int slabs = std::max(1, static_cast<int>(std::ceil((double(hi) - double(lo)) / o.slab_m + 1e-9)));
  std::vector<std::vector<int>> members(static_cast<std::size_t>(slabs));
  for (std::size_t i = 0; i < n; ++i) {
    const int b = std::clamp(static_cast<int>((double(coords.shv[i].x()) - lo) / o.slab_m), 0, slabs - 1);
    members[static_cast<std::size_t>(b)].push_back(static_cast<int>(i));
  }
  const int nb = o.angle_bins;
  const int cols = 2 * o.harmonics + 1;
  auto basis = [&](double th, Eigen::RowVectorXd* row) {
    (*row)(0) = 1.0;
    for (int k = 1; k <= o.harmonics; ++k) {
      (*row)(2 * k - 1) = std::cos(k * th);
      (*row)(2 * k) = std::sin(k * th);
    }
  };
  core::ParallelFor(0, slabs, [&](std::int64_t b) {
    // The slab and its neighbours feed the fit (a slab alone may be thin); only its own points
    // are labelled.
    std::vector<std::vector<double>> rho(static_cast<std::size_t>(nb));
    for (std::int64_t nbi = std::max<std::int64_t>(0, b - 1); nbi <= std::min<std::int64_t>(slabs - 1, b + 1); ++nbi) {
      for (int i : members[static_cast<std::size_t>(nbi)]) {
        const auto& p = coords.shv[static_cast<std::size_t>(i)];
        const double th = std::atan2(double(p.z()), double(p.y()));
        const int a = std::clamp(static_cast<int>((th + kPi) / (2 * kPi) * nb), 0, nb - 1);
        rho[static_cast<std::size_t>(a)].push_back(std::hypot(double(p.y()), double(p.z())));
      }
    }
    std::vector<double> th_bin, q_bin;
    for (int a = 0; a < nb; ++a) {
      auto& v = rho[static_cast<std::size_t>(a)];
      if (v.size() < 3) continue;
      const std::size_t k = std::min(v.size() - 1, static_cast<std::size_t>(o.quantile * double(v.size())));
      std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
      th_bin.push_back(-kPi + (a + 0.5) * 2 * kPi / nb);
      q_bin.push_back(v[k]);
    }
    Eigen::VectorXd coef = Eigen::VectorXd::Zero(cols);
    const int m = static_cast<int>(q_bin.size());
    if (m >= cols + 2) {
      std::vector<double> w(static_cast<std::size_t>(m), 1.0);
      Eigen::RowVectorXd row(cols);
      for (int it = 0; it < o.iterations; ++it) {
        Eigen::MatrixXd ata = Eigen::MatrixXd::Identity(cols, cols) * 1e-6;
        Eigen::VectorXd atb = Eigen::VectorXd::Zero(cols);
        for (int j = 0; j < m; ++j) {
          basis(th_bin[static_cast<std::size_t>(j)], &row);
          ata += w[static_cast<std::size_t>(j)] * row.transpose() * row;
          atb += w[static_cast<std::size_t>(j)] * row.transpose() * q_bin[static_cast<std::size_t>(j)];
        }
        coef = ata.ldlt().solve(atb);
        for (int j = 0; j < m; ++j) {
          basis(th_bin[static_cast<std::size_t>(j)], &row);
          const double e = q_bin[static_cast<std::size_t>(j)] - row.dot(coef);  // < 0: inside
          // One-sided: bins well inside the curve are objects hiding the wall; Huber outside.
          w[static_cast<std::size_t>(j)] = e < -o.threshold_m ? 0.0 : (e > o.threshold_m ? o.threshold_m / e : 1.0);
        }
      }
    } else {
      double mx = 0;
      for (double q : q_bin) mx = std::max(mx, q);
      coef(0) = mx;
    }
    Eigen::RowVectorXd row(cols);
    for (int i : members[static_cast<std::size_t>(b)]) {
      const auto& p = coords.shv[static_cast<std::size_t>(i)];
      const double th = std::atan2(double(p.z()), double(p.y()));
      basis(th, &row);
      const double resid = row.dot(coef) - std::hypot(double(p.y()), double(p.z()));  // > 0: inside
      const bool object = resid > o.threshold_m;
      out.residual_m[static_cast<std::size_t>(i)] = static_cast<float>(resid);
      out.label[static_cast<std::size_t>(i)] = object ? 1 : 0;
      const double margin = std::min(1.0, std::abs(resid - o.threshold_m) / o.threshold_m);
      out.confidence[static_cast<std::size_t>(i)] = static_cast<float>(0.5 + 0.5 * margin);
    }
  });
  return out;
}

float WallResidualChannel(float residual_m) { return std::clamp(residual_m * 10.0f, -5.0f, 15.0f); }

}  // namespace tk::segmentation
