#include "face_model.hpp"

#include <cmath>

#include "noise.hpp"

namespace tk::synth::detail {
namespace {

constexpr std::uint64_t kRoughnessStream = 0x524f554748ULL;  // "ROUGH"
constexpr std::uint64_t kPulloutStream = 0x50554c4cULL;      // "PULL"
constexpr int kMaxMarchSteps = 256;

}  // namespace

FaceModel::FaceModel(const FaceScene& scene) : scene_(scene) {
  num_sets_ = static_cast<int>(scene.sets.size());
  for (int k = 0; k < num_sets_; ++k) {
    normal_[k] = scene.sets[k].normal;
    offset_[k] = scene.sets[k].offset_m;
    spacing_[k] = scene.sets[k].spec.spacing_m;
    rate_[k] = normal_[k].dot(scene.frame.t);
  }
  const FaceSceneOptions& o = scene.options;
  // Roughness octaves: the longest wavelength, halving down to four mesh steps (so the mesh
  // represents the surface it is the truth of), amplitude halving with the wavelength.
  double wavelength = o.roughness_wavelength_m;
  double amplitude = o.roughness_m;
  while (wavelength >= 4.0 * o.mesh_step_m && octave_wavelength_.size() < 12) {
    octave_wavelength_.push_back(wavelength);
    octave_amplitude_.push_back(amplitude);
    wavelength *= 0.5;
    amplitude *= 0.5;
  }
  for (const ControlPoint& cp : scene.control_points) {
    MarkerDisc disc;
    disc.a = cp.center.dot(scene.frame.r);
    disc.h = cp.center.dot(scene.frame.u);
    disc.depth = cp.center.dot(scene.frame.t);
    disc.inner = 1.3 * cp.radius_m;
    disc.outer = 2.2 * cp.radius_m;
    markers_.push_back(disc);
  }
}

double FaceModel::FractureUnmarked(double a, double h) const {
  double s = 0.0;
  for (const Zone& z : scene_.zones) {
    const double d2 = (a - z.a_m) * (a - z.a_m) + (h - z.h_m) * (h - z.h_m);
    s -= z.amplitude_m * std::exp(-0.5 * d2 / (z.radius_m * z.radius_m));
  }
  const std::uint64_t seed = noise::Hash(scene_.options.seed, kRoughnessStream);
  for (std::size_t i = 0; i < octave_wavelength_.size(); ++i) {
    const double f = 1.0 / octave_wavelength_[i];
    s += octave_amplitude_[i] * 2.0 *
         noise::Gradient2(noise::Hash(seed, static_cast<std::int64_t>(i)), a * f + 0.37 * i,
                          h * f - 0.71 * i);
  }
  return s;
}

double FaceModel::Fracture(double a, double h) const {
  const double s = FractureUnmarked(a, h);
  for (const MarkerDisc& m : markers_) {
    const double rho = std::hypot(a - m.a, h - m.h);
    if (rho >= m.outer) continue;
    // Flat disc under the marker, blended smoothly into the rough surface around it.
    const double w = 1.0 - noise::SmoothStep(m.inner, m.outer, rho);
    return s + w * (m.depth - s);
  }
  return s;
}

std::array<std::int64_t, kMaxSets> FaceModel::Cell(const Eigen::Vector3d& p) const {
  std::array<std::int64_t, kMaxSets> cell{};
  for (int k = 0; k < num_sets_; ++k) {
    cell[k] = static_cast<std::int64_t>(std::floor(PlaneCoordinate(k, p)));
  }
  return cell;
}

double FaceModel::PlaneCoordinate(int k, const Eigen::Vector3d& p) const {
  return (normal_[k].dot(p) - offset_[k]) / spacing_[k];
}

std::uint64_t FaceModel::CellHash(const std::array<std::int64_t, kMaxSets>& cell) const {
  std::uint64_t h = noise::Hash(scene_.options.seed, kPulloutStream);
  for (int k = 0; k < num_sets_; ++k) h = noise::Hash(h, cell[k]);
  return h;
}

bool FaceModel::Removed(const std::array<std::int64_t, kMaxSets>& cell) const {
  return noise::Unit(CellHash(cell)) < scene_.options.pullout_probability;
}

SurfaceSample FaceModel::Surface(double a, double h) const {
  SurfaceSample out;
  const double s0 = Fracture(a, h);
  const Eigen::Vector3d p0 = scene_.frame.World(a, s0, h);
  out.s = s0;
  out.cell = Cell(p0);
  if (!Removed(out.cell)) return out;
  for (const MarkerDisc& m : markers_) {
    if (std::hypot(a - m.a, h - m.h) < m.outer) return out;  // markers sit on intact rock
  }
  const double s_max = s0 + scene_.options.pullout_depth_m;
  std::array<double, kMaxSets> coord{};
  for (int k = 0; k < num_sets_; ++k) coord[k] = PlaneCoordinate(k, p0);
  double s = s0;
  for (int step = 0; step < kMaxMarchSteps; ++step) {
    // The next plane the ray crosses.
    int best = -1;
    double best_ds = 0.0;
    std::int64_t best_plane = 0;
    for (int k = 0; k < num_sets_; ++k) {
      const double rate = rate_[k] / spacing_[k];  // plane coordinate per metre along t
      if (std::abs(rate) < 1e-9) continue;
      const std::int64_t plane = rate > 0 ? out.cell[k] + 1 : out.cell[k];
      const double ds = (static_cast<double>(plane) - coord[k]) / rate;
      if (ds < 0.0) continue;
      if (best < 0 || ds < best_ds) {
        best = k;
        best_ds = ds;
        best_plane = plane;
      }
    }
    if (best < 0 || s0 + best_ds >= s_max) break;
    s = s0 + best_ds;
    out.cell[best] = rate_[best] > 0 ? best_plane : best_plane - 1;
    if (!Removed(out.cell)) {
      out.s = s;
      out.kind = SurfaceKind::kJoint;
      out.set = best;
      out.plane = best_plane;
      return out;
    }
  }
  out.s = s_max;
  out.kind = SurfaceKind::kBottom;
  out.cell = Cell(scene_.frame.World(a, s_max, h));
  return out;
}

}  // namespace tk::synth::detail
