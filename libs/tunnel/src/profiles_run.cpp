#include "tk/tunnel/profiles_run.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "tk/core/atomic_file.hpp"
#include "tk/core/error.hpp"
#include "tk/core/parallel.hpp"
#include "tk/geometry/point_index.hpp"
#include "tk/io/point_cloud_io.hpp"

namespace tk::tunnel {

namespace {
constexpr double kPi = 3.14159265358979323846;

nlohmann::json Num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

nlohmann::json Vec(const std::vector<double>& v) {
  nlohmann::json a = nlohmann::json::array();
  for (double x : v) a.push_back(Num(x));
  return a;
}

std::string Fmt(double v, int digits = 4) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

// Where the design origin sits in the section plane.
Eigen::Vector2d DesignOrigin(const ProfilesOptions& options, const Centreline* alignment,
                             const Profile& p) {
  if (alignment) {
    // Intersection of the alignment with the section plane, by bisection on the chainage near the
    // projection of the section origin.
    const auto& line = *alignment;
    const double s0 = line.Project(p.frame.origin);
    auto f = [&](double s) { return (line.Point(s) - p.frame.origin).dot(p.frame.normal); };
    double lo = std::max(0.0, s0 - 5.0), hi = std::min(line.length(), s0 + 5.0);
    double s = s0;
    if (f(lo) * f(hi) < 0) {
      for (int i = 0; i < 60; ++i) {
        const double mid = 0.5 * (lo + hi);
        if (f(lo) * f(mid) <= 0) hi = mid; else lo = mid;
      }
      s = 0.5 * (lo + hi);
    }
    return p.frame.ToSection(line.Point(s));
  }
  if (options.design_offset) return *options.design_offset;
  return FloorCentre(p);
}

}  // namespace

bool ProfilesOptions::Check(std::string* why) const {
  return preprocess.Check(why) && centreline.Check(why) && sections.Check(why) && fit.Check(why);
}

ProfilesResult RunProfiles(const io::PointCloud& cloud, const std::string& source,
                           const ProfilesOptions& options, const io::PointCloud* cloud_b,
                           const std::string& source_b, core::Progress& progress) {
  std::string why;
  if (!options.Check(&why)) throw UsageError(why);
  for (const auto* c : {&cloud, cloud_b}) {
    if (c && c->size() > options.max_points) {
      throw Error((c == &cloud ? source : source_b) + ": " + std::to_string(c->size()) +
                  " points exceed --max-points " + std::to_string(options.max_points) +
                  " (profiles works in memory; crop or thin the cloud first)");
    }
  }
  ProfilesResult result;
  result.cloud = Preprocess(cloud, options.preprocess, source, std::nullopt, progress);
  if (result.cloud.points.size() < 100) {
    throw Error(source + ": only " + std::to_string(result.cloud.points.size()) +
                " points after preprocessing; too few for a tunnel");
  }
  try {
    result.centreline = ExtractCentreline(result.cloud.points, options.centreline, progress);
  } catch (const UsageError&) {
    throw;
  } catch (const Error& e) {
    throw Error(source + ": " + e.what());
  }
  const Centreline& line = result.centreline.centreline;
  std::vector<SectionFrame> frames = PlaceSections(line, options.sections);
  if (options.sections.mode == SpacingMode::kList && frames.size() < options.sections.chainages.size()) {
    result.warnings.push_back(std::to_string(options.sections.chainages.size() - frames.size()) +
                              " requested chainages lie outside the centreline (" +
                              Fmt(options.sections.start_chainage_m, 2) + " to " +
                              Fmt(options.sections.start_chainage_m + line.length(), 2) + " m)");
  }
  std::optional<PreparedCloud> b;
  if (cloud_b) {
    b = Preprocess(*cloud_b, options.preprocess, source_b, result.cloud.origin, progress);
    result.epoch_b_points = b->points.size();
  }
  std::optional<Centreline> alignment;
  if (!options.design_alignment.empty()) {
    std::vector<Eigen::Vector3d> local;
    for (const auto& g : options.design_alignment) local.push_back(g - result.cloud.origin);
    alignment = Centreline::FromPolyline(local);
  }
  geometry::PointIndex index(result.cloud.points);
  std::unique_ptr<geometry::PointIndex> index_b;
  if (b) index_b = std::make_unique<geometry::PointIndex>(b->points);

  progress.Start("sections", frames.size());
  std::vector<std::optional<SectionResult>> slots(frames.size());
  std::vector<std::string> errors(frames.size());
  core::ParallelFor(0, static_cast<std::int64_t>(frames.size()), [&](std::int64_t i) {
    const SectionFrame& f = frames[static_cast<std::size_t>(i)];
    const auto pts = SlabPoints(result.cloud.points, index, f, options.fit);
    try {
      SectionResult r;
      r.profile = FitProfile(f, pts, options.fit, options.keep_points);
      if (options.design) {
        r.design = CompareWithDesign(r.profile, *options.design, DesignOrigin(options, alignment ? &*alignment : nullptr, r.profile),
                                     options.fit.sectors);
      }
      if (b) {
        const auto pb = SlabPoints(b->points, *index_b, f, options.fit);
        try {
          r.epoch_b = FitProfile(f, pb, options.fit, options.keep_points);
          r.deformation = CompareEpochs(r.profile, *r.epoch_b, options.fit.sectors);
        } catch (const Error& e) {
          errors[static_cast<std::size_t>(i)] = "second epoch: " + std::string(e.what());
        }
      }
      slots[static_cast<std::size_t>(i)] = std::move(r);
    } catch (const Error& e) {
      errors[static_cast<std::size_t>(i)] = e.what();
    }
    progress.Advance();
  });
  progress.Finish();
  for (std::size_t i = 0; i < frames.size(); ++i) {
    if (!errors[i].empty()) {
      result.warnings.push_back("section at chainage " + Fmt(frames[i].chainage_m, 2) + " m" +
                                (slots[i] ? " (kept)" : " skipped") + ": " + errors[i]);
    }
    if (slots[i]) {
      result.sections.push_back(std::move(*slots[i]));
    } else {
      ++result.skipped_sections;
    }
  }
  if (result.sections.empty()) {
    throw Error(source + ": no section could be fitted (" + std::to_string(frames.size()) +
                " tried); the cloud is too sparse or not a tunnel");
  }
  return result;
}

// ---------------------------------------------------------------- outputs

nlohmann::json ProfilesJson(const ProfilesResult& result, const ProfilesOptions& options) {
  nlohmann::json j;
  const auto& c = result.cloud;
  j["origin"] = {c.origin.x(), c.origin.y(), c.origin.z()};
  j["points"] = {{"input", c.input_points},     {"after_labels", c.after_labels},
                 {"after_crop", c.after_crop},   {"after_sor", c.after_sor},
                 {"after_voxel", c.after_voxel}, {"labels_used", c.labels_used}};
  const auto& cl = result.centreline;
  j["centreline"] = {{"method", CentrelineMethodName(cl.method_used)},
                     {"fold_detected", cl.fold_detected},
                     {"fold_drop_m", cl.fold_drop_m},
                     {"length_m", cl.centreline.length()},
                     {"centres", cl.centres.size()},
                     {"radius_estimate_m", cl.radius_estimate_m},
                     {"start_chainage_m", options.sections.start_chainage_m}};
  nlohmann::json sections = nlohmann::json::array();
  std::vector<double> raw, filtered;
  double outliers = 0, points = 0;
  for (const auto& s : result.sections) {
    const Profile& p = s.profile;
    nlohmann::json e;
    e["chainage_m"] = p.frame.chainage_m;
    e["curvature"] = p.frame.curvature;
    const Eigen::Vector3d o = p.frame.origin + c.origin;
    e["origin"] = {o.x(), o.y(), o.z()};
    e["normal"] = {p.frame.normal.x(), p.frame.normal.y(), p.frame.normal.z()};
    e["points"] = p.point_count;
    e["closed"] = p.closed;
    if (!p.closed) {
      e["gap"] = {{"from_deg", p.gap_from_deg}, {"to_deg", p.gap_to_deg}, {"chord_m", p.gap_chord_m}};
    }
    e["centre"] = {p.centre.x(), p.centre.y()};
    e["width_m"] = p.width_m;
    e["height_m"] = p.height_m;
    e["area_m2"] = p.area_m2;
    e["perimeter_m"] = p.perimeter_m;
    e["rmse_raw_m"] = Num(p.rmse_raw_m);
    e["rmse_filtered_m"] = Num(p.rmse_filtered_m);
    e["outlier_share"] = p.outlier_share;
    e["sector_rmse_m"] = Vec(p.sector_rmse_m);
    if (s.design) {
      const auto& d = *s.design;
      e["design"] = {{"over_area_m2", d.over_area_m2},   {"under_area_m2", d.under_area_m2},
                     {"max_over_m", d.max_over_m},       {"max_under_m", d.max_under_m},
                     {"max_over_deg", d.max_over_deg},   {"max_under_deg", d.max_under_deg},
                     {"covered_share", d.covered_share}, {"sector_mean_m", Vec(d.sector_mean_m)},
                     {"origin", {d.design_origin.x(), d.design_origin.y()}}};
    }
    if (s.deformation) {
      const auto& d = *s.deformation;
      e["deformation"] = {{"width_change_m", d.width_change_m},
                          {"height_change_m", d.height_change_m},
                          {"area_change_m2", d.area_change_m2},
                          {"max_inward_m", d.max_inward_m},
                          {"max_outward_m", d.max_outward_m},
                          {"sector_radial_m", Vec(d.sector_radial_m)},
                          {"epoch_b", {{"width_m", s.epoch_b->width_m},
                                       {"height_m", s.epoch_b->height_m},
                                       {"area_m2", s.epoch_b->area_m2},
                                       {"rmse_raw_m", Num(s.epoch_b->rmse_raw_m)}}}};
    }
    sections.push_back(e);
    raw.push_back(p.rmse_raw_m);
    if (std::isfinite(p.rmse_filtered_m)) filtered.push_back(p.rmse_filtered_m);
    outliers += p.outlier_share * p.point_count;
    points += p.point_count;
  }
  auto mean_sd = [](const std::vector<double>& v) {
    double m = 0, s = 0;
    for (double x : v) m += x;
    m /= std::max<std::size_t>(1, v.size());
    for (double x : v) s += (x - m) * (x - m);
    return std::pair{m, std::sqrt(s / std::max<std::size_t>(1, v.size()))};
  };
  const auto [rm, rs] = mean_sd(raw);
  const auto [fm, fs] = mean_sd(filtered);
  j["accuracy"] = {{"sections", result.sections.size()},
                   {"skipped_sections", result.skipped_sections},
                   {"rmse_raw_mean_m", rm},
                   {"rmse_raw_sd_m", rs},
                   {"rmse_filtered_mean_m", fm},
                   {"rmse_filtered_sd_m", fs},
                   {"outlier_share", points > 0 ? outliers / points : 0.0},
                   {"threshold_m", options.fit.rmse_threshold_m}};
  if (options.design) j["design"] = {{"name", options.design->name}};
  j["sections"] = sections;
  return j;
}

void WriteSectionsCsv(const std::filesystem::path& path, const ProfilesResult& result) {
  core::WriteFileAtomically(path, [&](std::ostream& out) {
    out << "chainage_m,points,closed,width_m,height_m,area_m2,perimeter_m,rmse_raw_m,"
           "rmse_filtered_m,outlier_share,over_area_m2,under_area_m2,max_over_m,max_under_m,"
           "width_change_m,height_change_m\n";
    for (const auto& s : result.sections) {
      const auto& p = s.profile;
      out << Fmt(p.frame.chainage_m, 3) << ',' << p.point_count << ',' << (p.closed ? 1 : 0) << ','
          << Fmt(p.width_m) << ',' << Fmt(p.height_m) << ',' << Fmt(p.area_m2) << ','
          << Fmt(p.perimeter_m) << ',' << Fmt(p.rmse_raw_m, 5) << ',' << Fmt(p.rmse_filtered_m, 5)
          << ',' << Fmt(p.outlier_share, 5) << ',';
      if (s.design) {
        out << Fmt(s.design->over_area_m2) << ',' << Fmt(s.design->under_area_m2) << ','
            << Fmt(s.design->max_over_m) << ',' << Fmt(s.design->max_under_m) << ',';
      } else {
        out << ",,,,";
      }
      if (s.deformation) {
        out << Fmt(s.deformation->width_change_m, 5) << ',' << Fmt(s.deformation->height_change_m, 5);
      } else {
        out << ',';
      }
      out << '\n';
    }
  });
}

void WriteProfilesCsv(const std::filesystem::path& path, const ProfilesResult& result) {
  core::WriteFileAtomically(path, [&](std::ostream& out) {
    out << "chainage_m,angle_deg,radius_m,h_m,v_m,x,y,z\n";
    for (const auto& s : result.sections) {
      const auto& p = s.profile;
      for (const auto& q : p.curve) {
        const Eigen::Vector3d g = p.frame.ToLocal(q) + result.cloud.origin;
        out << Fmt(p.frame.chainage_m, 3) << ',' << Fmt(PolarDeg(q, p.centre), 3) << ','
            << Fmt((q - p.centre).norm()) << ',' << Fmt(q.x()) << ',' << Fmt(q.y()) << ','
            << Fmt(g.x()) << ',' << Fmt(g.y()) << ',' << Fmt(g.z()) << '\n';
      }
    }
  });
}

namespace {

// Minimal ASCII DXF R12 (AC1009): HEADER with $ACADVER, a LAYER table, and 3D POLYLINE entities
// (group 70 flag 8 = 3D polyline, +1 closed) with VERTEX records (flag 32) and SEQEND.
class Dxf {
 public:
  explicit Dxf(std::ostream& out) : out_(out) {}
  void Begin(const std::vector<std::pair<std::string, int>>& layers) {
    G(0, "SECTION"); G(2, "HEADER"); G(9, "$ACADVER"); G(1, "AC1009"); G(0, "ENDSEC");
    G(0, "SECTION"); G(2, "TABLES"); G(0, "TABLE"); G(2, "LAYER"); G(70, std::to_string(layers.size()));
    for (const auto& [name, colour] : layers) {
      G(0, "LAYER"); G(2, name); G(70, "0"); G(62, std::to_string(colour)); G(6, "CONTINUOUS");
    }
    G(0, "ENDTAB"); G(0, "ENDSEC");
    G(0, "SECTION"); G(2, "ENTITIES");
  }
  void Polyline(const std::string& layer, const std::vector<Eigen::Vector3d>& pts, bool closed) {
    G(0, "POLYLINE"); G(8, layer); G(66, "1");
    G(10, "0.0"); G(20, "0.0"); G(30, "0.0");
    G(70, closed ? "9" : "8");
    for (const auto& p : pts) {
      G(0, "VERTEX"); G(8, layer);
      G(10, Fmt(p.x())); G(20, Fmt(p.y())); G(30, Fmt(p.z()));
      G(70, "32");
    }
    G(0, "SEQEND"); G(8, layer);
  }
  void End() { G(0, "ENDSEC"); G(0, "EOF"); }

