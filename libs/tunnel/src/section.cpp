#include "tk/tunnel/section.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "tk/core/error.hpp"
#include "tk/core/statistics.hpp"
#include "tk/geometry/point_index.hpp"
#include "tk/tunnel/slab_projection.hpp"

namespace tk::tunnel {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}  // namespace

bool SectionPlacementOptions::Check(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!(spacing_m > 0)) return fail("--spacing must be > 0");
  if (!(min_spacing_m > 0) || min_spacing_m > spacing_m) {
    return fail("--min-spacing must be > 0 and <= --spacing");
  }
  if (!(curvature_alpha >= 0) || !(curvature_reference_radius_m > 0)) {
    return fail("--curvature-alpha must be >= 0 and --curvature-reference-radius > 0");
  }
  if (mode == SpacingMode::kList && chainages.empty()) return fail("--chainages: empty list");
  if (!(end_margin_m >= 0)) return fail("--end-margin must be >= 0");
  return true;
}

bool ProfileFitOptions::Check(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!(thickness_m > 0)) return fail("--thickness must be > 0");
  if (!(search_radius_m > 0)) return fail("--search-radius must be > 0");
  if (min_points < 8) return fail("--min-points must be >= 8");
  if (!(control_spacing_m > 0)) return fail("--profile-control-spacing must be > 0");
  if (!(smoothing >= 0)) return fail("--profile-smoothing must be >= 0");
  if (!(max_gap_deg > 0 && max_gap_deg < 360)) return fail("--max-gap must be in (0, 360)");
  if (!(unseen_gap_m >= 0)) return fail("--unseen-gap must be >= 0");
  if (!(rmse_threshold_m > 0)) return fail("--rmse-threshold must be > 0");
  if (sectors < 1 || sectors > 360) return fail("--sectors must be in [1, 360]");
  if (curve_samples < 36) return fail("--curve-samples must be >= 36");
  return true;
}

SectionFrame FrameAt(const Centreline& line, double s, double start_chainage_m) {
  SectionFrame f;
  f.s_m = s;
  f.chainage_m = start_chainage_m + s;
  f.origin = line.Point(s);
  f.normal = line.Tangent(s);
  f.curvature = line.Curvature(s);
  Eigen::Vector3d right = f.normal.cross(Eigen::Vector3d::UnitZ());
  if (right.norm() < 1e-6) right = f.normal.unitOrthogonal();  // a vertical shaft
  f.right = right.normalized();
  f.up = f.right.cross(f.normal).normalized();
  return f;
}

std::vector<SectionFrame> PlaceSections(const Centreline& line,
                                        const SectionPlacementOptions& options) {
  std::vector<SectionFrame> out;
  const double len = line.length();
  const double lo = std::min(options.end_margin_m, 0.5 * len);
  const double hi = len - lo;
  switch (options.mode) {
    case SpacingMode::kList:
      for (double c : options.chainages) {
        const double s = c - options.start_chainage_m;
        if (s < lo - 1e-9 || s > hi + 1e-9) continue;  // the caller warns about these
        out.push_back(FrameAt(line, s, options.start_chainage_m));
      }
      break;
    case SpacingMode::kFixed:
      for (double s = lo; s <= hi + 1e-9; s += options.spacing_m) {
        out.push_back(FrameAt(line, s, options.start_chainage_m));
      }
      break;
    case SpacingMode::kAdaptive: {
      double s = lo;
      while (s <= hi + 1e-9) {
        out.push_back(FrameAt(line, s, options.start_chainage_m));
        // The largest curvature over the next base step decides the step (no skipped bends).
        double kappa = 0;
        for (int i = 0; i <= 8; ++i) {
          kappa = std::max(kappa, line.Curvature(std::min(hi, s + options.spacing_m * i / 8)));
        }
        const double k = std::min(1.0, kappa * options.curvature_reference_radius_m);
        s += std::max(options.min_spacing_m, options.spacing_m / (1.0 + options.curvature_alpha * k));
      }
      break;
    }
  }
  return out;
}

