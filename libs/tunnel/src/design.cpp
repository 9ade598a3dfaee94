#include "tk/tunnel/design.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <numeric>
#include <sstream>

#include "break_uncertainty.hpp"
#include "tk/core/error.hpp"
#include "tk/io/text_table.hpp"

namespace tk::tunnel {

namespace {
constexpr double kPi = 3.14159265358979323846;

void Arc(std::vector<Eigen::Vector2d>* out, const Eigen::Vector2d& c, double r, double a0, double a1,
         double step = 0.02) {
  const int n = std::max(2, static_cast<int>(std::ceil(std::abs(a1 - a0) * r / step)));
  for (int i = 0; i < n; ++i) {  // the end point is the next piece's start
    const double a = a0 + (a1 - a0) * i / n;
    out->push_back(c + r * Eigen::Vector2d(std::cos(a), std::sin(a)));
  }
}

void Line(std::vector<Eigen::Vector2d>* out, const Eigen::Vector2d& a, const Eigen::Vector2d& b,
          double step = 0.02) {
  const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / step)));
  for (int i = 0; i < n; ++i) out->push_back(a + (b - a) * (static_cast<double>(i) / n));
}

Eigen::Vector2d Centroid(const std::vector<Eigen::Vector2d>& poly) {
  // Area centroid.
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

}  // namespace

DesignProfile MakeDesignShape(const std::string& shape, double w, double h, double rise) {
  if (!(w > 0) || !(h > 0)) throw UsageError("design " + shape + ": width and height must be > 0");
  DesignProfile d;
  char name[96];
  std::snprintf(name, sizeof name, "%s %.3g x %.3g", shape.c_str(), w, h);
  d.name = name;
  auto& p = d.polygon;
  const double hw = 0.5 * w;
  if (shape == "rectangle" || shape == "rectangular") {
    Line(&p, {0, 0}, {hw, 0});
    Line(&p, {hw, 0}, {hw, h});
    Line(&p, {hw, h}, {-hw, h});
    Line(&p, {-hw, h}, {-hw, 0});
    Line(&p, {-hw, 0}, {0, 0});
  } else if (shape == "arch" || shape == "arched") {
    if (!(rise > 0) || rise > hw + 1e-12 || rise >= h) {
      throw UsageError("design arch: arch_rise_m must be in (0, width/2] and below the height");
    }
    const double radius = (hw * hw + rise * rise) / (2 * rise);
    const double spring = h - rise;
    const Eigen::Vector2d c(0, h - radius);
    const double a0 = std::atan2(spring - c.y(), hw);
    Line(&p, {0, 0}, {hw, 0});
    Line(&p, {hw, 0}, {hw, spring});
    Arc(&p, c, radius, a0, kPi - a0);
    Line(&p, {-hw, spring}, {-hw, 0});
    Line(&p, {-hw, 0}, {0, 0});
  } else if (shape == "horseshoe") {
    const double r = hw, spring = h - r;
    if (spring <= 0) throw UsageError("design horseshoe: the height must exceed width/2");
    // Side walls: radius 2r about (-r, spring) (right wall) down to v = 0.
    const double dy = -spring;
    if (std::abs(dy) > 2 * r) throw UsageError("design horseshoe: too tall for its width");
    const double foot_h = -r + std::sqrt(4 * r * r - dy * dy);
    const double a_foot = std::atan2(dy, foot_h + r);
    Line(&p, {0, 0}, {foot_h, 0});
    Arc(&p, {-r, spring}, 2 * r, a_foot, 0.0);
    Arc(&p, {0, spring}, r, 0.0, kPi);
    Arc(&p, {r, spring}, 2 * r, kPi, kPi - a_foot);
    Line(&p, {-foot_h, 0}, {0, 0});
  } else if (shape == "circle" || shape == "circular") {
    const double r = hw, cy = h - r;
    if (cy < -r || cy > r + 1e-12) throw UsageError("design circle: height must be in [width/2... width]");
    if (cy >= r - 1e-12) {
      Arc(&p, {0, cy}, r, -kPi / 2, 1.5 * kPi);
    } else {
      const double half_chord = std::sqrt(r * r - cy * cy);
      const double a0 = std::atan2(-cy, half_chord);
      Line(&p, {0, 0}, {half_chord, 0});
      Arc(&p, {0, cy}, r, a0, kPi - a0);
      Line(&p, {-half_chord, 0}, {0, 0});
    }
  } else {
    throw UsageError("unknown design shape '" + shape +
                     "' (horseshoe, arch, rectangle, circle, polyline)");
  }
  return d;
}

