#include "tk/tunnel/profiles_run.hpp"

#include <algorithm>
#include <cctype>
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
#include "tk/io/text_table.hpp"
#include "profiles_internal.hpp"

namespace tk::tunnel {

std::string detail::Fmt(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

namespace {
constexpr double kPi = 3.14159265358979323846;

nlohmann::json Num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

nlohmann::json Vec(const std::vector<double>& v) {
  nlohmann::json a = nlohmann::json::array();
  for (double x : v) a.push_back(Num(x));
  return a;
}

using detail::AlignmentLine;
using detail::Fmt;

// Where the design origin sits in the section plane.
Eigen::Vector2d DesignOrigin(const ProfilesOptions& options, const AlignmentLine* alignment,
                             const Profile& p, std::vector<std::string>* notes) {
  if (alignment) {
    Eigen::Vector3d q;
    double c = 0;
    if (alignment->Intersect(p.frame, options.fit.search_radius_m, &q, &c)) {
      return p.frame.ToSection(q) - Eigen::Vector2d(0.0, options.design_alignment_height_m);
    }
    notes->push_back("the design alignment does not cross this section; design placed at the "
                     "fitted floor centre");
  }
  if (options.design_offset) return *options.design_offset;
  return FloorCentre(p);
}

}  // namespace

bool ProfilesOptions::Check(std::string* why) const {
  if (!(preprocess.Check(why) && centreline.Check(why) && sections.Check(why) && fit.Check(why))) {
    return false;
  }
  if (!(axis_spacing_m > 0)) {
    if (why) *why = "axis spacing must be > 0";
    return false;
  }
  if (!std::isfinite(design_alignment_height_m)) {
    if (why) *why = "design alignment height must be finite";
    return false;
  }
  if (chainage_from_alignment && design_alignment.empty()) {
    if (why) *why = "chainages from the alignment need a design alignment";
    return false;
  }
  if (!design_alignment_chainages.empty() && design_alignment_chainages.size() != design_alignment.size()) {
    if (why) *why = "design alignment: one chainage per point";
    return false;
  }
  return true;
}

std::vector<SectionFrame> detail::LocateSections(const std::string& source,
                                                 const ProfilesOptions& options,
                                                 std::optional<AlignmentLine>* alignment,
                                                 ProfilesResult* result, core::Progress& progress) {
  const std::vector<Eigen::Vector3d>& points = result->cloud.points;
  if (points.size() < 100) {
    throw Error(source + ": only " + std::to_string(points.size()) +
                " points after preprocessing; too few for a tunnel");
  }
  try {
    result->centreline = ExtractCentreline(points, options.centreline, progress);
  } catch (const UsageError&) {
    throw;
  } catch (const Error& e) {
    throw Error(source + ": " + e.what());
  }
  if (!options.design_alignment.empty()) alignment->emplace(options, result->cloud.origin);
  const AlignmentLine* line_of_design = alignment->has_value() ? &**alignment : nullptr;
  RefineAxis(points, options, line_of_design, result, progress);
  return PlaceFrames(result->centreline.centreline, options, line_of_design, &result->warnings);
}

std::vector<SectionFrame> detail::PlaceFrames(const Centreline& line, const ProfilesOptions& options,
                                      const AlignmentLine* alignment, std::vector<std::string>* warnings) {
  const auto& so = options.sections;
  std::vector<SectionFrame> frames;
  const bool on_alignment = alignment && options.chainage_from_alignment;
  if (on_alignment && so.mode == SpacingMode::kList) {
    const double lo = std::min(so.end_margin_m, 0.5 * line.length());
    const double hi = line.length() - lo;
    std::size_t outside = 0;
    for (double c : so.chainages) {
      // The plane of the alignment at c; the origin where the fitted centreline crosses it.
      const Eigen::Vector3d a = alignment->PointAt(c);
      const Eigen::Vector3d t = alignment->TangentAt(c);
      double s = line.Project(a);
      for (int it = 0; it < 8; ++it) {
        const double den = line.Tangent(s).dot(t);
        if (std::abs(den) < 0.1) break;
        s -= (line.Point(s) - a).dot(t) / den;
      }
      if (!(s >= lo - 1e-9 && s <= hi + 1e-9) || c < alignment->front() || c > alignment->back() ||
          std::abs((line.Point(s) - a).dot(t)) > 1e-6) {
        ++outside;
        continue;
      }
      SectionFrame f = FrameAt(line, s, so.start_chainage_m);
      f.chainage_m = c;
      f.normal = t;
      Eigen::Vector3d right = t.cross(Eigen::Vector3d::UnitZ());
      if (right.norm() < 1e-6) right = t.unitOrthogonal();
      f.right = right.normalized();
      f.up = f.right.cross(t).normalized();
      frames.push_back(f);
    }
    if (outside > 0) {
      warnings->push_back(std::to_string(outside) + " requested alignment chainages have no section on the "
                          "fitted centreline (alignment " + Fmt(alignment->front(), 2) + " to " +
                          Fmt(alignment->back(), 2) + " m)");
    }
    return frames;
  }
  frames = PlaceSections(line, so);
  if (so.mode == SpacingMode::kList && frames.size() < so.chainages.size()) {
    warnings->push_back(std::to_string(so.chainages.size() - frames.size()) +
                        " requested chainages lie outside the centreline (" + Fmt(so.start_chainage_m, 2) +
                        " to " + Fmt(so.start_chainage_m + line.length(), 2) + " m)");
  }
  if (on_alignment) {
    for (auto& f : frames) {
      Eigen::Vector3d q;
      double c = 0;
      if (alignment->Intersect(f, options.fit.search_radius_m, &q, &c)) f.chainage_m = c;
    }
  }
  return frames;
}

void detail::FitSections(const std::vector<SectionFrame>& frames, const ProfilesOptions& options,
                         const AlignmentLine* alignment, const SlabFunction& slab_a,
                         const SlabFunction* slab_b, const std::string& source, ProfilesResult* result,
                         core::Progress& progress) {
  progress.Start("sections", frames.size());
  std::vector<std::optional<SectionResult>> slots(frames.size());
  std::vector<std::string> errors(frames.size());
  core::ParallelFor(0, static_cast<std::int64_t>(frames.size()), [&](std::int64_t i) {
    const SectionFrame& f = frames[static_cast<std::size_t>(i)];
    const auto pts = slab_a(static_cast<std::size_t>(i));
    try {
      SectionResult r;
      r.profile = FitProfile(f, pts.points, options.fit, options.keep_points, pts.along_m);
      if (alignment) {
        Eigen::Vector3d q;
        double c = 0;
        if (alignment->Intersect(f, options.fit.search_radius_m, &q, &c)) r.alignment_chainage_m = c;
      }
      if (options.design) {
        std::vector<std::string> notes;
        r.design = CompareWithDesign(r.profile, *options.design,
                                     DesignOrigin(options, alignment, r.profile, &notes),
                                     options.fit.sectors);
        if (!notes.empty()) errors[static_cast<std::size_t>(i)] = notes.front();
      }
      if (slab_b) {
        const auto pb = (*slab_b)(static_cast<std::size_t>(i));
        try {
          r.epoch_b = FitProfile(f, pb.points, options.fit, options.keep_points, pb.along_m);
          r.deformation = CompareEpochs(r.profile, *r.epoch_b, options.fit.sectors);
        } catch (const Error& e) {
          auto& err = errors[static_cast<std::size_t>(i)];
          err += (err.empty() ? "" : "; ") + std::string("second epoch: ") + e.what();
        }
      }
      // The feet's weights serve only the break errors above: not kept (11 kB a section).
      r.profile.foot_weight = {};
      r.profile.foot_weight2 = {};
      if (r.epoch_b) r.epoch_b->foot_weight = r.epoch_b->foot_weight2 = {};
      slots[static_cast<std::size_t>(i)] = std::move(r);
    } catch (const Error& e) {
      errors[static_cast<std::size_t>(i)] = e.what();
    }
    progress.Advance();
  });
  progress.Finish();
  for (std::size_t i = 0; i < frames.size(); ++i) {
    if (!errors[i].empty()) {
      result->warnings.push_back("section at chainage " + Fmt(frames[i].chainage_m, 2) + " m" +
                                (slots[i] ? " (kept)" : " skipped") + ": " + errors[i]);
    }
    if (slots[i]) {
      result->sections.push_back(std::move(*slots[i]));
    } else {
      ++result->skipped_sections;
    }
  }
  if (result->sections.empty()) {
    throw Error(source + ": no section could be fitted (" + std::to_string(frames.size()) +
                " tried); the cloud is too sparse or not a tunnel");
  }
}

void detail::RefineAxis(const std::vector<Eigen::Vector3d>& points, const ProfilesOptions& options,
                        const AlignmentLine* alignment, ProfilesResult* result, core::Progress& progress) {
  const Centreline& line = result->centreline.centreline;
  const double len = line.length();
  // Does the alignment's chainage run the other way?
  bool reverse = false;
  if (alignment && len > 0) {
    Eigen::Vector3d q;
    double c0 = 0, c1 = 0;
    if (alignment->Intersect(FrameAt(line, 0.25 * len, 0.0), options.fit.search_radius_m, &q, &c0) &&
        alignment->Intersect(FrameAt(line, 0.75 * len, 0.0), options.fit.search_radius_m, &q, &c1)) {
      reverse = c1 < c0;
    }
  }
  std::vector<Eigen::Vector3d> centres;
  if (options.axis_from_profiles && len > 2.0 * options.axis_spacing_m) {
    // From 1 m inside the ends (the slabs there reach past the scanned tunnel).
    const double lo = std::min(1.0, 0.25 * len), hi = len - lo;
    const int n = std::max(2, static_cast<int>(std::ceil((hi - lo) / options.axis_spacing_m)));
    std::vector<std::optional<Eigen::Vector3d>> found(static_cast<std::size_t>(n) + 1);
    geometry::PointIndex index(points);
    progress.Start("axis from profiles", static_cast<std::uint64_t>(n) + 1);
    core::ParallelFor(0, n + 1, [&](std::int64_t i) {
      const double s = lo + (hi - lo) * static_cast<double>(i) / n;
      const SectionFrame f = FrameAt(line, s, 0.0);
      const auto pts = SlabPoints(points, index, f, options.fit);
      if (pts.points.size() >= static_cast<std::size_t>(options.fit.min_points)) {
        try {
          const Profile p = FitProfile(f, pts.points, options.fit, false, pts.along_m);
          Eigen::Vector2d lo2 = p.curve.front(), hi2 = p.curve.front();
          for (const auto& c : p.curve) {
            lo2 = lo2.cwiseMin(c);
            hi2 = hi2.cwiseMax(c);
          }
          found[static_cast<std::size_t>(i)] = f.ToLocal(0.5 * (lo2 + hi2));
        } catch (const Error&) {
          // A section that does not fit gives no centre.
        }
      }
      progress.Advance();
    });
    progress.Finish();
    std::vector<double> at;
    for (int i = 0; i <= n; ++i) {
      if (found[static_cast<std::size_t>(i)]) {
        centres.push_back(*found[static_cast<std::size_t>(i)]);
        at.push_back(lo + (hi - lo) * static_cast<double>(i) / n);
      }
    }
    if (centres.size() >= 3) {
      // The ends: the line's end points moved by the offset of the nearest centre.
      centres.insert(centres.begin(), line.Point(0.0) + (centres.front() - line.Point(at.front())));
      centres.push_back(line.Point(len) + (centres.back() - line.Point(at.back())));
    } else {
      centres.clear();
    }
  }
  if (centres.empty()) {
    if (!reverse) return;
    const auto& samples = line.samples();
    for (std::size_t i = 0; i < samples.size(); i += 10) centres.push_back(samples[i]);
    if (centres.back() != samples.back()) centres.push_back(samples.back());
    std::reverse(centres.begin(), centres.end());
    result->centreline.centreline = Centreline::FromPolyline(centres);
    return;
  }
  if (reverse) std::reverse(centres.begin(), centres.end());
  result->centreline.centreline = SmoothCentreline(centres, options.centreline);
  result->centreline.centres = centres;
  result->axis_from_profiles = true;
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
  for (const auto& [c, name] : {std::pair{&cloud, &source}, std::pair{cloud_b, &source_b}}) {
    if (c && !c->empty()) c->Validate(*name);
  }
  // The same two passes as the streamed run, over the cloud in memory.
  const detail::ChunkSource a = [&](const std::function<void(const io::PointCloud&)>& fn) { fn(cloud); };
  const detail::ChunkSource b = [&](const std::function<void(const io::PointCloud&)>& fn) { fn(*cloud_b); };
  return detail::RunProfilesChunks(a, source, cloud_b ? &b : nullptr, source_b, options, progress);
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
                     {"start_chainage_m", options.sections.start_chainage_m},
                     {"axis_from_profiles", result.axis_from_profiles}};
  nlohmann::json sections = nlohmann::json::array();
  std::vector<double> raw, filtered;
  double outliers = 0, points = 0;
  for (const auto& s : result.sections) {
    const Profile& p = s.profile;
    nlohmann::json e;
    e["chainage_m"] = p.frame.chainage_m;
    if (s.alignment_chainage_m) e["alignment_chainage_m"] = *s.alignment_chainage_m;
    e["curvature"] = p.frame.curvature;
    const Eigen::Vector3d o = p.frame.origin + c.origin;
    e["origin"] = {o.x(), o.y(), o.z()};
    e["normal"] = {p.frame.normal.x(), p.frame.normal.y(), p.frame.normal.z()};
    e["points"] = p.point_count;
    e["closed"] = p.closed;
    if (!p.closed) {
      e["gap"] = {{"from_deg", p.gap_from_deg}, {"to_deg", p.gap_to_deg}, {"chord_m", p.gap_chord_m}};
    }
    nlohmann::json unseen = nlohmann::json::array();
    for (const UnseenArc& u : p.unseen) {
      unseen.push_back({{"from_deg", u.from_deg}, {"to_deg", u.to_deg}, {"length_m", u.length_m}});
    }
    e["unseen"] = unseen;
    e["unseen_share"] = p.unseen_share;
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
                     {"over_area_unseen_m2", d.over_area_unseen_m2},
                     {"under_area_unseen_m2", d.under_area_unseen_m2},
                     {"over_area_se_m2", d.over_area_se_m2},
                     {"under_area_se_m2", d.under_area_se_m2},
                     {"origin", {d.design_origin.x(), d.design_origin.y()}}};
    }
    if (s.deformation) {
      const auto& d = *s.deformation;
      e["deformation"] = {{"width_change_m", d.width_change_m},
                          {"height_change_m", d.height_change_m},
                          {"horizontal_convergence_m", Num(d.horizontal_convergence_m)},
                          {"vertical_convergence_m", Num(d.vertical_convergence_m)},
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
           "width_change_m,height_change_m,horizontal_convergence_m,vertical_convergence_m,"
           "alignment_chainage_m,unseen_share,over_area_unseen_m2,under_area_unseen_m2,"
           "over_area_se_m2,under_area_se_m2\n";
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
        out << Fmt(s.deformation->width_change_m, 5) << ',' << Fmt(s.deformation->height_change_m, 5) << ','
            << Fmt(s.deformation->horizontal_convergence_m, 5) << ','
            << Fmt(s.deformation->vertical_convergence_m, 5);
      } else {
        out << ",,,";
      }
      out << ',';
      if (s.alignment_chainage_m) out << Fmt(*s.alignment_chainage_m, 3);
      out << ',' << Fmt(p.unseen_share, 5) << ',';
      if (s.design) {
        out << Fmt(s.design->over_area_unseen_m2, 6) << ',' << Fmt(s.design->under_area_unseen_m2, 6) << ','
            << Fmt(s.design->over_area_se_m2, 6) << ',' << Fmt(s.design->under_area_se_m2, 6);
      } else {
        out << ",,,";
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

// Minimal ASCII DXF R12 (AC1009): HEADER with $ACADVER, an LTYPE table (CONTINUOUS, DASHED), a
// LAYER table, and 3D POLYLINE entities (group 70 flag 8 = 3D polyline, +1 closed) with VERTEX
// records (flag 32) and SEQEND.
struct DxfLayer {
  std::string name;
  int colour;  // AutoCAD colour index
  std::string linetype = "CONTINUOUS";
};

class Dxf {
 public:
  explicit Dxf(std::ostream& out) : out_(out) {}
  void Begin(const std::vector<DxfLayer>& layers) {
    G(0, "SECTION"); G(2, "HEADER"); G(9, "$ACADVER"); G(1, "AC1009"); G(0, "ENDSEC");
    G(0, "SECTION"); G(2, "TABLES");
    // Dashes of 0.1 m with 0.05 m gaps (drawing units are metres).
    G(0, "TABLE"); G(2, "LTYPE"); G(70, "2");
    G(0, "LTYPE"); G(2, "CONTINUOUS"); G(70, "0"); G(3, "Solid line"); G(72, "65"); G(73, "0"); G(40, "0.0");
    G(0, "LTYPE"); G(2, "DASHED"); G(70, "0"); G(3, "__ __ __"); G(72, "65"); G(73, "2"); G(40, "0.15");
    G(49, "0.1"); G(49, "-0.05");
    G(0, "ENDTAB");
    G(0, "TABLE"); G(2, "LAYER"); G(70, std::to_string(layers.size()));
    for (const auto& layer : layers) {
      G(0, "LAYER"); G(2, layer.name); G(70, "0"); G(62, std::to_string(layer.colour)); G(6, layer.linetype);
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

// The runs of consecutive curve samples that lie on one of the profile's unseen arcs (polar
// angle about its centre), each with the samples either side so that the pieces reach the arc's
// ends; a closed curve's run may wrap past its last sample.
std::vector<std::vector<Eigen::Vector2d>> UnseenPieces(const Profile& profile) {
  const auto& curve = profile.curve;
  const std::size_t m = curve.size();
  std::vector<std::vector<Eigen::Vector2d>> pieces;
  if (m < 2 || profile.unseen.empty()) return pieces;
  std::vector<char> on(m, 0);
  for (std::size_t i = 0; i < m; ++i) {
    const double deg = PolarDeg(curve[i], profile.centre);
    for (const UnseenArc& u : profile.unseen) on[i] = on[i] || OnArc(deg, u.from_deg, u.to_deg);
  }
  if (std::all_of(on.begin(), on.end(), [](char c) { return c != 0; })) {
    pieces.emplace_back(curve.begin(), curve.end());
    return pieces;
  }
  // Start where a run cannot continue from before: after a sample that is not on an arc (an open
  // curve does not wrap, so it starts at its first sample).
  std::size_t start = 0;
  if (profile.closed) {
    while (on[start]) ++start;
  }
  std::vector<Eigen::Vector2d> piece;
  for (std::size_t k = 0; k < m; ++k) {
    const std::size_t i = (start + k) % m;
    if (on[i]) {
      if (piece.empty() && (profile.closed || i > 0)) piece.push_back(curve[(i + m - 1) % m]);
      piece.push_back(curve[i]);
      continue;
    }
    if (!piece.empty()) {
      piece.push_back(curve[i]);
      pieces.push_back(std::move(piece));
      piece.clear();
    }
  }
  if (!piece.empty()) pieces.push_back(std::move(piece));
  return pieces;
}

}  // namespace

void WriteProfilesDxf(const std::filesystem::path& path, const ProfilesResult& result) {
  core::WriteFileAtomically(path, [&](std::ostream& out) {
    Dxf dxf(out);
    dxf.Begin({{"CENTRELINE", 1}, {"PROFILE", 5}, {"DESIGN", 3}, {"UNSEEN", 6, "DASHED"}});
    std::vector<Eigen::Vector3d> cl;
    for (const auto& p : result.centreline.centreline.samples()) cl.push_back(p + result.cloud.origin);
    dxf.Polyline("CENTRELINE", cl, false);
    const auto to_world = [&](const Profile& profile, const std::vector<Eigen::Vector2d>& section_points) {
      std::vector<Eigen::Vector3d> pts;
      for (const auto& q : section_points) pts.push_back(profile.frame.ToLocal(q) + result.cloud.origin);
      return pts;
    };
    for (const auto& s : result.sections) {
      dxf.Polyline("PROFILE", to_world(s.profile, s.profile.curve), s.profile.closed);
      // Over the profile, the arcs no point sees (the spline interpolates there).
      for (const auto& piece : UnseenPieces(s.profile)) dxf.Polyline("UNSEEN", to_world(s.profile, piece), false);
      if (s.design) dxf.Polyline("DESIGN", to_world(s.profile, s.design->design_polygon), true);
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

namespace {

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// Column of the first header name in `names`, or -1.
int FindColumn(const std::vector<std::string>& header, std::initializer_list<const char*> names) {
  for (const char* n : names) {
    for (std::size_t i = 0; i < header.size(); ++i) {
      if (header[i] == n) return static_cast<int>(i);
    }
  }
  return -1;
}

}  // namespace

Polyline3d ReadPolyline3d(const std::filesystem::path& path) {
  Polyline3d out;
  if (path.extension() == ".ply" || path.extension() == ".las") {
    const io::PointCloud c = io::ReadPointCloud(path);
    for (const auto& p : c.positions) out.points.push_back(p + c.origin);
    if (const auto* f = c.FindField("chainage")) out.chainages = f->values;
    if (out.points.size() < 2) throw Error(path.string() + ": a polyline needs at least 2 points");
    return out;
  }
  std::vector<std::string> header;
  int cx = 0, cy = 1, cz = 2, cs = -1;
  std::size_t columns = 0;
  const io::TextTableFormat format{", ;\t", true, true};
  for (const auto& row : io::ReadTextTable(path, format, "polyline")) {
    const int no = row.line;
    const auto& tokens = row.fields;
    std::vector<double> v;
    bool numeric = true;
    for (const auto& tok : tokens) {
      double x = 0;
      if (!io::ParseTableNumber(tok, &x)) {
        numeric = false;
        break;
      }
      v.push_back(x);
    }
    if (!numeric) {
      if (!out.points.empty() || !header.empty()) {
        throw Error(path.string() + ":" + std::to_string(no) + ": not numbers");
      }
      // The header names the columns: x,y,z (or easting,northing,elevation) and optionally the
      // chainage (chainage, chainage_m, station, s, s_m); other columns are ignored.
      for (const auto& t : tokens) header.push_back(Lower(t));
      cx = FindColumn(header, {"x", "x_m", "easting", "e"});
      cy = FindColumn(header, {"y", "y_m", "northing", "n"});
      cz = FindColumn(header, {"z", "z_m", "elevation", "height", "elev"});
      cs = FindColumn(header, {"chainage_m", "chainage", "station", "station_m", "s_m", "s"});
      for (const auto& [col, name] : {std::pair{cx, "x"}, std::pair{cy, "y"}, std::pair{cz, "z"}}) {
        if (col < 0) {
          std::string names;
          for (const auto& t : tokens) names += (names.empty() ? "" : ",") + t;
          throw Error(path.string() + ":" + std::to_string(no) + ": no column '" + name +
                      "' in the header '" + names + "' (name the columns x,y,z)");
        }
      }
      columns = header.size();
      continue;
    }
    if (header.empty()) {
      // No header: exactly "x y z"; more columns are ambiguous.
      if (v.size() != 3) {
        throw Error(path.string() + ":" + std::to_string(no) + ": " + std::to_string(v.size()) +
                    " columns and no header line; give 'x y z' or a header naming x,y,z");
      }
      columns = 3;
    }
    if (v.size() != columns) {
      throw Error(path.string() + ":" + std::to_string(no) + ": " + std::to_string(v.size()) +
                  " columns, the header has " + std::to_string(columns));
    }
    const Eigen::Vector3d p(v[static_cast<std::size_t>(cx)], v[static_cast<std::size_t>(cy)],
                            v[static_cast<std::size_t>(cz)]);
    if (!p.allFinite()) throw Error(path.string() + ":" + std::to_string(no) + ": not finite");
    out.points.push_back(p);
    if (cs >= 0) {
      const double c = v[static_cast<std::size_t>(cs)];
      if (!std::isfinite(c)) throw Error(path.string() + ":" + std::to_string(no) + ": chainage not finite");
      if (!out.chainages.empty() && !(c > out.chainages.back())) {
        throw Error(path.string() + ":" + std::to_string(no) + ": chainage " + Fmt(c, 3) +
                    " does not increase");
      }
      out.chainages.push_back(c);
    }
  }
  if (out.points.size() < 2) throw Error(path.string() + ": a polyline needs at least 2 points");
  return out;
}

}  // namespace tk::tunnel