ProjectedSlab SlabPoints(const std::vector<Eigen::Vector3d>& points,
                         const geometry::PointIndex& index, const SectionFrame& frame,
                         const ProfileFitOptions& options) {
  std::vector<int> idx;
  index.Radius(frame.origin, options.search_radius_m, &idx);
  // Radius order depends on the tree; sorted by index so the slab's order is the points' own.
  std::sort(idx.begin(), idx.end());
  std::vector<Eigen::Vector3d> slab;
  const double half = 0.5 * options.thickness_m;
  for (int i : idx) {
    const Eigen::Vector3d& p = points[static_cast<std::size_t>(i)];
    if (std::abs((p - frame.origin).dot(frame.normal)) < half) slab.push_back(p);
  }
  return ProjectSlab(frame, slab, options.along_axis);
}

Eigen::Vector2d PolarCentre(const std::vector<Eigen::Vector2d>& points) {
  std::vector<double> hs(points.size()), vs(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    hs[i] = points[i].x();
    vs[i] = points[i].y();
  }
  return {0.5 * (core::Percentile(hs, 0.02) + core::Percentile(hs, 0.98)),
          0.5 * (core::Percentile(vs, 0.02) + core::Percentile(vs, 0.98))};
}

double PolarDeg(const Eigen::Vector2d& q, const Eigen::Vector2d& c) {
  double a = std::atan2(q.y() - c.y(), q.x() - c.x()) * 180.0 / kPi;
  if (a < 0) a += 360.0;
  if (a >= 360.0) a -= 360.0;
  return a;
}

bool OnArc(double deg, double from_deg, double to_deg) {
  return from_deg <= to_deg ? deg >= from_deg && deg <= to_deg : deg >= from_deg || deg <= to_deg;
}

double PolygonArea(const std::vector<Eigen::Vector2d>& poly) {
  double a = 0;
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const auto& p = poly[i];
    const auto& q = poly[(i + 1) % poly.size()];
    a += p.x() * q.y() - q.x() * p.y();
  }
  return 0.5 * std::abs(a);
}

Eigen::Vector2d PolygonCentroid(const std::vector<Eigen::Vector2d>& poly) {
  double a = 0;
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const auto& p = poly[i];
    const auto& q = poly[(i + 1) % poly.size()];
    const double cr = p.x() * q.y() - q.x() * p.y();
    a += cr;
    c += (p + q) * cr;
  }
  return std::abs(a) > 1e-12 ? Eigen::Vector2d(c / (3 * a)) : poly.front();
}

double PolylineLength(const std::vector<Eigen::Vector2d>& poly, bool closed) {
  double l = 0;
  for (std::size_t i = 0; i + 1 < poly.size(); ++i) l += (poly[i + 1] - poly[i]).norm();
  if (closed && poly.size() > 2) l += (poly.front() - poly.back()).norm();
  return l;
}

double RayRadius(const std::vector<Eigen::Vector2d>& poly, bool closed, const Eigen::Vector2d& c,
                 double angle_rad) {
  const Eigen::Vector2d d(std::cos(angle_rad), std::sin(angle_rad));
  double best = kNaN;
  const std::size_t n = poly.size();
  const std::size_t segs = closed ? n : n - 1;
  for (std::size_t i = 0; i < segs; ++i) {
    const Eigen::Vector2d a = poly[i] - c, b = poly[(i + 1) % n] - c;
    const Eigen::Vector2d e = b - a;
    const double den = d.x() * e.y() - d.y() * e.x();
    if (std::abs(den) < 1e-15) continue;
    // c + r d = c + a + f e  ->  r d - f e = a
    const double r = (a.x() * e.y() - a.y() * e.x()) / den;
    const double f = (a.x() * d.y() - a.y() * d.x()) / den;
    if (r > 0 && f >= 0 && f <= 1 && !(r <= best)) best = r;
  }
  return best;
}

