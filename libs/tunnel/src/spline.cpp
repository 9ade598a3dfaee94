#include "tk/tunnel/spline.hpp"

#include <Eigen/Dense>
#include <cmath>

#include "tk/core/error.hpp"

namespace tk::tunnel {

void CubicBasis(double u, int derivative, double w[4]) {
  const double v = 1.0 - u;
  switch (derivative) {
    case 0:
      w[0] = v * v * v / 6.0;
      w[1] = (3 * u * u * u - 6 * u * u + 4) / 6.0;
      w[2] = (-3 * u * u * u + 3 * u * u + 3 * u + 1) / 6.0;
      w[3] = u * u * u / 6.0;
      break;
    case 1:
      w[0] = -v * v / 2.0;
      w[1] = (3 * u * u - 4 * u) / 2.0;
      w[2] = (-3 * u * u + 2 * u + 1) / 2.0;
      w[3] = u * u / 2.0;
      break;
    default:
      w[0] = v;
      w[1] = 3 * u - 2;
      w[2] = -3 * u + 1;
      w[3] = u;
      break;
  }
}

namespace {

void LocateIn(bool periodic, int k, double t, int* segment, double* u, double* scale) {
  const int segments = periodic ? k : k - 3;
  if (periodic) {
    t -= std::floor(t);
  } else {
    t = std::min(1.0, std::max(0.0, t));
  }
  const double x = t * segments;
  int j = static_cast<int>(std::floor(x));
  if (j >= segments) j = segments - 1;
  if (j < 0) j = 0;
  *segment = j;
  *u = x - j;
  *scale = segments;
}

}  // namespace

void CubicBSpline::Locate(double t, int* segment, double* u, double* scale) const {
  LocateIn(periodic_, control_points(), t, segment, u, scale);
}

CubicBSpline CubicBSpline::Fit(const std::vector<double>& t, const Eigen::MatrixXd& values,
                               int control_points, double lambda, bool periodic,
                               const std::vector<double>& weights) {
  const int k = control_points;
  if (k < 4) throw Error("smoothing spline: needs at least 4 control points");
  if (static_cast<Eigen::Index>(t.size()) != values.rows() ||
      (!weights.empty() && weights.size() != t.size())) {
    throw Error("smoothing spline: parameter, value and weight counts differ");
  }
  const int d = static_cast<int>(values.cols());
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(k, k);
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(k, d);
  for (std::size_t i = 0; i < t.size(); ++i) {
    int seg;
    double u, scale, w[4];
    LocateIn(periodic, k, t[i], &seg, &u, &scale);
    CubicBasis(u, 0, w);
    const double wi = weights.empty() ? 1.0 : weights[i];
    int idx[4];
    for (int m = 0; m < 4; ++m) idx[m] = periodic ? (seg + m) % k : seg + m;
    for (int m = 0; m < 4; ++m) {
      for (int n = 0; n < 4; ++n) a(idx[m], idx[n]) += wi * w[m] * w[n];
      rhs.row(idx[m]) += wi * w[m] * values.row(static_cast<Eigen::Index>(i));
    }
  }
  // Second-difference penalty D^T D.
  const int rows = periodic ? k : k - 2;
  for (int r = 0; r < rows; ++r) {
    const int idx[3] = {r % k, (r + 1) % k, (r + 2) % k};
    const double c[3] = {1.0, -2.0, 1.0};
    for (int m = 0; m < 3; ++m) {
      for (int n = 0; n < 3; ++n) a(idx[m], idx[n]) += lambda * c[m] * c[n];
    }
  }
  // A tiny ridge keeps control points without data (and without penalty leverage) determined.
  const double ridge = 1e-10 * std::max(1.0, a.diagonal().maxCoeff());
  a.diagonal().array() += ridge;
  Eigen::LDLT<Eigen::MatrixXd> ldlt(a);
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) {
    throw Error("smoothing spline: singular normal equations");
  }
  CubicBSpline s;
  s.periodic_ = periodic;
  s.control_ = ldlt.solve(rhs);
  if (!s.control_.allFinite()) throw Error("smoothing spline: the fit is not finite");
  return s;
}

Eigen::VectorXd CubicBSpline::Evaluate(double t, int derivative) const {
  int seg;
  double u, scale, w[4];
  Locate(t, &seg, &u, &scale);
  CubicBasis(u, derivative, w);
  const int k = control_points();
  Eigen::VectorXd out = Eigen::VectorXd::Zero(dimension());
  for (int m = 0; m < 4; ++m) {
    const int idx = periodic_ ? (seg + m) % k : seg + m;
    out += w[m] * control_.row(idx).transpose();
  }
  return out * std::pow(scale, derivative);
}

Eigen::MatrixXd CubicBSpline::Sample(int count) const {
  Eigen::MatrixXd out(count, dimension());
  for (int i = 0; i < count; ++i) {
    const double t = periodic_ ? static_cast<double>(i) / count
                               : (count > 1 ? static_cast<double>(i) / (count - 1) : 0.0);
    out.row(i) = Evaluate(t).transpose();
  }
  return out;
}

}  // namespace tk::tunnel