 private:
  void G(int code, const std::string& value) { out_ << code << '\n' << value << '\n'; }
  std::ostream& out_;
};

}  // namespace

void WriteProfilesDxf(const std::filesystem::path& path, const ProfilesResult& result) {
  core::WriteFileAtomically(path, [&](std::ostream& out) {
    Dxf dxf(out);
    dxf.Begin({{"CENTRELINE", 1}, {"PROFILE", 5}, {"DESIGN", 3}});
    std::vector<Eigen::Vector3d> cl;
    for (const auto& p : result.centreline.centreline.samples()) cl.push_back(p + result.cloud.origin);
    dxf.Polyline("CENTRELINE", cl, false);
    for (const auto& s : result.sections) {
      std::vector<Eigen::Vector3d> pts;
      for (const auto& q : s.profile.curve) pts.push_back(s.profile.frame.ToLocal(q) + result.cloud.origin);
      dxf.Polyline("PROFILE", pts, s.profile.closed);
      if (s.design) {
        pts.clear();
        for (const auto& q : s.design->design_polygon) pts.push_back(s.profile.frame.ToLocal(q) + result.cloud.origin);
        dxf.Polyline("DESIGN", pts, true);
      }
    }
    dxf.End();
  });
}

void WriteCentreline(const std::filesystem::path& path, const ProfilesResult& result) {
  const auto& line = result.centreline.centreline;
  const std::string ext = path.extension().string();
  // Every 10 cm is plenty for CAD and plots.
  std::vector<Eigen::Vector3d> pts;
  std::vector<double> ch;
  const int n = std::max(2, static_cast<int>(std::ceil(line.length() / 0.1)) + 1);
  for (int i = 0; i < n; ++i) {
    const double s = line.length() * i / (n - 1);
    pts.push_back(line.Point(s));
    ch.push_back(s);
  }
  if (ext == ".dxf") {
    core::WriteFileAtomically(path, [&](std::ostream& out) {
      Dxf dxf(out);
      dxf.Begin({{"CENTRELINE", 1}});
      std::vector<Eigen::Vector3d> g;
      for (const auto& p : pts) g.push_back(p + result.cloud.origin);
      dxf.Polyline("CENTRELINE", g, false);
      dxf.End();
    });
  } else if (ext == ".csv") {
    core::WriteFileAtomically(path, [&](std::ostream& out) {
      out << "s_m,x,y,z,curvature\n";
      for (int i = 0; i < n; ++i) {
        const Eigen::Vector3d g = pts[static_cast<std::size_t>(i)] + result.cloud.origin;
        out << Fmt(ch[static_cast<std::size_t>(i)], 3) << ',' << Fmt(g.x()) << ',' << Fmt(g.y())
            << ',' << Fmt(g.z()) << ',' << Fmt(line.Curvature(ch[static_cast<std::size_t>(i)]), 6) << '\n';
      }
    });
  } else if (ext == ".ply") {
    io::PointCloud cloud;
    cloud.origin = result.cloud.origin;
    cloud.positions = pts;
    cloud.coordinate_type = io::ScalarType::kFloat64;
    auto& f = cloud.AddField("chainage", io::ScalarType::kFloat32);
    f.values = ch;
    io::WritePointCloud(path, cloud);
  } else {
    throw UsageError("centreline output '" + path.string() + "': use .ply, .csv or .dxf");
  }
}

std::vector<Eigen::Vector3d> ReadPolyline3d(const std::filesystem::path& path) {
  if (path.extension() == ".ply" || path.extension() == ".las") {
    const io::PointCloud c = io::ReadPointCloud(path);
    std::vector<Eigen::Vector3d> out;
    for (const auto& p : c.positions) out.push_back(p + c.origin);
    if (out.size() < 2) throw Error(path.string() + ": a polyline needs at least 2 points");
    return out;
  }
  std::ifstream in(path);
  if (!in) throw Error("cannot open polyline '" + path.string() + "'");
  std::vector<Eigen::Vector3d> out;
  std::string line;
  int no = 0;
  while (std::getline(in, line)) {
    ++no;
    if (line.empty() || line[0] == '#') continue;
    for (char& ch : line) {
      if (ch == ',' || ch == ';' || ch == '\t') ch = ' ';
    }
    std::istringstream ls(line);
    std::vector<double> v;
    std::string tok;
    bool numeric = true;
    while (ls >> tok) {
      char* end = nullptr;
      const double x = std::strtod(tok.c_str(), &end);
      if (!end || *end != '\0') {
        numeric = false;
        break;
      }
      v.push_back(x);
    }
    if (!numeric) {
      if (out.empty()) continue;  // a header line
      throw Error(path.string() + ":" + std::to_string(no) + ": not numbers");
    }
    if (v.size() < 3) throw Error(path.string() + ":" + std::to_string(no) + ": expected x y z");
    // "x y z" or "s x y z": the last three columns.
    const std::size_t k = v.size() >= 4 ? v.size() - 3 : 0;
    const Eigen::Vector3d p(v[k], v[k + 1], v[k + 2]);
    if (!p.allFinite()) throw Error(path.string() + ":" + std::to_string(no) + ": not finite");
    out.push_back(p);
  }
  if (out.size() < 2) throw Error(path.string() + ": a polyline needs at least 2 points");
  return out;
}

}  // namespace tk::tunnel