double DistanceToPolyline(const std::vector<Eigen::Vector2d>& poly, bool closed,
                          const Eigen::Vector2d& q) {
  double best = std::numeric_limits<double>::infinity();
  const std::size_t n = poly.size();
  const std::size_t segs = closed ? n : n - 1;
  for (std::size_t i = 0; i < segs; ++i) {
    const Eigen::Vector2d a = poly[i], e = poly[(i + 1) % n] - a;
    const double f = std::clamp((q - a).dot(e) / std::max(1e-18, e.squaredNorm()), 0.0, 1.0);
    best = std::min(best, (a + f * e - q).norm());
  }
  return best;
}

namespace {

// Nearest distance of q to the sampled curve around sample `hint` (window of +-w samples), and
// the curve parameter there (fraction of the samples).
double WindowDistance(const std::vector<Eigen::Vector2d>& curve, bool closed, const Eigen::Vector2d& q,
                      int hint, int w, double* param) {
  const int n = static_cast<int>(curve.size());
  double best = std::numeric_limits<double>::infinity();
  double best_param = 0;
  for (int k = hint - w; k <= hint + w; ++k) {
    int i = k, j = k + 1;
    if (closed) {
      i = ((i % n) + n) % n;
      j = ((j % n) + n) % n;
    } else {
      if (i < 0 || j >= n) continue;
    }
    const Eigen::Vector2d a = curve[static_cast<std::size_t>(i)];
    const Eigen::Vector2d e = curve[static_cast<std::size_t>(j)] - a;
    const double f = std::clamp((q - a).dot(e) / std::max(1e-18, e.squaredNorm()), 0.0, 1.0);
    const double d = (a + f * e - q).norm();
    if (d < best) {
      best = d;
      best_param = i + f;
    }
  }
  if (param) *param = best_param;
  return best;
}

// Arc length along a sampled curve at a foot parameter (in samples, as WindowDistance gives it).
// On a closed curve the last segment runs from sample m - 1 back to sample 0, so a foot at its
// very end has param == m: it is taken as the end of segment m - 1 (arc[m], the closure).
class CurveArcLength {
 public:
  CurveArcLength(const std::vector<Eigen::Vector2d>& curve, bool closed)
      : m_(static_cast<int>(curve.size())), closed_(closed), arc_(curve.size() + 1, 0.0) {
    for (int i = 0; i < m_; ++i) {
      const int j = closed ? (i + 1) % m_ : std::min(i + 1, m_ - 1);
      arc_[static_cast<std::size_t>(i) + 1] =
          arc_[static_cast<std::size_t>(i)] + (curve[static_cast<std::size_t>(j)] - curve[static_cast<std::size_t>(i)]).norm();
    }
    total_ = closed ? arc_[static_cast<std::size_t>(m_)] : arc_[static_cast<std::size_t>(m_) - 1];
  }
  double total() const { return total_; }
  // The segment a parameter lies on and the fraction along it.
  void Split(double param, int* i0, double* f) const {
    *i0 = std::clamp(static_cast<int>(std::floor(param)), 0, closed_ ? m_ - 1 : m_ - 2);
    *f = std::clamp(param - *i0, 0.0, 1.0);
  }
  // The curve point at a parameter (`curve` the samples this was built on).
  Eigen::Vector2d Point(const std::vector<Eigen::Vector2d>& curve, double param) const {
    int i0 = 0;
    double f = 0;
    Split(param, &i0, &f);
    const Eigen::Vector2d a = curve[static_cast<std::size_t>(i0)];
    return a + f * (curve[static_cast<std::size_t>((i0 + 1) % m_)] - a);
  }
  double At(double param) const {
    int i0 = 0;
    double f = 0;
    Split(param, &i0, &f);
    const auto k = static_cast<std::size_t>(i0);
    return arc_[k] + f * (arc_[k + 1] - arc_[k]);
  }