DesignProfile ReadDesignPolyline(const std::filesystem::path& path,
                                 const std::optional<Eigen::Vector2d>& origin, double scale) {
  std::vector<Eigen::Vector2d> pts;
  const io::TextTableFormat format{", ;\t", true, true};
  for (const auto& row : io::ReadTextTable(path, format, "design profile")) {
    const std::string where = path.string() + ":" + std::to_string(row.line);
    if (row.fields.size() < 2) throw Error(where + ": expected 'x y'");
    double x = 0, y = 0;
    if (!io::ParseTableNumber(row.fields[0], &x) || !io::ParseTableNumber(row.fields[1], &y) ||
        !std::isfinite(x) || !std::isfinite(y)) {
      throw Error(where + ": not two finite numbers");
    }
    pts.push_back({x * scale, y * scale});
  }
  if (pts.size() < 3) throw Error(path.string() + ": a design polyline needs at least 3 points");
  double hmin = 1e300, hmax = -1e300, vmin = 1e300;
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& p : pts) {
    hmin = std::min(hmin, p.x());
    hmax = std::max(hmax, p.x());
    vmin = std::min(vmin, p.y());
    mean += p;
  }
  mean /= static_cast<double>(pts.size());
  // Files list the boundary in any order (the shared example is sorted by x): polar order about
  // the mean. Design boundaries are star-shaped about an inner point.
  std::vector<double> ang(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) ang[i] = std::atan2(pts[i].y() - mean.y(), pts[i].x() - mean.x());
  std::vector<std::size_t> order(pts.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return ang[a] < ang[b]; });
  const Eigen::Vector2d o = origin ? Eigen::Vector2d(*origin * scale) : Eigen::Vector2d(0.5 * (hmin + hmax), vmin);
  DesignProfile d;
  d.name = path.filename().string();
  for (std::size_t i : order) {
    if (!d.polygon.empty() && (pts[i] - o - d.polygon.back()).norm() < 1e-9) continue;  // duplicates
    d.polygon.push_back(pts[i] - o);
  }
  if (PolygonArea(d.polygon) < 1e-6) throw Error(path.string() + ": the design polygon has no area");
  return d;
}

DesignProfile DesignFromSpec(const std::string& spec) {
  if (std::filesystem::path(spec).extension() == ".json") return ReadDesignJson(spec);
  std::vector<std::string> parts;
  std::stringstream ss(spec);
  for (std::string p; std::getline(ss, p, ':');) parts.push_back(p);
  if (parts.size() < 3 || parts.size() > 4) throw UsageError("--design SHAPE:WIDTH:HEIGHT[:RISE] or FILE.json");
  std::vector<double> v;
  for (std::size_t k = 1; k < parts.size(); ++k) {
    double x = 0;
    if (!io::ParseTableNumber(parts[k], &x) || !std::isfinite(x)) {
      throw UsageError("--design: bad number '" + parts[k] + "' in '" + spec + "'");
    }
    v.push_back(x);
  }
  return MakeDesignShape(parts[0], v[0], v[1], v.size() > 2 ? v[2] : 0.0);
}

