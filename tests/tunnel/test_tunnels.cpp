#include "test_tunnels.hpp"

#include <cmath>

#include "tk/core/random.hpp"

namespace tk::tunnel::testing {

namespace {
constexpr double kPi = 3.14159265358979323846;
}

double Alignment::length() const {
  return straight_m + arc_radius_m * arc_angle_deg * kPi / 180 + straight2_m;
}

Eigen::Vector3d Alignment::Point(double s) const {
  if (s <= straight_m) return {s, 0, 0};
  const double phi = arc_angle_deg * kPi / 180;
  const double arc = arc_radius_m * phi;
  const double u = std::min(s - straight_m, arc);
  const double a = u / arc_radius_m;
  Eigen::Vector3d p(straight_m + arc_radius_m * std::sin(a), arc_radius_m * (1 - std::cos(a)), 0);
  if (s > straight_m + arc) {
    const double w = s - straight_m - arc;
    p += w * Eigen::Vector3d(std::cos(phi), std::sin(phi), 0);
  }
  return p;
}

Eigen::Vector3d Alignment::Tangent(double s) const {
  if (s <= straight_m) return Eigen::Vector3d::UnitX();
  const double a = std::min(s - straight_m, arc_radius_m * arc_angle_deg * kPi / 180) / arc_radius_m;
  return {std::cos(a), std::sin(a), 0};
}

std::vector<Eigen::Vector2d> Densify(const std::vector<Eigen::Vector2d>& polygon, double step) {
  std::vector<Eigen::Vector2d> out;
  for (std::size_t i = 0; i < polygon.size(); ++i) {
    const auto& a = polygon[i];
    const auto& b = polygon[(i + 1) % polygon.size()];
    const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / step)));
    for (int k = 0; k < n; ++k) out.push_back(a + (b - a) * (static_cast<double>(k) / n));
  }
  return out;
}

io::PointCloud SweepTunnel(const Alignment& alignment, const std::vector<Eigen::Vector2d>& profile,
                           const SweepOptions& options) {
  core::Rng rng(options.seed);
  const auto ring = Densify(profile, options.around_step_m);
  io::PointCloud cloud;
  cloud.origin = options.offset;
  cloud.coordinate_type = io::ScalarType::kFloat64;
  const double len = alignment.length();
  for (double s = 0; s <= len; s += options.along_step_m) {
    for (std::size_t i = 0; i < ring.size(); ++i) {
      const double ss = std::min(len, s + rng.Uniform(0, options.along_step_m));
      const Eigen::Vector3d c = alignment.Point(ss), t = alignment.Tangent(ss);
      const Eigen::Vector3d right = t.cross(Eigen::Vector3d::UnitZ()).normalized();
      const Eigen::Vector3d up = right.cross(t);
      const auto& a = ring[i];
      const auto& b = ring[(i + 1) % ring.size()];
      const Eigen::Vector2d q = a + rng.Uniform() * (b - a);
      if (q.y() < options.drop_below_v) continue;
      Eigen::Vector2d n = b - a;
      n = Eigen::Vector2d(n.y(), -n.x()).normalized();
      const Eigen::Vector2d qn = q + rng.Normal(0, options.noise_m) * n;
      cloud.positions.push_back(c + qn.x() * right + qn.y() * up);
    }
  }
  return cloud;
}

std::vector<Eigen::Vector2d> CircleProfile(double r, const std::function<double(double)>& bump,
                                           int n) {
  std::vector<Eigen::Vector2d> out;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * kPi * i / n;
    const double rr = r + (bump ? bump(a) : 0.0);
    out.push_back(rr * Eigen::Vector2d(std::cos(a), std::sin(a)));
  }
  return out;
}

}  // namespace tk::tunnel::testing