 private:
  int m_;
  bool closed_;
  std::vector<double> arc_;
  double total_ = 0.0;
};

// The arcs of the curve longer than `min_gap_m` between consecutive feet of the points (`feet`:
// curve parameters in samples, as WindowDistance gives them). The feet are taken in their order
// along the curve rather than by the points' polar angles: the two agree on the wall, but a
// point off the wall can have its foot away from its angle, which would give negative spacings.
// On an open curve the stretch between its ends (the profile's gap) is left out.
void FindUnseenArcs(Profile* prof, const std::vector<double>& feet, double min_gap_m) {
  const std::vector<Eigen::Vector2d>& curve = prof->curve;
  const bool closed = prof->closed;
  const CurveArcLength arc(curve, closed);
  const double total = arc.total();
  if (!(min_gap_m > 0) || feet.empty() || !(total > 0)) return;
  auto angle = [&](double param) {  // of the curve point at a parameter, about the centre
    return PolarDeg(arc.Point(curve, param), prof->centre);
  };
  std::vector<std::pair<double, double>> along;  // (arc length, parameter)
  along.reserve(feet.size());
  for (double p : feet) along.emplace_back(arc.At(p), p);
  std::sort(along.begin(), along.end());
  const std::size_t n = along.size();
  double unseen = 0;
  for (std::size_t k = 0; k < (closed ? n : n - 1); ++k) {
    const auto& a = along[k];
    const auto& b = along[(k + 1) % n];
    const double d = k + 1 < n ? b.first - a.first : b.first + total - a.first;
    if (d <= min_gap_m) continue;
    prof->unseen.push_back({angle(a.second), angle(b.second), d});
    unseen += d;
  }
  prof->unseen_share = unseen / total;
}

// The range noise from the differences of neighbouring points' signed distances to the curve,
// in the order of their feet (Rice's estimator): the curve's own error, smooth along it, cancels
// in the differences, where the residuals' RMS leaves out the noise the spline took up.
double DifferenceNoise(const Profile& prof, const std::vector<Eigen::Vector2d>& points, const std::vector<double>& feet) {
  const CurveArcLength arc(prof.curve, prof.closed);
  std::vector<std::pair<double, double>> along;  // (arc length of the foot, signed distance)
  along.reserve(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector2d off = points[i] - arc.Point(prof.curve, feet[i]);
    along.emplace_back(arc.At(feet[i]), off.dot(points[i] - prof.centre) >= 0 ? off.norm() : -off.norm());
  }
  std::sort(along.begin(), along.end());
  double sum2 = 0;
  for (std::size_t i = 1; i < along.size(); ++i) sum2 += std::pow(along[i].second - along[i - 1].second, 2);
  return along.size() > 1 ? std::sqrt(sum2 / (2.0 * static_cast<double>(along.size() - 1))) : kNaN;
}

}  // namespace

