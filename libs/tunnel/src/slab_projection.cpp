#include "tk/tunnel/slab_projection.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

#include "tk/core/error.hpp"
#include "tk/core/statistics.hpp"

namespace tk::tunnel {

namespace {

constexpr double kPi = 3.14159265358979323846;
// Sectors hold about this many points (at least 8 sectors, at most one per 3 deg): enough for
// three parameters against 1-2 cm of range noise.
constexpr int kPointsPerSector = 80;
constexpr int kMinSectors = 8, kMaxSectors = 120;
// Points of a sector farther than this from its median radius are not wall (rails, ducts,
// cables inside it; pockets beyond it) and do not take part in its fit.
constexpr double kWallBand_m = 0.15;
// Each side of the plane needs this many points for its own slope; with fewer on one side the
// sector gets one slope, with fewer than this in all it is left as it is.
constexpr int kMinPerSide = 10;
// Slopes are clamped to this (a wall turning by 45 deg within the slab is not a wall).
constexpr double kMaxSlope = 1.0;
// A slope is used only where it stands out of its own noise by this many standard errors: on a
// wall that does not change along the axis the fitted slopes are noise, and undoing them would
// add that noise (a few millimetres per sector on a 1 cm range noise) to the profile.
constexpr double kSignificance = 4.0;
// The kink of the wall at the plane (half the change of slope across it, the part of the slopes
// that moves the slab's mean off the wall at the station) is pooled over the sectors within this
// angle on each side (inverse-variance weights) before its significance test: a lookout step
// spans the whole wall, so its kink is the same over neighbouring sectors, while one sector's 80
// points leave the lookout's kink (0.125) only about 3-4 standard errors out of 1 cm of noise
// and the roughness across the sector. The common slope (no bias on a slab symmetric about the
// plane) stays per sector. Measured on the own-design break of the synth tunnel (8 noise draws,
// docs/profiles.md): 6.6 % RMS error unpooled, 4.4 / 4.2 / 4.0 % pooled over 15 / 30 / 60 deg.
constexpr double kKinkPool_rad = 30.0 * kPi / 180.0;

struct Slopes {
  double below = 0, above = 0;  // dr/ds for s < 0 and s > 0
};

// One sector's common slope b and kink k (r = ... + b s + k |s|, so dr/ds = b - k below the
// plane and b + k above) with their standard errors (infinite: not estimated).
struct SlopeFit {
  double slope = 0, kink = 0;
  double se_slope = std::numeric_limits<double>::infinity(),
         se_kink = std::numeric_limits<double>::infinity();
};

// Least squares r = a0 + a1 t + a2 t^2 + b s + k |s| over the wall points of a sector (t: the
// angle from the sector's middle, so the wall's shape across the sector does not leak into the
// slopes), or with the slope b s alone when one side has too few points.
SlopeFit FitSector(const std::vector<double>& r, const std::vector<double>& t,
                   const std::vector<double>& s) {
  if (r.size() < static_cast<std::size_t>(2 * kMinPerSide)) return {};
  const double med = core::Percentile(r, 0.5);
  using Vec5 = Eigen::Matrix<double, 5, 1>;
  using Mat5 = Eigen::Matrix<double, 5, 5>;
  Mat5 A = Mat5::Zero();
  Vec5 y = Vec5::Zero();
  double rr = 0;
  int used = 0, below = 0, above = 0;
  for (std::size_t i = 0; i < r.size(); ++i) {
    if (std::abs(r[i] - med) > kWallBand_m) continue;
    Vec5 x;
    x << 1.0, t[i], t[i] * t[i], std::min(s[i], 0.0), std::max(s[i], 0.0);
    A += x * x.transpose();
    y += x * r[i];
    rr += r[i] * r[i];
    ++used;
    below += s[i] < 0;
    above += s[i] > 0;
  }
  // Least squares on the normal equations A c = y with the residual sum rr - c.y; `J` maps the
  // parameters solved for onto the five columns. Returns the slope entries and their standard
  // errors, or false when the system is singular.
  auto solve = [&](const Eigen::MatrixXd& J, Eigen::VectorXd* c, Eigen::VectorXd* se) {
    const Eigen::MatrixXd B = J.transpose() * A * J;
    const Eigen::VectorXd z = J.transpose() * y;
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(B);
    if (ldlt.info() != Eigen::Success) return false;
    *c = ldlt.solve(z);
    const auto dof = used - static_cast<int>(J.cols());
    if (!c->allFinite() || dof <= 0) return false;
    const double sigma2 = std::max(0.0, rr - c->dot(z)) / dof;
    const Eigen::MatrixXd cov = ldlt.solve(Eigen::MatrixXd::Identity(J.cols(), J.cols())) * sigma2;
    *se = cov.diagonal().cwiseMax(0.0).cwiseSqrt();
    return se->allFinite();
  };
  // s = min(s, 0) + max(s, 0), |s| = max(s, 0) - min(s, 0).
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(5, 5);
  J.topLeftCorner(3, 3).setIdentity();
  J(3, 3) = J(4, 3) = 1.0;
  J(3, 4) = -1.0;
  J(4, 4) = 1.0;
  SlopeFit out;
  Eigen::VectorXd c, se;
  if (below >= kMinPerSide && above >= kMinPerSide) {
    if (!solve(J, &c, &se)) return {};
    out = {c(3), c(4), se(3), se(4)};
  } else if (below + above >= 2 * kMinPerSide) {
    if (!solve(J.leftCols(4), &c, &se)) return {};
    out.slope = c(3);
    out.se_slope = se(3);
  }
  return out;
}

// Each sector's slopes: its own common slope and the kink pooled over the sectors within
// kKinkPool_rad (around the circle), each kept only where it stands kSignificance standard errors
// out of its noise.
std::vector<Slopes> SectorSlopes(const std::vector<SlopeFit>& fits) {
  const int n = static_cast<int>(fits.size());
  const int reach = std::min(static_cast<int>(kKinkPool_rad / (2 * kPi / n)), (n - 1) / 2);
  auto significant = [](double b, double se) { return std::abs(b) > kSignificance * se ? b : 0.0; };
  std::vector<Slopes> out(fits.size());
  for (int k = 0; k < n; ++k) {
    double sw = 0, swk = 0;
    for (int j = k - reach; j <= k + reach; ++j) {
      const SlopeFit& f = fits[static_cast<std::size_t>((j % n + n) % n)];
      if (!(f.se_kink > 0) || !std::isfinite(f.se_kink)) continue;
      sw += 1 / (f.se_kink * f.se_kink);
      swk += f.kink / (f.se_kink * f.se_kink);
    }
    const SlopeFit& f = fits[static_cast<std::size_t>(k)];
    const double slope =
        f.se_slope > 0 && std::isfinite(f.se_slope) ? significant(f.slope, f.se_slope) : 0.0;
    const double kink = sw > 0 ? significant(swk / sw, 1 / std::sqrt(sw)) : 0.0;
    out[static_cast<std::size_t>(k)] = {std::clamp(slope - kink, -kMaxSlope, kMaxSlope),
                                        std::clamp(slope + kink, -kMaxSlope, kMaxSlope)};
  }
  return out;
}

}  // namespace

const char* AlongAxisName(AlongAxis a) { return a == AlongAxis::kHinge ? "hinge" : "none"; }

AlongAxis AlongAxisFromName(const std::string& name) {
  if (name == "hinge") return AlongAxis::kHinge;
  if (name == "none") return AlongAxis::kNone;
  throw UsageError("--along-axis must be hinge or none, not '" + name + "'");
}

const char* AlongWeightName(AlongWeight w) {
  return w == AlongWeight::kTriangle ? "triangle" : "uniform";
}

AlongWeight AlongWeightFromName(const std::string& name) {
  if (name == "triangle") return AlongWeight::kTriangle;
  if (name == "uniform") return AlongWeight::kUniform;
  throw UsageError("--along-weight must be triangle or uniform, not '" + name + "'");
}

ProjectedSlab ProjectSlab(const SectionFrame& frame, const std::vector<Eigen::Vector3d>& points,
                          AlongAxis mode) {
  const std::size_t n = points.size();
  std::vector<Eigen::Vector2d> out(n);
  std::vector<double> along(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d d = points[i] - frame.origin;
    out[i] = {d.dot(frame.right), d.dot(frame.up)};
    along[i] = d.dot(frame.normal);
  }
  if (mode == AlongAxis::kHinge && n >= static_cast<std::size_t>(2 * kMinPerSide)) {
    // Radii and angles about the profile fit's polar centre.
    const Eigen::Vector2d c = PolarCentre(out);
    const int sectors = std::clamp(static_cast<int>(n) / kPointsPerSector, kMinSectors, kMaxSectors);
    const double width = 2 * kPi / sectors;
    std::vector<double> angle(n), radius(n);
    std::vector<std::vector<double>> r(static_cast<std::size_t>(sectors)), t(static_cast<std::size_t>(sectors)),
        s(static_cast<std::size_t>(sectors));
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector2d q = out[i] - c;
      radius[i] = q.norm();
      double a = std::atan2(q.y(), q.x());
      if (a < 0) a += 2 * kPi;
      angle[i] = a;
      const int k = std::min(sectors - 1, static_cast<int>(a / width));
      r[static_cast<std::size_t>(k)].push_back(radius[i]);
      t[static_cast<std::size_t>(k)].push_back(a - (k + 0.5) * width);
      s[static_cast<std::size_t>(k)].push_back(along[i]);
    }
    std::vector<SlopeFit> fits(static_cast<std::size_t>(sectors));
    for (int k = 0; k < sectors; ++k) {
      const auto u = static_cast<std::size_t>(k);
      fits[u] = FitSector(r[u], t[u], s[u]);
    }
    const std::vector<Slopes> slopes = SectorSlopes(fits);
    for (std::size_t i = 0; i < n; ++i) {
      if (radius[i] <= 0) continue;
      // Slopes interpolated between the two nearest sector centres (around the circle).
      const double at = angle[i] / width - 0.5;
      const int k0 = static_cast<int>(std::floor(at));
      const double w = at - k0;
      const auto& a = slopes[static_cast<std::size_t>((k0 % sectors + sectors) % sectors)];
      const auto& b = slopes[static_cast<std::size_t>(((k0 + 1) % sectors + sectors) % sectors)];
      const double slope = along[i] < 0 ? (1 - w) * a.below + w * b.below : (1 - w) * a.above + w * b.above;
      const double moved = std::max(0.0, radius[i] - slope * along[i]);
      out[i] = c + (out[i] - c) * (moved / radius[i]);
    }
  }
  std::vector<std::size_t> order(n);
  for (std::size_t i = 0; i < n; ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return out[a].x() < out[b].x() ||
           (out[a].x() == out[b].x() &&
            (out[a].y() < out[b].y() || (out[a].y() == out[b].y() && along[a] < along[b])));
  });
  ProjectedSlab slab;
  slab.points.reserve(n);
  slab.along_m.reserve(n);
  for (std::size_t i : order) {
    slab.points.push_back(out[i]);
    slab.along_m.push_back(along[i]);
  }
  return slab;
}

}  // namespace tk::tunnel