DesignProfile ReadDesignJson(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw Error("cannot open design '" + path.string() + "'");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw Error(path.string() + ": not valid JSON (" + e.what() + ")");
  }
  try {
    const std::string shape = j.at("shape").get<std::string>();
    if (shape == "polyline") {
      std::filesystem::path file = j.at("file").get<std::string>();
      if (file.is_relative()) file = path.parent_path() / file;
      std::optional<Eigen::Vector2d> origin;
      if (j.contains("origin")) origin = Eigen::Vector2d(j["origin"][0].get<double>(), j["origin"][1].get<double>());
      return ReadDesignPolyline(file, origin, j.value("scale", 1.0));
    }
    return MakeDesignShape(shape, j.at("width_m").get<double>(), j.at("height_m").get<double>(),
                           j.value("arch_rise_m", 0.0));
  } catch (const nlohmann::json::exception& e) {
    throw Error(path.string() + ": bad design parameters (" + e.what() + ")");
  }
}

Eigen::Vector2d FloorCentre(const Profile& profile) {
  double hmin = 1e300, hmax = -1e300, vmin = 1e300;
  for (const auto& p : profile.curve) {
    hmin = std::min(hmin, p.x());
    hmax = std::max(hmax, p.x());
    vmin = std::min(vmin, p.y());
  }
  return {0.5 * (hmin + hmax), vmin};
}

BreakResult CompareWithDesign(const Profile& profile, const DesignProfile& design,
                              const Eigen::Vector2d& design_origin, int sectors, int rays) {
  BreakResult r;
  r.design_origin = design_origin;
  for (const auto& p : design.polygon) r.design_polygon.push_back(p + design_origin);
  const Eigen::Vector2d c = Centroid(r.design_polygon);
  std::vector<double> sum(static_cast<std::size_t>(sectors), 0.0);
  std::vector<int> count(static_cast<std::size_t>(sectors), 0);
  const double da = 2 * kPi / rays;
  int hits = 0;
  std::vector<detail::BreakRay> ray_info(static_cast<std::size_t>(rays));
  std::vector<Eigen::Vector2d> hit_point(static_cast<std::size_t>(rays));
  const int search_window = std::max(4, static_cast<int>(profile.curve.size()) / 24);
  int last_sample = -1;
  for (int i = 0; i < rays; ++i) {
    const double a = (i + 0.5) * da;
    const double rd = RayRadius(r.design_polygon, true, c, a);
    const double rm = RayRadius(profile.curve, profile.closed, c, a);
    if (!std::isfinite(rd) || !std::isfinite(rm)) {
      last_sample = -1;
      continue;
    }
    ++hits;
    const double dev = rm - rd;
    const double area = 0.5 * (rm * rm - rd * rd) * da;
    const double deg = a * 180 / kPi;
    const Eigen::Vector2d hit = c + rm * Eigen::Vector2d(std::cos(a), std::sin(a));
    // Where the ray meets the measured curve, as a polar angle about the profile's centre (the
    // angles its unseen arcs are given in).
    bool unseen = false;
    if (!profile.unseen.empty()) {
      const double hit_deg = PolarDeg(hit, profile.centre);
      for (const UnseenArc& u : profile.unseen) unseen = unseen || OnArc(hit_deg, u.from_deg, u.to_deg);
    }
    detail::BreakRay& info = ray_info[static_cast<std::size_t>(i)];
    info.hit = true;
    info.seen = !unseen;
    info.over = dev > 0;
    info.length_m = rm * da;
    last_sample = detail::NearestSample(profile.curve, profile.closed, hit, last_sample, search_window);
    info.sample = last_sample;
    hit_point[static_cast<std::size_t>(i)] = hit;
    if (unseen && dev > 0) r.over_area_unseen_m2 += area;
    if (unseen && dev <= 0) r.under_area_unseen_m2 -= area;
    if (dev > 0) {
      r.over_area_m2 += area;
      if (dev > r.max_over_m) {
        r.max_over_m = dev;
        r.max_over_deg = deg;
      }
    } else {
      r.under_area_m2 -= area;
      if (-dev > r.max_under_m) {
        r.max_under_m = -dev;
        r.max_under_deg = deg;
      }
    }
    const int s = std::min(sectors - 1, static_cast<int>(deg / (360.0 / sectors)));
    sum[static_cast<std::size_t>(s)] += dev;
    count[static_cast<std::size_t>(s)] += 1;
  }
  r.covered_share = static_cast<double>(hits) / rays;
  // Each ray stands for half the curve to each neighbouring hit (the curve may meet it at a slant).
  for (int i = 0; i < rays; ++i) {
    detail::BreakRay& info = ray_info[static_cast<std::size_t>(i)];
    if (!info.hit) continue;
    double length = 0;
    for (int j : {(i + rays - 1) % rays, (i + 1) % rays}) {
      length += ray_info[static_cast<std::size_t>(j)].hit
                    ? 0.5 * (hit_point[static_cast<std::size_t>(j)] - hit_point[static_cast<std::size_t>(i)]).norm()
                    : 0.5 * info.length_m;
    }
    info.length_m = length;
  }
  const detail::BreakErrors se = detail::BreakStandardErrors(profile, ray_info);
  r.over_area_se_m2 = se.over_m2;
  r.under_area_se_m2 = se.under_m2;
  for (int s = 0; s < sectors; ++s) {
    r.sector_mean_m.push_back(count[static_cast<std::size_t>(s)] > 0
                                  ? sum[static_cast<std::size_t>(s)] / count[static_cast<std::size_t>(s)]
                                  : std::numeric_limits<double>::quiet_NaN());
  }
  return r;
}

