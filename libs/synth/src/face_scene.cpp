#include "tk/synth/face_scene.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <map>
#include <sstream>

#include "face_aruco.hpp"
#include "face_model.hpp"
#include "face_pullout_truth.hpp"
#include "face_volume.hpp"
#include "noise.hpp"
#include "tk/core/error.hpp"
#include "tk/core/parallel.hpp"
#include "tk/core/random.hpp"
#include "tk/geometry/nearest_on_triangles.hpp"
#include "tk/geometry/orientation.hpp"
#include "tk/io/aruco_dictionary.hpp"

namespace tk::synth {
namespace {

using detail::FaceModel;
using detail::SurfaceKind;
using detail::SurfaceSample;

constexpr double kDeg = M_PI / 180.0;
constexpr double kPersistenceWavelengthM = 1.2;
constexpr double kWallFlangeM = 0.1;  // walls and floor reach this far behind the face edge
constexpr std::uint64_t kPersistenceStream = 0x50455253ULL;
constexpr std::uint64_t kWallStream = 0x57414c4cULL;

struct Contour {
  double half_width, spring, arch_height;  // a = W/2, spring line height, arch semi-axis
};

Contour MakeContour(const FaceSceneOptions& o) {
  Contour c;
  c.half_width = 0.5 * o.width_m;
  c.spring = std::max(o.height_m - c.half_width, 0.3 * o.height_m);
  c.arch_height = o.height_m - c.spring;
  return c;
}

bool InsideDilated(const Contour& c, double a, double h, double margin) {
  if (h < -margin || std::abs(a) > c.half_width + margin) return false;
  if (h <= c.spring) return true;
  const double x = a / (c.half_width + margin);
  const double y = (h - c.spring) / (c.arch_height + margin);
  return x * x + y * y <= 1.0;
}

Eigen::Vector3d FaceNormal(const tk::io::TriangleMesh& mesh, int f) {
  const Eigen::Vector3i& t = mesh.faces[f];
  const auto& p = mesh.vertices.positions;
  return (p[t[1]] - p[t[0]]).cross(p[t[2]] - p[t[0]]);
}

// ---- Short traces (kShort; docs/synth.md "Traces"). Placed on each joint plane's line on the
// design face: stretches of lognormal length with exponential gaps, so that on average the share
// `persistence` of the line is open; later sets' ends stop at an earlier set's trace with
// probability `trace_termination`. The centre line is then moved onto the fracture surface.
void GenerateShortTraces(FaceScene& scene, const Contour& contour) {
  const FaceSceneOptions& o = scene.options;
  ShortTraceField& field = scene.short_traces;
  const FaceModel bare(scene);  // no traces yet: the plain fracture surface
  tk::core::Rng rng = tk::core::Rng::ForStream(o.seed, 0x54524143ULL);  // "TRAC"
  const double s2 = std::log(1.0 + (o.trace_sd_m * o.trace_sd_m) / (o.trace_mean_m * o.trace_mean_m));
  const double mu = std::log(o.trace_mean_m) - 0.5 * s2, sigma = std::sqrt(s2);
  auto draw_length = [&] {
    for (int attempt = 0; attempt < 1000; ++attempt) {
      const double len = std::exp(rng.Normal(mu, sigma));
      if (len >= o.trace_min_m && len <= o.trace_max_m) return len;
    }
    return o.trace_mean_m;
  };
  const double p = o.persistence;
  if (p <= 0.0) return;
  const double mean_gap = o.trace_mean_m * (1.0 - p) / p;
  const double W = o.width_m, H = o.height_m;
  const double reach = std::hypot(0.5 * W, H) + 1.0;
  struct Chord {
    int set;
    Eigen::Vector2d q0, q1;
  };
  std::vector<Chord> chords;
  std::vector<ShortTrace> placed;
  for (int k = 0; k < bare.num_sets(); ++k) {
    const double nr = bare.SetNr(k), nu = bare.SetNu(k), m = bare.SetInPlane(k);
    if (m < 0.2) continue;  // the plane is nearly parallel to the face: no line trace on it
    const Eigen::Vector2d nhat(nr / m, nu / m), dir(-nu / m, nr / m);
    const double spacing = scene.sets[k].spec.spacing_m, offset = scene.sets[k].offset_m;
    double lo = 1e300, hi = -1e300;
    for (double a : {-0.5 * W - 1.0, 0.5 * W + 1.0}) {
      for (double h : {-1.0, H + 1.0}) {
        lo = std::min(lo, nr * a + nu * h);
        hi = std::max(hi, nr * a + nu * h);
      }
    }
    const auto i_lo = static_cast<std::int64_t>(std::floor((lo - offset) / spacing));
    const auto i_hi = static_cast<std::int64_t>(std::ceil((hi - offset) / spacing));
    std::vector<Chord> new_chords;
    for (std::int64_t i = i_lo; i <= i_hi; ++i) {
      const double c = offset + static_cast<double>(i) * spacing;
      const Eigen::Vector2d foot = (c / m) * nhat;
      double t = -reach - rng.Uniform() * (o.trace_mean_m + mean_gap);
      while (t < reach) {
        double t0 = t, t1 = t + draw_length();
        t = t1 + (mean_gap > 0 ? -mean_gap * std::log(1.0 - rng.Uniform()) : 0.0);
        const Eigen::Vector2d e0 = foot + t0 * dir, e1 = foot + t1 * dir;
        const Eigen::Vector2d mid = 0.5 * (e0 + e1);
        if (!InsideDilated(contour, e0.x(), e0.y(), 0.0) &&
            !InsideDilated(contour, e1.x(), e1.y(), 0.0) &&
            !InsideDilated(contour, mid.x(), mid.y(), 0.0)) {
          continue;
        }
        // Terminations against earlier sets' traces.
        for (int end = 0; end < 2; ++end) {
          if (rng.Uniform() >= o.trace_termination) continue;
          double best = end == 0 ? t1 : t0;
          bool found = false;
          for (const Chord& ch : chords) {
            // foot + tau dir = q0 + lambda (q1 - q0)
            const Eigen::Vector2d v = ch.q1 - ch.q0;
            const double den = dir.x() * (-v.y()) - dir.y() * (-v.x());
            if (std::abs(den) < 1e-9) continue;
            const Eigen::Vector2d rhs = ch.q0 - foot;
            const double tau = (rhs.x() * (-v.y()) - rhs.y() * (-v.x())) / den;
            const double lambda = (dir.x() * rhs.y() - dir.y() * rhs.x()) / den;
            if (lambda < 0 || lambda > 1 || tau <= t0 || tau >= t1) continue;
            if (end == 0 ? tau < best : tau > best) {
              best = tau;
              found = true;
            }
          }
          if (!found) continue;
          // The end at t0 moves to the first crossing, the end at t1 to the last one.
          if (end == 0 && t1 - best >= o.trace_min_m) t0 = best;
          if (end == 1 && best - t0 >= o.trace_min_m) t1 = best;
        }
        ShortTrace trace;
        trace.set_index = k;
        trace.plane = i;
        trace.c_m = c;
        trace.tau0_m = t0;
        trace.tau1_m = t1;
        const double step = 0.5 * o.mesh_step_m;
        const int n = std::max(2, static_cast<int>(std::ceil((t1 - t0) / step)) + 1);
        bool inside = false;
        for (int j = 0; j < n; ++j) {
          const double tau = t0 + (t1 - t0) * j / (n - 1);
          double across = c / m;
          Eigen::Vector2d q = across * nhat + tau * dir;
          for (int it = 0; it < 5; ++it) {
            across = (c - bare.SetRate(k) * bare.FractureBase(q.x(), q.y())) / m;
            q = across * nhat + tau * dir;
          }
          trace.centre_ah.push_back(q);
          inside = inside || InsideDilated(contour, q.x(), q.y(), 0.0);
        }
        if (!inside) continue;
        new_chords.push_back({k, foot + t0 * dir, foot + t1 * dir});
        placed.push_back(std::move(trace));
      }
    }
    chords.insert(chords.end(), new_chords.begin(), new_chords.end());
  }
  field.cell_m = std::max(0.25, 3.0 * o.trace_width_m + o.mesh_step_m);
  field.a_min = -0.5 * W - 1.5;
  field.h_min = -1.5;
  field.na = static_cast<int>(std::ceil((W + 3.0) / field.cell_m));
  field.nh = static_cast<int>(std::ceil((H + 3.0) / field.cell_m));
  field.cells.assign(static_cast<std::size_t>(field.na) * field.nh, {});
  field.traces = std::move(placed);
  for (std::size_t t = 0; t < field.traces.size(); ++t) {
    std::vector<std::size_t> ids;
    for (const Eigen::Vector2d& q : field.traces[t].centre_ah) {
      const int i = static_cast<int>(std::floor((q.x() - field.a_min) / field.cell_m));
      const int j = static_cast<int>(std::floor((q.y() - field.h_min) / field.cell_m));
      for (int dj = -1; dj <= 1; ++dj) {
        for (int di = -1; di <= 1; ++di) {
          if (i + di < 0 || j + dj < 0 || i + di >= field.na || j + dj >= field.nh) continue;
          ids.push_back(static_cast<std::size_t>(j + dj) * field.na + (i + di));
        }
      }
    }
    std::sort(ids.begin(), ids.end());
    ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
    for (std::size_t id : ids) field.cells[id].push_back(static_cast<int>(t));
  }
}

// The truth of the short traces: each centre line on the exposed surface (the groove bottom),
// where the surface there is the fracture (not a pulled-out block), inside the design contour and
// off the target discs.
void ShortTraceTruth(FaceScene& scene, const FaceModel& model, const Contour& contour) {
  const double clear = 3.0 * scene.options.trace_width_m;
  for (const ShortTrace& trace : scene.short_traces.traces) {
    TracePolyline line;
    auto flush = [&] {
      if (line.points.size() >= 2) {
        line.length_m = 0.0;
        for (std::size_t i = 1; i < line.points.size(); ++i) {
          line.length_m += (line.points[i] - line.points[i - 1]).norm();
        }
        scene.trace_length_m += line.length_m;
        scene.traces.push_back(line);
      }
      line.points.clear();
    };
    line.set_id = trace.set_index + 1;
    line.plane_index = trace.plane;
    line.kind = "groove";
    for (const Eigen::Vector2d& q : trace.centre_ah) {
      const double a = q.x(), h = q.y();
      const bool keep = InsideDilated(contour, a, h, 0.0) && model.MarkerClearance(a, h) > clear &&
                        model.Surface(a, h).kind == SurfaceKind::kFracture;
      if (!keep) {
        flush();
        continue;
      }
      line.points.push_back(scene.frame.World(a, model.Fracture(a, h), h));
    }
    flush();
  }
}

}  // namespace

JointSetSpec ParseJointSet(const std::string& text) {
  JointSetSpec spec;
  char s1 = 0, s2 = 0;
  std::istringstream in(text);
  if (!(in >> spec.dip_deg >> s1 >> spec.dip_direction_deg >> s2 >> spec.spacing_m) || s1 != '/' ||
      s2 != '/' || !(in >> std::ws).eof()) {
    throw UsageError("--joint-set '" + text +
                     "': expected DIP/DIPDIR/SPACING in degrees, degrees, metres, e.g. 60/180/0.5");
  }
  return spec;
}

bool FaceSceneOptions::Check(std::string* why) const {
  auto fail = [&](const std::string& message) {
    if (why) *why = message;
    return false;
  };
  if (!(width_m >= 1.0 && width_m <= 40.0)) return fail("--width must be in [1, 40] m");
  if (!(height_m >= 1.0 && height_m <= 30.0)) return fail("--height must be in [1, 30] m");
  if (!(mesh_step_m >= 0.002 && mesh_step_m <= 0.2)) {
    return fail("--mesh-step must be in [0.002, 0.2] m");
  }
  if (width_m * height_m / (mesh_step_m * mesh_step_m) > 4e7) {
    return fail("--mesh-step is too fine for the face size (more than 40 million grid nodes)");
  }
  if (joint_sets.size() < 2 || joint_sets.size() > 4) {
    return fail("give 2 to 4 joint sets (--joint-set DIP/DIPDIR/SPACING)");
  }
  for (const JointSetSpec& s : joint_sets) {
    if (!(s.dip_deg >= 0 && s.dip_deg <= 90)) return fail("joint set dip must be in [0, 90] deg");
    if (!(s.dip_direction_deg >= 0 && s.dip_direction_deg < 360)) {
      return fail("joint set dip direction must be in [0, 360) deg");
    }
    if (!(s.spacing_m >= 2 * mesh_step_m && s.spacing_m <= 20)) {
      return fail("joint set spacing must be in [2 mesh steps, 20 m]");
    }
  }
  if (!(roughness_m >= 0 && roughness_m <= 0.5)) return fail("--roughness must be in [0, 0.5] m");
  if (!(roughness_wavelength_m > 0 && roughness_wavelength_m <= 20)) {
    return fail("--roughness-wavelength must be in (0, 20] m");
  }
  if (!(pullout_probability >= 0 && pullout_probability <= 0.9)) {
    return fail("--pullout must be in [0, 0.9]");
  }
  if (!(pullout_depth_m >= 0 && pullout_depth_m <= 3)) {
    return fail("--pullout-depth must be in [0, 3] m");
  }
  if (!(persistence >= 0 && persistence <= 1)) return fail("--persistence must be in [0, 1]");
  if (!(trace_min_m > 0 && trace_min_m <= trace_mean_m && trace_mean_m <= trace_max_m &&
        trace_max_m <= 50)) {
    return fail("trace lengths need 0 < --trace-min-m <= --trace-mean-m <= --trace-max-m <= 50");
  }
  if (!(trace_sd_m >= 0 && trace_sd_m <= 10)) return fail("--trace-sd-m must be in [0, 10] m");
  if (!(trace_termination >= 0 && trace_termination <= 1)) {
    return fail("--trace-termination must be in [0, 1]");
  }
  if (!(trace_width_m >= 0.25 * mesh_step_m && trace_width_m <= 0.5)) {
    return fail("--trace-width-m must be in [mesh step / 4, 0.5] m");
  }
  if (!(trace_depth_m >= 0 && trace_depth_m <= 0.5)) {
    return fail("--trace-depth-m must be in [0, 0.5] m");
  }
  if (zones < 0 || zones > 10) return fail("--zones must be in [0, 10]");
  if (!(std::abs(protrusion_m) <= 3 && std::abs(undercut_m) <= 3)) {
    return fail("--protrusion and --undercut must be at most 3 m");
  }
  if (!(wall_length_m >= 0.5 && wall_length_m <= 100)) {
    return fail("--wall-length must be in [0.5, 100] m");
  }
  if (!(overbreak_m >= 0 && overbreak_m <= 1)) return fail("--overbreak must be in [0, 1] m");
  if (markers < 0 || markers > 8) return fail("--markers must be in [0, 8]");
  if (!(marker_radius_m >= 0.01 && marker_radius_m <= 0.5)) {
    return fail("--marker-radius must be in [0.01, 0.5] m");
  }
  if (!(axis_azimuth_deg >= -360 && axis_azimuth_deg <= 360)) {
    return fail("--axis-azimuth must be in [-360, 360] deg");
  }
  if (marker_style == MarkerStyle::kAruco) {
    const auto dictionary = io::FindArucoDictionary(marker_dictionary);
    if (!dictionary) {
      return fail("--marker-dictionary '" + marker_dictionary +
                  "' is not a cv::aruco predefined dictionary (" + io::ArucoDictionaryNames() +
                  ")");
    }
    if (dictionary->num_markers <= markers) {
      return fail("--marker-dictionary " + marker_dictionary + " has no marker id " +
                  std::to_string(markers) + " (the targets are ids 1 to --markers)");
    }
    if (!(marker_size_m >= 0.0 && marker_size_m < 1.0)) {
      return fail("--marker-size must be in [0, 1) m");
    }
    // The white sheet (the marker and one module of margin) must lie on the flat disc.
    const int n = dictionary->bits + 2;
    const double sheet = PrintedMarkerSide() * (n + 2) / n;
    if (sheet * std::sqrt(0.5) > kFlatDiscRadius * marker_radius_m) {
      return fail("--marker-size " + std::to_string(PrintedMarkerSide()) +
                  " m: the printed sheet does not fit on the flat disc of --marker-radius " +
                  std::to_string(marker_radius_m) + " m (at most " +
                  std::to_string(kFlatDiscRadius * marker_radius_m * std::sqrt(2.0) * n /
                                 (n + 2)) +
                  " m; or a larger --marker-radius)");
    }
  }
  return true;
}

double FaceSceneOptions::PrintedMarkerSide() const {
  return marker_size_m > 0.0 ? marker_size_m : kDefaultPrintedSide * marker_radius_m;
}

bool FaceScene::InsideContour(double a, double h) const {
  return InsideDilated(MakeContour(options), a, h, 0.0);
}

double FaceScene::Depth(double a, double h, int* label) const {
  FaceModel model(*this);
  model.UsePulledBlocks(&pulled_blocks);
  const SurfaceSample s = model.Surface(a, h);
  if (label) *label = s.kind == SurfaceKind::kJoint ? s.set + 1 : kSetFaceOther;
  return s.s;
}

bool FaceScene::InRock(const Eigen::Vector3d& p) const {
  FaceModel model(*this);
  model.UsePulledBlocks(&pulled_blocks);
  const double a = p.dot(frame.r), s = p.dot(frame.t), h = p.dot(frame.u);
  const double band = 0.0;  // only the block holding p decides the sign
  return model.Phi(p, s, model.Fracture(a, h), model.Bottom(a, h), model.MarkerClearance(a, h),
                   band)
             .value <= 0.0;
}

std::uint64_t FaceScene::BlockHash(const Eigen::Vector3d& p) const {
  const FaceModel model(*this);
  return model.CellHash(model.Cell(p));
}

const std::vector<int>* ShortTraceField::Near(double a, double h) const {
  const int i = static_cast<int>(std::floor((a - a_min) / cell_m));
  const int j = static_cast<int>(std::floor((h - h_min) / cell_m));
  if (i < 0 || j < 0 || i >= na || j >= nh) return nullptr;
  return &cells[static_cast<std::size_t>(j) * na + i];
}

bool FaceScene::JointOpen(int k, std::int64_t plane_index, const Eigen::Vector3d& p) const {
  if (options.trace_population == FaceSceneOptions::TracePopulation::kShort) {
    // Open only along a short trace of this plane (within two groove widths of its ends).
    const double a = p.dot(frame.r), h = p.dot(frame.u);
    const std::vector<int>* near = short_traces.Near(a, h);
    if (near == nullptr) return false;
    const FaceModel model(*this);
    const double base = model.FractureBase(a, h);
    for (int index : *near) {
      const ShortTrace& trace = short_traces.traces[index];
      if (trace.set_index != k || trace.plane != plane_index) continue;
      double across = 0, tau = 0;
      model.TraceCoordinates(trace, a, h, base, &across, &tau);
      const double margin = 2.0 * options.trace_width_m;
      if (tau >= trace.tau0_m - margin && tau <= trace.tau1_m + margin) return true;
    }
    return false;
  }
  if (options.persistence >= 1.0) return true;
  if (options.persistence <= 0.0) return false;
  const std::uint64_t seed = noise::Hash(options.seed, kPersistenceStream, k, plane_index);
  const double f = 1.0 / kPersistenceWavelengthM;
  return noise::Gradient3(seed, p.x() * f, p.y() * f, p.z() * f) > open_threshold;
}

FaceScene BuildFaceScene(const FaceSceneOptions& options, tk::core::Progress& progress) {
  std::string why;
  if (!options.Check(&why)) throw UsageError(why);
  FaceScene scene;
  scene.options = options;
  const double az = options.axis_azimuth_deg * kDeg;
  scene.frame.t = Eigen::Vector3d(std::sin(az), std::cos(az), 0.0);
  scene.frame.r = Eigen::Vector3d(std::cos(az), -std::sin(az), 0.0);
  scene.frame.u = Eigen::Vector3d::UnitZ();
  const double W = options.width_m, H = options.height_m;
  const Contour contour = MakeContour(options);

  tk::core::Rng rng = tk::core::Rng::ForStream(options.seed, 0x46414345ULL);  // "FACE"
  for (std::size_t k = 0; k < options.joint_sets.size(); ++k) {
    JointSetTruth set;
    set.id = static_cast<int>(k) + 1;
    set.spec = options.joint_sets[k];
    set.normal = geometry::NormalFromOrientation({set.spec.dip_deg, set.spec.dip_direction_deg});
    set.offset_m = rng.Uniform(0.0, set.spec.spacing_m);
    scene.sets.push_back(set);
  }
  for (int i = 0; i < options.zones; ++i) {
    Zone z;
    if (i == 0) {  // the protrusion in the upper part after a weak cut ([face-blasting] §3.2.3)
      z.a_m = rng.Uniform(-0.2, 0.2) * W;
      z.h_m = rng.Uniform(0.6, 0.75) * H;
      z.radius_m = rng.Uniform(0.15, 0.22) * W;
      z.amplitude_m = options.protrusion_m;
    } else if (i == 1) {  // undercut in the middle
      z.a_m = rng.Uniform(-0.3, 0.3) * W;
      z.h_m = rng.Uniform(0.35, 0.55) * H;
      z.radius_m = rng.Uniform(0.12, 0.18) * W;
      z.amplitude_m = -options.undercut_m;
    } else {
      z.a_m = rng.Uniform(-0.4, 0.4) * W;
      z.h_m = rng.Uniform(0.1, 0.8) * H;
      z.radius_m = rng.Uniform(0.06, 0.12) * W;
      z.amplitude_m = (rng.Uniform() < 0.5 ? options.protrusion_m : -options.undercut_m) *
                      rng.Uniform(0.3, 0.7);
    }
    scene.zones.push_back(z);
  }

  // Persistence threshold: the (1 - persistence) quantile of the noise, estimated once.
  {
    std::vector<double> values;
    tk::core::Rng qrng = tk::core::Rng::ForStream(options.seed, 0x51554e54ULL);
    for (int i = 0; i < 4096; ++i) {
      values.push_back(noise::Gradient3(qrng.Bits(), qrng.Uniform(0, 50), qrng.Uniform(0, 50),
                                        qrng.Uniform(0, 50)));
    }
    std::sort(values.begin(), values.end());
    const double q = std::clamp(1.0 - options.persistence, 0.0, 1.0);
    scene.open_threshold = values[std::min<std::size_t>(values.size() - 1,
                                                        static_cast<std::size_t>(q * 4096))];
  }

  // Control points: flat discs on intact rock (no pulled-out block under them).
  {
    const FaceModel bare(scene);
    static const double kRelative[8][2] = {{-0.3, 0.25}, {0.3, 0.25}, {-0.22, 0.6},
                                           {0.22, 0.6},  {0.0, 0.15}, {0.0, 0.8},
                                           {-0.38, 0.4}, {0.38, 0.4}};
    const double R = options.marker_radius_m;
    for (int m = 0; m < options.markers; ++m) {
      double a0 = kRelative[m][0] * W, h0 = kRelative[m][1] * H;
      double best_a = a0, best_h = h0;
      for (int attempt = 0; attempt < 60; ++attempt) {
        const double ring = 2.5 * R * std::sqrt(static_cast<double>(attempt));
        const double ang = 2.39996 * attempt;  // golden-angle spiral
        const double a = a0 + ring * std::cos(ang), h = h0 + ring * std::sin(ang);
        bool intact = InsideDilated(contour, a, h, -3 * R);
        for (int j = 0; j <= 16 && intact; ++j) {
          const double rho = j == 16 ? 0.0 : 2.3 * R;
          const double pa = a + rho * std::cos(j * M_PI / 8), ph = h + rho * std::sin(j * M_PI / 8);
          const Eigen::Vector3d p = scene.frame.World(pa, bare.Fracture(pa, ph), ph);
          if (bare.Removed(bare.Cell(p))) intact = false;
        }
        if (intact) {
          best_a = a;
          best_h = h;
          break;
        }
      }
      ControlPoint cp;
      cp.id = m + 1;
      cp.radius_m = R;
      cp.center = scene.frame.World(best_a, bare.Fracture(best_a, best_h), best_h);
      cp.normal = -scene.frame.t;
      if (options.marker_style == FaceSceneOptions::MarkerStyle::kAruco) {
        const io::ArucoDictionary dictionary = *io::FindArucoDictionary(options.marker_dictionary);
        cp.modules = detail::ArucoModules(dictionary, cp.id);
        cp.modules_per_side = dictionary.bits + 2;
        cp.module_m = options.PrintedMarkerSide() / cp.modules_per_side;
      }
      scene.control_points.push_back(cp);
    }
  }

  if (options.trace_population == FaceSceneOptions::TracePopulation::kShort) {
    GenerateShortTraces(scene, contour);
  }
  FaceModel model(scene);
  tk::io::TriangleMesh& mesh = scene.mesh;
  auto& positions = mesh.vertices.positions;
  std::vector<double> curvature;
  std::vector<int> face_set, face_region;

  // ---- Face: the boundary of the rock solid, marching tetrahedra on a 3D grid over the contour
  // plus a hidden fringe (face_volume.hpp).
  const double step = options.mesh_step_m;
  const double margin = options.overbreak_m + 2.0 * step;
  detail::FaceGrid grid;
  grid.step = step;
  grid.na = static_cast<int>(std::ceil((W + 2 * margin) / step)) + 1;
  grid.nh = static_cast<int>(std::ceil((H + 2 * margin) / step)) + 1;
  grid.a_min = -0.5 * W - margin;
  grid.h_min = -margin;
  grid.column_active.assign(static_cast<std::size_t>(grid.na) * grid.nh, 0);
  for (int j = 0; j < grid.nh; ++j) {
    for (int i = 0; i < grid.na; ++i) {
      grid.column_active[static_cast<std::size_t>(j) * grid.na + i] =
          InsideDilated(contour, grid.a_min + i * step, grid.h_min + j * step, margin);
    }
  }
  detail::FaceSurfaceMesh solid =
      detail::MeshFaceSolid(model, scene.frame, grid, &scene.pulled_blocks, progress);
  positions = std::move(solid.positions);
  mesh.faces = std::move(solid.faces);
  curvature = std::move(solid.curvature);
  scene.vertex_open = std::move(solid.vertex_open);
  const std::vector<std::array<std::int64_t, detail::kMaxSets>> vertex_cell =
      std::move(solid.vertex_cell);
  face_set = std::move(solid.face_set);
  const std::vector<std::int64_t> vertex_term = std::move(solid.vertex_term);
  const int face_vertices = static_cast<int>(positions.size());
  for (const Eigen::Vector3i& tri : mesh.faces) {
    // Region 0 inside the design contour (by the centroid), 3 for the hidden fringe.
    const Eigen::Vector3d c = (positions[tri[0]] + positions[tri[1]] + positions[tri[2]]) / 3.0;
    face_region.push_back(
        InsideDilated(contour, c.dot(scene.frame.r), c.dot(scene.frame.u), 0.0) ? kRegionFace : 3);
  }
  const std::size_t face_faces = mesh.faces.size();

  // ---- Walls and roof: the design contour swept along the axis, pushed outward by overbreak.
  const double wall_step = std::max(0.05, 2.5 * step);
  struct ContourPoint {
    double a, h, na, nh, curvature;
  };
  std::vector<ContourPoint> outline;
  {
    std::vector<ContourPoint> dense;
    const double A = contour.half_width, B = contour.arch_height, zs = contour.spring;
    const int n_wall = 200, n_arch = 2000;
    for (int i = 0; i <= n_wall; ++i) {
      dense.push_back({A, -0.05 + (zs + 0.05) * i / n_wall, 1, 0, 0});
    }
    for (int i = 1; i < n_arch; ++i) {
      const double th = M_PI * i / n_arch;
      const double nx = std::cos(th) / A, ny = std::sin(th) / B, nn = std::hypot(nx, ny);
      const double den = std::pow(A * A * std::sin(th) * std::sin(th) +
                                      B * B * std::cos(th) * std::cos(th), 1.5);
      dense.push_back({A * std::cos(th), zs + B * std::sin(th), nx / nn, ny / nn,
                       -0.5 * A * B / den});
    }
    for (int i = 0; i <= n_wall; ++i) {
      dense.push_back({-A, zs - (zs + 0.05) * i / n_wall, -1, 0, 0});
    }
    double run = 0.0, next = 0.0;
    for (std::size_t i = 0; i < dense.size(); ++i) {
      if (i > 0) run += std::hypot(dense[i].a - dense[i - 1].a, dense[i].h - dense[i - 1].h);
      if (run >= next || i + 1 == dense.size()) {
        outline.push_back(dense[i]);
        next = run + wall_step;
      }
    }
  }
  const double s_back = -options.wall_length_m;
  const int nv = std::max(2, static_cast<int>(std::ceil(options.wall_length_m / wall_step)) + 1);
  const std::uint64_t wall_seed = noise::Hash(options.seed, kWallStream);
  auto overbreak = [&](double x, double y) {
    double v = 0.0, amp = 0.5, f = 1.0 / 0.6;
    for (int o = 0; o < 4; ++o, amp *= 0.5, f *= 2.0) {
      v += amp * noise::Gradient2(noise::Hash(wall_seed, o), x * f, y * f);
    }
    return options.overbreak_m * std::clamp(0.5 + v, 0.0, 1.0);
  };
  auto add_sheet = [&](int nu, const std::function<Eigen::Vector3d(int, int)>& point,
                       const std::function<double(int)>& curv, const Eigen::Vector3d& inward_hint,
                       const std::function<Eigen::Vector3d(int)>& inward, int set_id,
                       int region) {
    const int first = static_cast<int>(positions.size());
    for (int v = 0; v < nv; ++v) {
      for (int u = 0; u < nu; ++u) {
        positions.push_back(point(u, v));
        curvature.push_back(curv(u));
      }
    }
    for (int v = 0; v + 1 < nv; ++v) {
      for (int u = 0; u + 1 < nu; ++u) {
        const int i00 = first + v * nu + u, i10 = i00 + 1, i01 = i00 + nu, i11 = i01 + 1;
        Eigen::Vector3i t0(i00, i10, i11), t1(i00, i11, i01);
        const Eigen::Vector3d want = inward ? inward(u) : inward_hint;
        for (Eigen::Vector3i t : {t0, t1}) {
          const Eigen::Vector3d n =
              (positions[t[1]] - positions[t[0]]).cross(positions[t[2]] - positions[t[0]]);
          if (n.dot(want) < 0) std::swap(t[1], t[2]);
          mesh.faces.push_back(t);
          face_set.push_back(set_id);
          face_region.push_back(region);
        }
      }
    }
  };
  const int nu_wall = static_cast<int>(outline.size());
  add_sheet(
      nu_wall,
      [&](int u, int v) {
        const ContourPoint& c = outline[u];
        const double s_end = model.Surface(c.a, std::max(c.h, 0.0)).s + kWallFlangeM;
        const double s = s_back + (s_end - s_back) * v / (nv - 1);
        const double push = overbreak(u * wall_step, s);
        return scene.frame.World(c.a + push * c.na, s, c.h + push * c.nh);
      },
      [&](int u) { return outline[u].curvature; }, Eigen::Vector3d::Zero(),
      [&](int u) {
        return Eigen::Vector3d(-(outline[u].na * scene.frame.r + outline[u].nh * scene.frame.u));
      },
      kSetWall, kRegionWall);
  // Floor: slightly uneven, reaching under the walls' overbreak.
  const double floor_half = contour.half_width + options.overbreak_m + 0.02;
  const int nu_floor = std::max(2, static_cast<int>(std::ceil(2 * floor_half / wall_step)) + 1);
  add_sheet(
      nu_floor,
      [&](int u, int v) {
        const double a = -floor_half + 2 * floor_half * u / (nu_floor - 1);
        const double s_end = model.Surface(std::clamp(a, -0.5 * W, 0.5 * W), 0.0).s + kWallFlangeM;
        const double s = s_back + (s_end - s_back) * v / (nv - 1);
        const double z = -0.3 * overbreak(a + 100.0, s);
        return scene.frame.World(a, s, z);
      },
      [](int) { return 0.0; }, scene.frame.u, nullptr, kSetFloor, kRegionFloor);

  // ---- Fields, normals, areas.
  mesh.vertices.fields.push_back({"curvature", tk::io::ScalarType::kFloat32, curvature});
  std::vector<double> set_values(face_set.begin(), face_set.end());
  std::vector<double> region_values(face_region.begin(), face_region.end());
  mesh.face_fields.push_back({"set_id", tk::io::ScalarType::kInt8, set_values});
  mesh.face_fields.push_back({"region", tk::io::ScalarType::kUInt8, region_values});
  std::vector<Eigen::Vector3d> normal_sum(positions.size(), Eigen::Vector3d::Zero());
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    const Eigen::Vector3d n = FaceNormal(mesh, static_cast<int>(f));  // length = 2 area
    for (int c = 0; c < 3; ++c) normal_sum[mesh.faces[f][c]] += n;
    if (face_region[f] == kRegionFace) {
      const double area = 0.5 * n.norm();
      scene.face_area_m2 += area;
      if (face_set[f] > 0) scene.sets[face_set[f] - 1].area_m2 += area;
    }
  }
  mesh.vertices.normals.resize(positions.size());
  for (std::size_t v = 0; v < positions.size(); ++v) {
    const double len = normal_sum[v].norm();
    mesh.vertices.normals[v] =
        (len > 0 ? Eigen::Vector3d(normal_sum[v] / len) : Eigen::Vector3d(-scene.frame.t))
            .cast<float>();
  }
  for (JointSetTruth& set : scene.sets) {
    set.area_share = scene.face_area_m2 > 0 ? set.area_m2 / scene.face_area_m2 : 0.0;
  }