Profile FitProfile(const SectionFrame& frame, const std::vector<Eigen::Vector2d>& points,
                   const ProfileFitOptions& options, bool keep_points,
                   const std::vector<double>& along_m) {
  const int n = static_cast<int>(points.size());
  if (n < options.min_points) {
    throw Error("only " + std::to_string(n) + " points in the slab (need " +
                std::to_string(options.min_points) + ")");
  }
  if (!along_m.empty() && along_m.size() != points.size()) {
    throw Error("FitProfile: " + std::to_string(along_m.size()) + " distances for " +
                std::to_string(n) + " points");
  }
  std::vector<double> weights;
  if (options.along_weight == AlongWeight::kTriangle && !along_m.empty()) {
    const double half = 0.5 * options.thickness_m;
    for (double s : along_m) weights.push_back(std::max(0.0, 1.0 - std::abs(s) / half));
  }
  Profile prof;
  prof.frame = frame;
  prof.point_count = n;
  prof.centre = PolarCentre(points);
  // Polar sort and the widest angular gap.
  std::vector<double> ang(points.size());
  for (int i = 0; i < n; ++i) ang[static_cast<std::size_t>(i)] = PolarDeg(points[static_cast<std::size_t>(i)], prof.centre);
  std::vector<int> order(points.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return ang[static_cast<std::size_t>(a)] < ang[static_cast<std::size_t>(b)]; });
  double gap = ang[static_cast<std::size_t>(order.front())] + 360.0 - ang[static_cast<std::size_t>(order.back())];
  double gap_from = ang[static_cast<std::size_t>(order.back())];
  for (int k = 0; k + 1 < n; ++k) {
    const double g = ang[static_cast<std::size_t>(order[static_cast<std::size_t>(k + 1)])] - ang[static_cast<std::size_t>(order[static_cast<std::size_t>(k)])];
    if (g > gap) {
      gap = g;
      gap_from = ang[static_cast<std::size_t>(order[static_cast<std::size_t>(k)])];
    }
  }
  prof.closed = gap <= options.max_gap_deg;
  const double start = prof.closed ? 0.0 : std::fmod(gap_from + gap, 360.0);
  const double span = prof.closed ? 360.0 : 360.0 - gap;
  if (!prof.closed) {
    prof.gap_from_deg = gap_from;
    prof.gap_to_deg = start;
  }
  // Pass 1: parameter = polar angle.
  std::vector<double> t(points.size());
  Eigen::MatrixXd values(n, 2);
  for (int i = 0; i < n; ++i) {
    double a = ang[static_cast<std::size_t>(i)] - start;
    if (a < 0) a += 360.0;
    t[static_cast<std::size_t>(i)] = std::min(1.0, a / span);
    values.row(i) = points[static_cast<std::size_t>(i)].transpose();
  }
  std::vector<double> radii(points.size());
  for (int i = 0; i < n; ++i) radii[static_cast<std::size_t>(i)] = (points[static_cast<std::size_t>(i)] - prof.centre).norm();
  const double perimeter_guess = core::Percentile(radii, 0.5) * span * kPi / 180.0;
  const int k = std::clamp(static_cast<int>(std::ceil(perimeter_guess / options.control_spacing_m)), 8, 600) +
                (prof.closed ? 0 : 3);
  // The penalty balances the data's total weight (the point count when unweighted).
  const double lambda =
      options.smoothing *
      (weights.empty() ? n : std::accumulate(weights.begin(), weights.end(), 0.0));
  CubicBSpline spline = CubicBSpline::Fit(t, values, k, lambda, prof.closed, weights);
  const int m = options.curve_samples;
  const int window = std::max(4, m / 24);
  auto sample = [&](const CubicBSpline& s) {
    const Eigen::MatrixXd smp = s.Sample(m);
    std::vector<Eigen::Vector2d> c(static_cast<std::size_t>(m));
    for (int i = 0; i < m; ++i) c[static_cast<std::size_t>(i)] = smp.row(i).transpose();
    return c;
  };
  std::vector<Eigen::Vector2d> curve = sample(spline);
  // Pass 2: parameter = arc-length fraction of the point's foot on the pass-1 curve, so the
  // control points are spread evenly along the boundary (corners far from the centre).
  {
    const CurveArcLength arc(curve, prof.closed);
    const double total = arc.total();
    const double per = prof.closed ? m : m - 1;
    for (int i = 0; i < n; ++i) {
      double param = 0;
      const int hint = static_cast<int>(std::lround(t[static_cast<std::size_t>(i)] * per));
      WindowDistance(curve, prof.closed, points[static_cast<std::size_t>(i)], hint, window, &param);
      t[static_cast<std::size_t>(i)] = std::clamp(arc.At(param) / total, 0.0, 1.0);
    }
    const int k2 = std::clamp(static_cast<int>(std::ceil(total / options.control_spacing_m)), 8, 600) +
                   (prof.closed ? 0 : 3);
    spline = CubicBSpline::Fit(t, values, k2, lambda, prof.closed, weights);
    curve = sample(spline);
    prof.knot_spacing_samples = per / (prof.closed ? k2 : k2 - 3);
  }
  prof.curve = curve;
  // Accuracy in the section plane (§3.6.2).
  prof.sector_rmse_m.assign(static_cast<std::size_t>(options.sectors), 0.0);
  prof.sector_count.assign(static_cast<std::size_t>(options.sectors), 0);
  double sum_raw = 0, sum_filtered = 0, sum_weighted = 0, total_weight = 0;
  int filtered = 0;
  const double per = prof.closed ? m : m - 1;
  std::vector<double> feet(points.size());
  prof.foot_weight.assign(static_cast<std::size_t>(m), 0.0);
  prof.foot_weight2.assign(static_cast<std::size_t>(m), 0.0);
  for (int i = 0; i < n; ++i) {
    const auto& q = points[static_cast<std::size_t>(i)];
    const int hint = static_cast<int>(std::lround(t[static_cast<std::size_t>(i)] * per));
    const double d = WindowDistance(curve, prof.closed, q, hint, window, &feet[static_cast<std::size_t>(i)]);
    const double w = weights.empty() ? 1.0 : weights[static_cast<std::size_t>(i)];
    const auto foot = static_cast<std::size_t>(std::lround(feet[static_cast<std::size_t>(i)]) % m);
    prof.foot_weight[foot] += w;
    prof.foot_weight2[foot] += w * w;
    sum_weighted += w * d * d;
    total_weight += w;
    sum_raw += d * d;
    if (d <= options.rmse_threshold_m) {
      sum_filtered += d * d;
      ++filtered;
    }
    const int sector = std::min(options.sectors - 1,
                                static_cast<int>(ang[static_cast<std::size_t>(i)] / (360.0 / options.sectors)));
    prof.sector_rmse_m[static_cast<std::size_t>(sector)] += d * d;
    prof.sector_count[static_cast<std::size_t>(sector)] += 1;
  }
  prof.rmse_raw_m = std::sqrt(sum_raw / n);
  prof.noise_sigma_m = total_weight > 0 ? std::sqrt(sum_weighted / total_weight) : kNaN;
  prof.noise_sigma_m = std::max(prof.noise_sigma_m, DifferenceNoise(prof, points, feet));
  prof.rmse_filtered_m = filtered > 0 ? std::sqrt(sum_filtered / filtered) : kNaN;
  prof.outlier_share = 1.0 - static_cast<double>(filtered) / n;
  for (int s = 0; s < options.sectors; ++s) {
    auto& r = prof.sector_rmse_m[static_cast<std::size_t>(s)];
    const int c = prof.sector_count[static_cast<std::size_t>(s)];
    r = c > 0 ? std::sqrt(r / c) : kNaN;
  }
  // Measures of the curve.
  // Width and height from the curve averaged over +-4 samples: the extremes of the raw curve pick
  // up the noise of a few points (measured 2-3 mm per side at 1 cm noise).
  std::vector<Eigen::Vector2d> smooth(curve.size());
  const int cn = static_cast<int>(curve.size());
  for (int i = 0; i < cn; ++i) {
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    int c = 0;
    for (int off = -4; off <= 4; ++off) {
      int j = i + off;
      if (prof.closed) j = ((j % cn) + cn) % cn;
      else if (j < 0 || j >= cn) continue;
      sum += curve[static_cast<std::size_t>(j)];
      ++c;
    }
    smooth[static_cast<std::size_t>(i)] = sum / c;
  }
  double hmin = 1e300, hmax = -1e300, vmin = 1e300, vmax = -1e300;
  for (const auto& p : smooth) {
    hmin = std::min(hmin, p.x());
    hmax = std::max(hmax, p.x());
    vmin = std::min(vmin, p.y());
    vmax = std::max(vmax, p.y());
  }
  prof.width_m = hmax - hmin;
  prof.height_m = vmax - vmin;
  prof.area_m2 = PolygonArea(curve);
  prof.perimeter_m = PolylineLength(curve, prof.closed);
  if (!prof.closed) prof.gap_chord_m = (curve.front() - curve.back()).norm();
  FindUnseenArcs(&prof, feet, options.unseen_gap_m);
  if (keep_points) prof.points = points;
  return prof;
}

}  // namespace tk::tunnel