namespace {

// Mean change (B - A) of the chords through A's centre along `axis` (0 horizontal, 1 vertical),
// over chords offset up to `band` from the centre.
double ChordChange(const Profile& a, const Profile& b, int axis, double band) {
  constexpr int kChords = 21;
  const double forward = axis == 0 ? 0.0 : kPi / 2;
  double sum = 0;
  int n = 0;
  for (int k = 0; k < kChords; ++k) {
    Eigen::Vector2d c = a.centre;
    c[1 - axis] += band * (2.0 * k / (kChords - 1) - 1.0);
    const double la = RayRadius(a.curve, a.closed, c, forward) + RayRadius(a.curve, a.closed, c, forward + kPi);
    const double lb = RayRadius(b.curve, b.closed, c, forward) + RayRadius(b.curve, b.closed, c, forward + kPi);
    if (!std::isfinite(la) || !std::isfinite(lb)) continue;
    sum += lb - la;
    ++n;
  }
  return n > 0 ? sum / n : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace

Deformation CompareEpochs(const Profile& a, const Profile& b, int sectors, int rays, double chord_band_m) {
  Deformation d;
  d.width_change_m = b.width_m - a.width_m;
  d.height_change_m = b.height_m - a.height_m;
  d.horizontal_convergence_m = ChordChange(a, b, 0, chord_band_m);
  d.vertical_convergence_m = ChordChange(a, b, 1, chord_band_m);
  d.area_change_m2 = b.area_m2 - a.area_m2;
  std::vector<double> sum(static_cast<std::size_t>(sectors), 0.0);
  std::vector<int> count(static_cast<std::size_t>(sectors), 0);
  const double da = 2 * kPi / rays;
  for (int i = 0; i < rays; ++i) {
    const double ang = (i + 0.5) * da;
    const double ra = RayRadius(a.curve, a.closed, a.centre, ang);
    const double rb = RayRadius(b.curve, b.closed, a.centre, ang);
    if (!std::isfinite(ra) || !std::isfinite(rb)) continue;
    const double dev = rb - ra;
    d.max_outward_m = std::max(d.max_outward_m, dev);
    d.max_inward_m = std::max(d.max_inward_m, -dev);
    const int s = std::min(sectors - 1, static_cast<int>(ang * 180 / kPi / (360.0 / sectors)));
    sum[static_cast<std::size_t>(s)] += dev;
    count[static_cast<std::size_t>(s)] += 1;
  }
  for (int s = 0; s < sectors; ++s) {
    d.sector_radial_m.push_back(count[static_cast<std::size_t>(s)] > 0
                                    ? sum[static_cast<std::size_t>(s)] / count[static_cast<std::size_t>(s)]
                                    : std::numeric_limits<double>::quiet_NaN());
  }
  return d;
}

}  // namespace tk::tunnel