  if (options.trace_population == FaceSceneOptions::TracePopulation::kShort) {
    model.UsePulledBlocks(&scene.pulled_blocks);
    ShortTraceTruth(scene, model, contour);
    detail::PulloutTraceTruth(scene, model, face_set, vertex_term, face_region, face_faces);
    detail::DropGroovesAlongTheirPullouts(scene, 2.0 * options.trace_width_m, options.trace_min_m);
    return scene;
  }
  // ---- Traces: iso-lines of each joint set's plane coordinate on the face (region 0), where the
  // block behind the surface changes and the joint is open.
  struct Segment {
    std::int64_t e0, e1;  // edge keys of the two endpoints
    Eigen::Vector3d p0, p1;
  };
  std::map<std::pair<int, std::int64_t>, std::vector<Segment>> groups;
  const std::int64_t nvert = face_vertices;
  auto edge_key = [&](int x, int y) {
    return static_cast<std::int64_t>(std::min(x, y)) * nvert + std::max(x, y);
  };
  for (std::size_t f = 0; f < face_faces; ++f) {
    if (face_region[f] != kRegionFace) continue;
    const Eigen::Vector3i& tri = mesh.faces[f];
    const bool open_here = scene.vertex_open[tri[0]] > 0 || scene.vertex_open[tri[1]] > 0 ||
                           scene.vertex_open[tri[2]] > 0;
    for (int k = 0; k < model.num_sets(); ++k) {
      std::int64_t lo = vertex_cell[tri[0]][k], hi = lo;
      for (int c = 1; c < 3; ++c) {
        lo = std::min(lo, vertex_cell[tri[c]][k]);
        hi = std::max(hi, vertex_cell[tri[c]][k]);
      }
      for (std::int64_t level = lo + 1; level <= hi; ++level) {
        Segment seg;
        int found = 0;
        for (int c = 0; c < 3; ++c) {
          const int va = tri[c], vb = tri[(c + 1) % 3];
          const bool above_a = vertex_cell[va][k] >= level, above_b = vertex_cell[vb][k] >= level;
          if (above_a == above_b) continue;
          const double fa = model.PlaneCoordinate(k, positions[va]);
          const double fb = model.PlaneCoordinate(k, positions[vb]);
          const double lambda =
              std::abs(fb - fa) > 1e-12 ? std::clamp((level - fa) / (fb - fa), 0.0, 1.0) : 0.5;
          const Eigen::Vector3d p = positions[va] + lambda * (positions[vb] - positions[va]);
          if (found == 0) {
            seg.e0 = edge_key(va, vb);
            seg.p0 = p;
          } else {
            seg.e1 = edge_key(va, vb);
            seg.p1 = p;
          }
          ++found;
        }
        if (found != 2) continue;
        if (!open_here && !scene.JointOpen(k, level, 0.5 * (seg.p0 + seg.p1))) continue;
        groups[{k, level}].push_back(seg);
      }
    }
  }
  for (auto& [key, segments] : groups) {
    std::multimap<std::int64_t, std::size_t> by_edge;
    for (std::size_t i = 0; i < segments.size(); ++i) {
      by_edge.emplace(segments[i].e0, i);
      by_edge.emplace(segments[i].e1, i);
    }
    std::vector<bool> used(segments.size(), false);
    auto other_at = [&](std::int64_t edge, std::size_t self) -> std::int64_t {
      auto range = by_edge.equal_range(edge);
      for (auto it = range.first; it != range.second; ++it) {
        if (it->second != self && !used[it->second]) return static_cast<std::int64_t>(it->second);
      }
      return -1;
    };
    // Open chains first (start at an end with no neighbour), then closed loops.
    for (int pass = 0; pass < 2; ++pass) {
      for (std::size_t start = 0; start < segments.size(); ++start) {
        if (used[start]) continue;
        const Segment& s0 = segments[start];
        bool end0 = by_edge.count(s0.e0) == 1, end1 = by_edge.count(s0.e1) == 1;
        if (pass == 0 && !end0 && !end1) continue;
        TracePolyline line;
        line.set_id = key.first + 1;
        line.plane_index = key.second;
        line.kind = "plane";
        // Orient the first segment so that we walk away from its free end.
        std::int64_t edge = end0 || pass == 1 ? s0.e1 : s0.e0;
        line.points.push_back(end0 || pass == 1 ? s0.p0 : s0.p1);
        line.points.push_back(end0 || pass == 1 ? s0.p1 : s0.p0);
        used[start] = true;
        for (;;) {
          const std::int64_t next = other_at(edge, start);
          if (next < 0) break;
          const Segment& sn = segments[next];
          used[next] = true;
          if (sn.e0 == edge) {
            line.points.push_back(sn.p1);
            edge = sn.e1;
          } else {
            line.points.push_back(sn.p0);
            edge = sn.e0;
          }
        }
        for (std::size_t i = 1; i < line.points.size(); ++i) {
          line.length_m += (line.points[i] - line.points[i - 1]).norm();
        }
        if (line.length_m <= 0.0) continue;
        scene.trace_length_m += line.length_m;
        scene.traces.push_back(std::move(line));
      }
    }
  }
  return scene;
}

}  // namespace tk::synth
