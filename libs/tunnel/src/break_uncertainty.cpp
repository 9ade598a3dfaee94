#include "break_uncertainty.hpp"

#include <algorithm>
#include <cmath>

namespace tk::tunnel::detail {

int NearestSample(const std::vector<Eigen::Vector2d>& curve, bool closed, const Eigen::Vector2d& q, int hint,
                  int window) {
  const int m = static_cast<int>(curve.size());
  int best = -1;
  double best_d2 = 1e300;
  const int from = hint < 0 ? 0 : hint - window;
  const int to = hint < 0 ? m - 1 : hint + window;
  for (int j = from; j <= to; ++j) {
    int k = j;
    if (closed) k = ((k % m) + m) % m;
    else if (k < 0 || k >= m) continue;
    const double d2 = (curve[static_cast<std::size_t>(k)] - q).squaredNorm();
    if (d2 < best_d2) {
      best_d2 = d2;
      best = k;
    }
  }
  return best;
}

namespace {

// Variance of one run's area: rays [first, last] (indices modulo the ray count); `forward`: the
// curve's samples follow the rays' order; `whole`: the run goes around the closed curve.
double RunVariance(const Profile& p, const std::vector<BreakRay>& rays, int first, int last, bool forward,
                   bool whole) {
  const int n = static_cast<int>(rays.size());
  const int m = static_cast<int>(p.curve.size());
  double length = 0;
  for (int i = first;; i = (i + 1) % n) {
    length += rays[static_cast<std::size_t>(i)].length_m;
    if (i == last) break;
  }
  // The run's samples along the curve, widened to two knot spacings.
  int a = rays[static_cast<std::size_t>(first)].sample, b = rays[static_cast<std::size_t>(last)].sample;
  if (!forward) std::swap(a, b);
  int span = p.closed ? ((b - a) % m + m) % m : std::max(0, b - a);
  if (whole) span = m - 1;
  const int widen = std::max(0, static_cast<int>(std::ceil(2 * p.knot_spacing_samples)) - span) / 2;
  a -= widen;
  b = a + span + 2 * widen;
  double w = 0, w2 = 0;
  for (int j = a; j <= b; ++j) {
    int k = j;
    if (p.closed) k = ((k % m) + m) % m;
    else if (k < 0 || k >= m) continue;
    w += p.foot_weight[static_cast<std::size_t>(k)];
    w2 += p.foot_weight2[static_cast<std::size_t>(k)];
  }
  if (!(w > 0)) return 0.0;  // no point there: not measured (cannot happen off unseen arcs)
  return p.noise_sigma_m * p.noise_sigma_m * length * length * w2 / (w * w);
}

}  // namespace

BreakErrors BreakStandardErrors(const Profile& profile, const std::vector<BreakRay>& rays) {
  BreakErrors e;
  const int n = static_cast<int>(rays.size());
  const int m = static_cast<int>(profile.curve.size());
  if (n == 0 || profile.foot_weight.size() != static_cast<std::size_t>(m) || !std::isfinite(profile.noise_sigma_m)) {
    return e;
  }
  auto usable = [&](int i) {
    const BreakRay& r = rays[static_cast<std::size_t>(i)];
    return r.hit && r.seen && r.sample >= 0;
  };
  auto same_run = [&](int i, int j) {
    return usable(i) && usable(j) && rays[static_cast<std::size_t>(i)].over == rays[static_cast<std::size_t>(j)].over;
  };
  // Start at a run boundary so that a run across ray 0 is taken whole.
  int start = 0;
  while (start < n && same_run((start + n - 1) % n, start)) ++start;
  // Whether the curve's samples run with the rays (both counterclockwise about the design, as a
  // profile is fitted) or against them: the sign of the sample steps between neighbouring rays.
  long steps = 0;
  for (int i = 0; i + 1 < n; ++i) {
    if (!rays[static_cast<std::size_t>(i)].hit || !rays[static_cast<std::size_t>(i + 1)].hit) continue;
    int d = rays[static_cast<std::size_t>(i + 1)].sample - rays[static_cast<std::size_t>(i)].sample;
    if (profile.closed) d = ((d % m) + m + m / 2) % m - m / 2;
    steps += d;
  }
  const bool forward = steps >= 0;
  double over = 0, under = 0;
  if (start == n) {  // one run around the whole curve
    if (usable(0)) (rays[0].over ? over : under) += RunVariance(profile, rays, 0, n - 1, forward, true);
  } else {
    for (int k = 0; k < n;) {
      const int first = (start + k) % n;
      int len = 1;
      while (k + len < n && same_run((first + len - 1) % n, (first + len) % n)) ++len;
      if (usable(first)) {
        (rays[static_cast<std::size_t>(first)].over ? over : under) +=
            RunVariance(profile, rays, first, (first + len - 1) % n, forward, false);
      }
      k += len;
    }
  }
  e.over_m2 = std::sqrt(over);
  e.under_m2 = std::sqrt(under);
  return e;
}

}  // namespace tk::tunnel::detail
