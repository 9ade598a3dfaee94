#include "face_model.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "noise.hpp"

namespace tk::synth::detail {
namespace {

constexpr std::uint64_t kRoughnessStream = 0x524f554748ULL;  // "ROUGH"
constexpr std::uint64_t kPulloutStream = 0x50554c4cULL;      // "PULL"
constexpr int kMaxMarchSteps = 256;
constexpr double kCurvatureStepM = 1e-3;  // central differences of the C2 fracture surface

}  // namespace

FaceModel::FaceModel(const FaceScene& scene) : scene_(scene) {
  num_sets_ = static_cast<int>(scene.sets.size());
  for (int k = 0; k < num_sets_; ++k) {
    normal_[k] = scene.sets[k].normal;
    offset_[k] = scene.sets[k].offset_m;
    spacing_[k] = scene.sets[k].spec.spacing_m;
    rate_[k] = normal_[k].dot(scene.frame.t);
    nr_[k] = normal_[k].dot(scene.frame.r);
    nu_[k] = normal_[k].dot(scene.frame.u);
    m_[k] = std::hypot(nr_[k], nu_[k]);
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
    disc.inner = FaceSceneOptions::kFlatDiscRadius * cp.radius_m;
    disc.outer = 2.2 * cp.radius_m;
    markers_.push_back(disc);
  }
}

double FaceModel::FractureOnBase(double a, double h, double base) const {
  if (scene_.short_traces.traces.empty()) return base;
  return base + GrooveDepth(a, h, base);
}

void FaceModel::TraceCoordinates(const ShortTrace& trace, double a, double h, double base,
                                 double* across, double* tau) const {
  const int k = trace.set_index;
  const double m = m_[k];
  *across = (nr_[k] * a + nu_[k] * h + rate_[k] * base - trace.c_m) / m;
  *tau = (-nu_[k] * a + nr_[k] * h) / m;
}

double FaceModel::GrooveDepth(double a, double h, double base) const {
  const std::vector<int>* near = scene_.short_traces.Near(a, h);
  if (near == nullptr) return 0.0;
  const double w = scene_.options.trace_width_m;
  const double reach2 = 9.0 * w * w;
  double depth = 0.0;
  for (int index : *near) {
    const ShortTrace& trace = scene_.short_traces.traces[index];
    double across = 0, tau = 0;
    TraceCoordinates(trace, a, h, base, &across, &tau);
    const double along = std::max({0.0, trace.tau0_m - tau, tau - trace.tau1_m});
    const double d2 = across * across + along * along;
    if (d2 >= reach2) continue;
    depth = std::max(depth, std::exp(-0.5 * d2 / (w * w)));
  }
  return depth * scene_.options.trace_depth_m;
}

double FaceModel::FractureBase(double a, double h) const {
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
  return Marked(a, h, FractureOnBase(a, h, FractureBase(a, h)));
}

double FaceModel::Marked(double a, double h, double s) const {
  for (const MarkerDisc& m : markers_) {
    const double rho = std::hypot(a - m.a, h - m.h);
    if (rho >= m.outer) continue;
    // Flat disc under the marker, blended smoothly into the rough surface around it.
    const double w = 1.0 - noise::SmoothStep(m.inner, m.outer, rho);
    return s + w * (m.depth - s);
  }
  return s;
}

double FaceModel::Bottom(double a, double h) const {
  const double base = FractureBase(a, h);
  return std::max(base + scene_.options.pullout_depth_m, Marked(a, h, FractureOnBase(a, h, base)));
}

namespace {
// Mean curvature of the depth map s = depth(a, h) by central differences.
template <typename Depth>
double MeanCurvatureOfDepthAt(const Depth& depth, double a, double h) {
  const double e = kCurvatureStepM;
  const double f0 = depth(a, h);
  const double fa1 = depth(a + e, h), fa0 = depth(a - e, h);
  const double fh1 = depth(a, h + e), fh0 = depth(a, h - e);
  const double fpp = depth(a + e, h + e), fpm = depth(a + e, h - e);
  const double fmp = depth(a - e, h + e), fmm = depth(a - e, h - e);
  return MeanCurvatureOfDepth((fa1 - fa0) / (2 * e), (fh1 - fh0) / (2 * e),
                              (fa1 - 2 * f0 + fa0) / (e * e), (fh1 - 2 * f0 + fh0) / (e * e),
                              (fpp - fpm - fmp + fmm) / (4 * e * e));
}
}  // namespace

double FaceModel::FractureMeanCurvature(double a, double h) const {
  return MeanCurvatureOfDepthAt([this](double x, double y) { return Fracture(x, y); }, a, h);
}

double FaceModel::BottomMeanCurvature(double a, double h) const {
  return MeanCurvatureOfDepthAt([this](double x, double y) { return Bottom(x, y); }, a, h);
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

bool FaceModel::Pulled(const std::array<std::int64_t, kMaxSets>& cell) const {
  if (!Removed(cell)) return false;
  return pulled_ == nullptr || std::binary_search(pulled_->begin(), pulled_->end(), CellHash(cell));
}

double FaceModel::MarkerClearance(double a, double h) const {
  double clearance = std::numeric_limits<double>::max();
  for (const MarkerDisc& m : markers_) {
    clearance = std::min(clearance, std::hypot(a - m.a, h - m.h) - m.outer);
  }
  return clearance;
}

FaceModel::PhiValue FaceModel::Phi(const Eigen::Vector3d& p, double s, double fracture,
                                   double bottom, double clearance, double band_m) const {
  PhiValue best{fracture - s, kTermFront};
  const double cap = bottom - s;
  if (num_sets_ == 0) return best;
  // Candidate blocks: the one holding p and its neighbours across planes nearer than the band.
  std::array<double, kMaxSets> coord{};
  std::array<std::int64_t, kMaxSets> base{};
  std::array<int, kMaxSets> lo{}, hi{};
  for (int k = 0; k < num_sets_; ++k) {
    coord[k] = PlaneCoordinate(k, p);
    base[k] = static_cast<std::int64_t>(std::floor(coord[k]));
    const double f = coord[k] - static_cast<double>(base[k]);
    lo[k] = f * spacing_[k] < band_m ? -1 : 0;
    hi[k] = (1.0 - f) * spacing_[k] < band_m ? 1 : 0;
  }
  // The candidate cells (base + offset, offset[k] in lo[k]..hi[k]) and whether each is pulled,
  // in mixed radix over the sets (offset - lo).
  std::array<int, kMaxSets> n{}, stride{};
  int ncells = 1;
  for (int k = 0; k < num_sets_; ++k) {
    n[k] = hi[k] - lo[k] + 1;
    stride[k] = ncells;
    ncells *= n[k];
  }
  static_assert(kMaxSets <= 4, "at most 3^4 candidate cells");
  std::array<char, 81> pulled{};  // lo >= -1, hi <= 1: at most three offsets per set
  for (int index = 0; index < ncells; ++index) {
    std::array<std::int64_t, kMaxSets> cell{};
    for (int k = 0; k < num_sets_; ++k) cell[k] = base[k] + lo[k] + (index / stride[k]) % n[k];
    pulled[index] = Pulled(cell);
  }
  // Every box of candidate cells that are all pulled (per set a run of offsets first..last): a
  // plane between two pulled cells bounds no rock, so their air is one box. Each cell alone put
  // Phi = 0 on their shared plane, a rock wall of no thickness that the grid nodes beside it
  // raised into a fin on the pull-out bottom.
  std::array<int, kMaxSets> first{}, last{};
  for (;;) {
    bool all_pulled = true;
    for (int index = 0; index < ncells && all_pulled; ++index) {
      bool inside = true;
      for (int k = 0; k < num_sets_; ++k) {
        const int o = (index / stride[k]) % n[k];
        inside &= o >= first[k] && o <= last[k];
      }
      if (inside) all_pulled = pulled[index];
    }
    if (all_pulled) {
      // min over the box's planes, the pull-out depth and the marker rims.
      PhiValue v{cap, kTermBottom};
      if (clearance < v.value) v = {clearance, kTermMarker};
      for (int k = 0; k < num_sets_; ++k) {
        const std::int64_t low = base[k] + lo[k] + first[k], high = base[k] + lo[k] + last[k] + 1;
        const double below = (coord[k] - static_cast<double>(low)) * spacing_[k];
        const double above = (static_cast<double>(high) - coord[k]) * spacing_[k];
        if (below < v.value) v = {below, PlaneTerm(k, low, true)};
        if (above < v.value) v = {above, PlaneTerm(k, high, false)};
      }
      if (v.value > best.value) best = v;
    }
    // Next box: runs in lexicographic order per set, (0,0), (0,1), .., (1,1), ..
    int k = 0;
    for (; k < num_sets_; ++k) {
      if (last[k] + 1 < n[k]) {
        ++last[k];
        break;
      }
      if (first[k] + 1 < n[k]) {
        ++first[k];
        last[k] = first[k];
        break;
      }
      first[k] = last[k] = 0;
    }
    if (k == num_sets_) break;
  }
  return best;
}

double FaceModel::TermValue(std::int64_t term, const Eigen::Vector3d& p, double a, double s,
                            double h) const {
  if (term == kTermFront) return Fracture(a, h) - s;
  if (term == kTermBottom) return Bottom(a, h) - s;
  if (term == kTermMarker) return MarkerClearance(a, h);
  const int k = TermSet(term);
  const double d = (PlaneCoordinate(k, p) - static_cast<double>(TermPlane(term))) * spacing_[k];
  return TermAbove(term) ? d : -d;
}

double FaceModel::TermAt(std::int64_t term, const Eigen::Vector3d& x) const {
  const TunnelFrame& frame = scene_.frame;
  return TermValue(term, x, x.dot(frame.r), x.dot(frame.t), x.dot(frame.u));
}

Eigen::Vector3d FaceModel::TermGradient(std::int64_t term, const Eigen::Vector3d& x) const {
  // Central differences at 0.1 mm: the plane terms are linear, F is C2 (roughness octaves of at
  // least four mesh steps), so the gradient is exact to far below the solve's tolerance.
  constexpr double kStep = 1e-4;
  Eigen::Vector3d g;
  for (int c = 0; c < 3; ++c) {
    Eigen::Vector3d e = Eigen::Vector3d::Zero();
    e[c] = kStep;
    g[c] = (TermAt(term, x + e) - TermAt(term, x - e)) / (2 * kStep);
  }
  return g;
}

double FaceModel::CreaseAngleDeg(std::int64_t term1, std::int64_t term2,
                                 const Eigen::Vector3d& p, const Eigen::Vector3d& side1,
                                 const Eigen::Vector3d& side2) const {
  Eigen::Vector3d g1 = TermGradient(term1, p), g2 = TermGradient(term2, p);
  if (g1.dot(side1) < 0) g1 = -g1;
  if (g2.dot(side2) < 0) g2 = -g2;
  const double c = g1.dot(g2) / std::max(g1.norm() * g2.norm(), 1e-300);
  return std::acos(std::clamp(c, -1.0, 1.0)) * 180.0 / M_PI;
}

bool FaceModel::NearestOnCrease(std::int64_t term1, std::int64_t term2, const Eigen::Vector3d& p,
                                Eigen::Vector3d* on_crease) const {
  if (term1 == term2) return false;
  Eigen::Vector3d x = p;
  for (int iteration = 0; iteration < 20; ++iteration) {
    const Eigen::Vector2d r(TermAt(term1, x), TermAt(term2, x));
    Eigen::Matrix<double, 2, 3> j;
    j.row(0) = TermGradient(term1, x).transpose();
    j.row(1) = TermGradient(term2, x).transpose();
    const Eigen::Matrix2d jjt = j * j.transpose();
    if (std::abs(jjt.determinant()) < 1e-12 * jjt.trace() * jjt.trace()) return false;  // parallel
    const Eigen::Vector3d step = j.transpose() * jjt.inverse() * r;
    x -= step;
    if (step.norm() < 1e-7) {
      *on_crease = x;
      return true;
    }
  }
  return false;
}

bool FaceModel::CreasePointWith(std::int64_t plane_term, std::int64_t partner,
                                const Eigen::Vector3d& p, double max_move,
                                Eigen::Vector3d* on_crease) const {
  Eigen::Vector3d q;
  if (!NearestOnCrease(plane_term, partner, p, &q) || (q - p).norm() > max_move) return false;
  // Phi's own tolerance: a crease point solved to 1e-7 m lies on the surface to about that.
  constexpr double kOnSurfaceM = 1e-6;
  const TunnelFrame& frame = scene_.frame;
  const double a = q.dot(frame.r), s = q.dot(frame.t), h = q.dot(frame.u);
  const double phi =
      Phi(q, s, Fracture(a, h), Bottom(a, h), MarkerClearance(a, h), 2 * max_move).value;
  if (std::abs(phi) > kOnSurfaceM) return false;
  *on_crease = q;
  return true;
}

bool FaceModel::NearestCreasePoint(std::int64_t plane_term, const Eigen::Vector3d& p,
                                   double max_move, Eigen::Vector3d* on_crease,
                                   std::int64_t* partner) const {
  if (!IsPlaneTerm(plane_term)) return false;
  const int own_set = TermSet(plane_term);
  std::vector<std::int64_t> partners{kTermFront, kTermBottom, kTermMarker};
  for (int k = 0; k < num_sets_; ++k) {
    if (k == own_set) continue;  // planes of one set are parallel
    const auto below = static_cast<std::int64_t>(std::floor(PlaneCoordinate(k, p)));
    partners.push_back(PlaneTerm(k, below, true));
    partners.push_back(PlaneTerm(k, below + 1, true));
  }
  bool found = false;
  double best = max_move;
  for (std::int64_t candidate : partners) {
    Eigen::Vector3d q;
    if (!CreasePointWith(plane_term, candidate, p, best, &q)) continue;
    best = (q - p).norm();
    *on_crease = q;
    *partner = candidate;
    found = true;
  }
  return found;
}

SurfaceSample FaceModel::Surface(double a, double h, std::vector<std::uint64_t>* visited) const {
  SurfaceSample out;
  const double s0 = Fracture(a, h);
  const Eigen::Vector3d p0 = scene_.frame.World(a, s0, h);
  out.s = s0;
  out.cell = Cell(p0);
  if (!Pulled(out.cell)) return out;
  if (MarkerClearance(a, h) < 0.0) return out;  // markers sit on intact rock
  if (visited) visited->push_back(CellHash(out.cell));
  const double s_max = Bottom(a, h);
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
    if (!Pulled(out.cell)) {
      out.s = s;
      out.kind = SurfaceKind::kJoint;
      out.set = best;
      out.plane = best_plane;
      return out;
    }
    if (visited) visited->push_back(CellHash(out.cell));
  }
  out.s = s_max;
  out.kind = SurfaceKind::kBottom;
  out.cell = Cell(scene_.frame.World(a, s_max, h));
  return out;
}

}  // namespace tk::synth::detail
