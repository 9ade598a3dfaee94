#include "tk/report/report_page.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <optional>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "tk/core/error.hpp"
#include "tk/io/ply.hpp"
#include "tk/report/figures.hpp"
#include "tk/report/html.hpp"

namespace tk::report {
namespace fs = std::filesystem;
using nlohmann::json;

bool ReportPageOptions::Check(std::string* why) const {
  if (kind != "auto" && kind != "face" && kind != "tunnel" && kind != "roadway") {
    *why = "--kind must be auto, face, tunnel or roadway (got '" + kind + "')";
    return false;
  }
  if (max_view_faces < 1) {
    *why = "--max-view-faces must be at least 1";
    return false;
  }
  return true;
}

namespace {

constexpr const char* kNotReported = "not reported";

// ------------------------------------------------------------------ the reports in the folder

struct StepReport {
  fs::path path;
  json doc;
};

std::map<std::string, StepReport> FindReports(const fs::path& folder,
                                              std::vector<std::string>* warnings) {
  std::vector<fs::path> files;
  for (auto it = fs::recursive_directory_iterator(folder); it != fs::recursive_directory_iterator();
       ++it) {
    if (it.depth() > 2) it.disable_recursion_pending();
    if (it->is_regular_file() && it->path().extension() == ".json") files.push_back(it->path());
  }
  std::sort(files.begin(), files.end());
  std::map<std::string, StepReport> reports;
  for (const auto& path : files) {
    std::ifstream in(path);
    json doc;
    try {
      doc = json::parse(in);
    } catch (const json::exception& e) {
      throw tk::Error(path.string() + ": not valid JSON (" + e.what() + ")");
    }
    if (!doc.is_object() || !doc.contains("tool") || !doc["tool"].is_string() ||
        !doc.contains("schema_version")) {
      continue;  // a data file (joint_sets.json, a config), not a run report
    }
    std::string tool = doc["tool"];
    if (tool == "report") continue;
    // A step's data output may carry its tool name too (traces -o traces_found.json beside the
    // run report): the run report (inputs, outputs, stages) takes the tool's name, the data file
    // is kept under its file name.
    auto is_run_report = [](const json& d) {
      return d.contains("outputs") && d["outputs"].is_array() && d.contains("stages") &&
             d["stages"].is_array();
    };
    if (reports.count(tool) && is_run_report(doc) && !is_run_report(reports[tool].doc)) {
      const std::string alt = tool + ":" + reports[tool].path.stem().string();
      if (!reports.count(alt)) reports[alt] = std::move(reports[tool]);
      reports[tool] = {path, std::move(doc)};
      continue;
    }
    // Tools with subcommands (fuse calibrate / fuse segment, segment predict) are told apart by
    // the report's file name when the tool name repeats.
    if (reports.count(tool)) {
      const std::string alt = tool + ":" + path.stem().string();
      if (reports.count(alt)) {
        warnings->push_back("two '" + tool + "' reports named " + path.filename().string() +
                            "; using " + reports[alt].path.string());
        continue;
      }
      tool = alt;
    }
    reports[tool] = {path, std::move(doc)};
  }
  return reports;
}

// ------------------------------------------------------------------ formatting

std::string Fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

std::string Number(double v) {
  if (!std::isfinite(v)) return "n/a";
  if (v == std::floor(v) && std::fabs(v) < 1e15) return Fixed(v, 0);
  char buf[64];
  const double a = std::fabs(v);
  if (a >= 1e5 || a < 1e-3) {
    std::snprintf(buf, sizeof buf, "%.3e", v);
  } else {
    std::snprintf(buf, sizeof buf, "%.4g", v);
  }
  return buf;
}

std::string JsonScalarText(const json& v) {
  if (v.is_null()) return "n/a";
  if (v.is_boolean()) return v.get<bool>() ? "yes" : "no";
  if (v.is_number()) return Number(v.get<double>());
  if (v.is_string()) return v.get<std::string>();
  return v.dump();
}

enum class Unit { kPlain, kShare, kMetres, kMillimetres, kDegrees, kPixels, kSquareMetres, kCount };

std::string FormatValue(const json& v, Unit unit) {
  if (!v.is_number()) return JsonScalarText(v);
  const double x = v.get<double>();
  if (!std::isfinite(x)) return "n/a";
  switch (unit) {
    case Unit::kShare: return Fixed(100 * x, 1) + " %";
    case Unit::kMetres: return Number(x) + " m";
    case Unit::kMillimetres: return Fixed(1000 * x, 1) + " mm";
    case Unit::kDegrees: return Fixed(x, 1) + "°";
    case Unit::kPixels: return Fixed(x, 3) + " px";
    case Unit::kSquareMetres: return Number(x) + " m²";
    case Unit::kCount: return Fixed(x, 0);
    case Unit::kPlain: break;
  }
  return Number(x);
}

// First of the JSON pointers (into results) that exists.
const json* Lookup(const json& results, const std::vector<std::string>& pointers) {
  for (const auto& p : pointers) {
    try {
      const json::json_pointer ptr(p);
      if (results.contains(ptr)) return &results.at(ptr);
    } catch (const json::exception&) {
    }
  }
  return nullptr;
}

struct Spec {
  std::string label;
  std::vector<std::string> pointers;
  Unit unit = Unit::kPlain;
};

void AddHighlights(const json& results, const std::string& prefix, const std::vector<Spec>& specs,
                   std::vector<Highlight>* out) {
  for (const auto& s : specs) {
    const json* v = Lookup(results, s.pointers);
    std::string text = kNotReported;
    if (v && v->is_array()) {
      text = std::to_string(v->size());
    } else if (v) {
      text = FormatValue(*v, s.unit);
    }
    out->push_back({prefix.empty() ? s.label : prefix + ": " + s.label, text});
  }
}

// A JSON value as nested HTML: objects as two-column tables, arrays of objects as tables with
// one column per key (at most `max_rows` rows, evenly sampled), long number arrays summarised.
std::string JsonHtml(const json& v, int depth, std::size_t max_rows = 40);

std::string ArrayOfObjectsHtml(const json& a, int depth, std::size_t max_rows) {
  std::vector<std::string> keys;
  std::set<std::string> seen;
  for (const auto& e : a) {
    for (auto it = e.begin(); it != e.end(); ++it) {
      if (seen.insert(it.key()).second) keys.push_back(it.key());
    }
  }
  std::ostringstream h;
  h << "<table class=\"tk-rows\"><tr>";
  for (const auto& k : keys) h << "<th>" << HtmlEscape(k) << "</th>";
  h << "</tr>";
  const std::size_t n = a.size();
  const std::size_t rows = std::min(n, max_rows);
  for (std::size_t r = 0; r < rows; ++r) {
    const std::size_t i = rows == n ? r : r * (n - 1) / std::max<std::size_t>(1, rows - 1);
    h << "<tr>";
    for (const auto& k : keys) {
      h << "<td>";
      if (a[i].contains(k)) {
        h << JsonHtml(a[i][k], depth + 1, 6);
      } else {
        h << "&ndash;";
      }
      h << "</td>";
    }
    h << "</tr>";
  }
  h << "</table>";
  if (rows < n) h << "<p class=\"tk-note\">" << rows << " of " << n << " rows, evenly sampled</p>";
  return h.str();
}

std::string JsonHtml(const json& v, int depth, std::size_t max_rows) {
  if (v.is_object()) {
    if (v.empty()) return "{}";
    std::ostringstream h;
    h << "<table class=\"tk-kv\">";
    for (auto it = v.begin(); it != v.end(); ++it) {
      h << "<tr><th>" << HtmlEscape(it.key()) << "</th><td>" << JsonHtml(it.value(), depth + 1)
        << "</td></tr>";
    }
    h << "</table>";
    return h.str();
  }
  if (v.is_array()) {
    if (v.empty()) return "(none)";
    const bool objects = std::all_of(v.begin(), v.end(), [](const json& e) { return e.is_object(); });
    if (objects && depth < 4) return ArrayOfObjectsHtml(v, depth, max_rows);
    const bool numbers = std::all_of(v.begin(), v.end(), [](const json& e) { return e.is_number(); });
    if (numbers && v.size() > 8) {
      double lo = INFINITY, hi = -INFINITY;
      for (const auto& e : v) {
        lo = std::min(lo, e.get<double>());
        hi = std::max(hi, e.get<double>());
      }
      return std::to_string(v.size()) + " values, " + Number(lo) + " to " + Number(hi);
    }
    std::string s;
    for (std::size_t i = 0; i < v.size() && i < 12; ++i) {
      s += (i ? ", " : "") + (v[i].is_primitive() ? HtmlEscape(JsonScalarText(v[i]))
                                                  : JsonHtml(v[i], depth + 1, 6));
    }
    if (v.size() > 12) s += ", &hellip; (" + std::to_string(v.size()) + ")";
    return s;
  }
  return HtmlEscape(JsonScalarText(v));
}

// ------------------------------------------------------------------ figures

bool IsPicture(const fs::path& p) {
  std::string e = p.extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return std::tolower(c); });
  return e == ".png" || e == ".jpg" || e == ".jpeg";
}

// A path a report lists as an output was written relative to the directory the tool ran in; find
// it as given, under the folder, or by its name beside the report.
std::optional<fs::path> Resolve(const std::string& listed, const fs::path& folder,
                                const fs::path& report_dir) {
  const fs::path p(listed);
  for (const fs::path& c : {p, folder / p, report_dir / p.filename(), folder / p.filename()}) {
    std::error_code ec;
    if (fs::exists(c, ec)) return c;
  }
  return std::nullopt;
}

std::vector<fs::path> Outputs(const StepReport& r, const fs::path& folder) {
  std::vector<fs::path> out;
  if (!r.doc.contains("outputs") || !r.doc["outputs"].is_array()) return out;
  for (const auto& o : r.doc["outputs"]) {
    std::string p;
    if (o.is_string()) p = o.get<std::string>();
    else if (o.is_object() && o.contains("path") && o["path"].is_string()) p = o["path"];
    if (p.empty()) continue;
    if (auto found = Resolve(p, folder, r.path.parent_path())) out.push_back(*found);
  }
  return out;
}

std::vector<fs::path> Figures(const StepReport& r, const fs::path& folder, std::size_t limit) {
  std::vector<fs::path> figs;
  for (const auto& o : Outputs(r, folder)) {
    if (fs::is_directory(o)) {
      std::vector<fs::path> inside;
      for (const auto& e : fs::directory_iterator(o)) {
        if (e.is_regular_file() && IsPicture(e.path())) inside.push_back(e.path());
      }
      std::sort(inside.begin(), inside.end());
      figs.insert(figs.end(), inside.begin(), inside.end());
    } else if (IsPicture(o)) {
      figs.push_back(o);
    }
  }
  if (figs.size() > limit) {
    // Keep the overview figures (whose names do not end in a number) and sample the rest.
    std::vector<fs::path> overview, numbered;
    for (const auto& f : figs) {
      const std::string stem = f.stem().string();
      (!stem.empty() && std::isdigit(static_cast<unsigned char>(stem.back())) ? numbered : overview)
          .push_back(f);
    }
    std::vector<fs::path> kept(overview.begin(),
                               overview.begin() + std::min(overview.size(), limit));
    const std::size_t room = limit - kept.size();
    for (std::size_t i = 0; i < room && !numbered.empty(); ++i) {
      kept.push_back(numbered[i * (numbered.size() - 1) / std::max<std::size_t>(1, room - 1)]);
    }
    figs = kept;
  }
  return figs;
}

std::optional<fs::path> OutputWithExtension(const StepReport& r, const fs::path& folder,
                                            const std::string& ext) {
  for (const auto& o : Outputs(r, folder)) {
    if (o.extension() == ext && fs::is_regular_file(o)) return o;
  }
  return std::nullopt;
}

// ------------------------------------------------------------------ OBJ (meshes and polylines)

struct ObjData {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Eigen::Vector3i> faces;
  std::vector<std::vector<Eigen::Vector3d>> lines;
};

ObjData ReadObj(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw tk::Error("cannot open '" + path.string() + "'");
  ObjData obj;
  std::string line;
  std::size_t number = 0;
  auto index = [&](const std::string& token) {
    const long i = std::stol(token.substr(0, token.find('/')));
    const long n = static_cast<long>(obj.vertices.size());
    const long k = i < 0 ? n + i : i - 1;
    if (k < 0 || k >= n) {
      throw tk::Error(path.string() + ":" + std::to_string(number) + ": vertex index " + token +
                      " out of range");
    }
    return static_cast<int>(k);
  };
  while (std::getline(in, line)) {
    ++number;
    std::istringstream s(line);
    std::string tag;
    s >> tag;
    try {
      if (tag == "v") {
        Eigen::Vector3d p;
        if (!(s >> p.x() >> p.y() >> p.z())) {
          throw tk::Error(path.string() + ":" + std::to_string(number) + ": bad vertex");
        }
        obj.vertices.push_back(p);
      } else if (tag == "f") {
        std::vector<int> ids;
        for (std::string t; s >> t;) ids.push_back(index(t));
        for (std::size_t k = 2; k < ids.size(); ++k) obj.faces.emplace_back(ids[0], ids[k - 1], ids[k]);
      } else if (tag == "l") {
        std::vector<Eigen::Vector3d> pl;
        for (std::string t; s >> t;) pl.push_back(obj.vertices[index(t)]);
        if (pl.size() >= 2) obj.lines.push_back(std::move(pl));
      }
    } catch (const std::logic_error&) {
      throw tk::Error(path.string() + ":" + std::to_string(number) + ": not an OBJ record");
    }
  }
  return obj;
}

// ------------------------------------------------------------------ sections

struct Context {
  fs::path folder;
  const ReportPageOptions* options;
  std::map<std::string, StepReport> reports;
  ReportPage* page;

  // Every report of `tool`, including those told apart by file name ("fuse:fuse-segment").
  std::vector<std::string> All(const std::string& tool) const {
    std::vector<std::string> names;
    for (const auto& [name, r] : reports) {
      if (name == tool || name.rfind(tool + ":", 0) == 0) names.push_back(name);
    }
    return names;
  }
  const StepReport* Find(const std::string& tool) const {
    auto it = reports.find(tool);
    return it == reports.end() ? nullptr : &it->second;
  }
  const json& Results(const StepReport& r) const {
    static const json kEmpty = json::object();
    return r.doc.contains("results") && r.doc["results"].is_object() ? r.doc["results"] : kEmpty;
  }
};

void AllResults(const Context& ctx, const Section& s, std::ostringstream* h) {
  for (const auto& tool : s.tools) {
    const StepReport* r = ctx.Find(tool);
    if (!r) continue;
    *h << "<details><summary>all numbers of <code>" << HtmlEscape(tool) << "</code> ("
       << HtmlEscape(r->path.filename().string()) << ")</summary>"
       << JsonHtml(ctx.Results(*r), 0) << "</details>\n";
  }
}

Section Begin(const Context& ctx, std::string id, std::string title,
              std::vector<std::string> tools) {
  Section s;
  s.id = std::move(id);
  s.title = std::move(title);
  // The section's steps: every report of its tools (a tool with subcommands may have several).
  for (const auto& t : tools) {
    const auto names = ctx.All(t);
    s.run = s.run || !names.empty();
    s.tools.push_back(t);
    for (const auto& n : names) {
      if (n != t) s.tools.push_back(n);
    }
  }
  return s;
}

void AddFigures(const Context& ctx, const std::string& tool, Section* s) {
  if (const StepReport* r = ctx.Find(tool)) {
    for (const auto& f : Figures(*r, ctx.folder, ctx.options->max_figures_per_section)) {
      s->figures.push_back(f);
    }
  }
}

// A section: its steps (Begin), the body `fill` writes, then every number of its steps, folded.
template <class Fill>
Section MakeSection(const Context& ctx, std::string id, std::string title, std::vector<std::string> tools,
                    Fill fill) {
  Section s = Begin(ctx, std::move(id), std::move(title), std::move(tools));
  std::ostringstream h;
  fill(s, h);
  AllResults(ctx, s, &h);
  s.html = h.str();
  return s;
}

Section Reconstruction(const Context& ctx) {
  return MakeSection(ctx, "reconstruction", "Reconstruction from the photos",
                     {"enhance", "match", "sfm", "densify", "poisson"},
                     [&](Section& s, std::ostringstream&) {
    if (const auto* r = ctx.Find("match")) {
      AddHighlights(ctx.Results(*r), "match",
                    {{"images", {"/images", "/num_images"}},
                     {"verified pairs", {"/verified_pairs", "/pairs"}},
                     {"inliers", {"/inliers", "/total_inliers"}, Unit::kCount}},
                    &s.highlights);
    }
    if (const auto* r = ctx.Find("sfm")) {
      AddHighlights(ctx.Results(*r), "sfm",
                    {{"images registered", {"/models/0/images_registered"}, Unit::kCount},
                     {"3D points", {"/points3D"}, Unit::kCount},
                     {"mean reprojection error", {"/mean_reprojection_error_px"}, Unit::kPixels},
                     {"frame", {"/frame"}}},
                    &s.highlights);
      AddFigures(ctx, "sfm", &s);
    }
    if (const auto* r = ctx.Find("densify")) {
      AddHighlights(ctx.Results(*r), "densify",
                    {{"points", {"/points", "/num_points", "/output_points"}, Unit::kCount},
                     {"accuracy (median)", {"/truth/accuracy_median", "/truth/accuracy_m", "/accuracy_m"},
                      Unit::kMillimetres},
                     {"completeness", {"/truth/completeness", "/completeness"}, Unit::kShare},
                     {"completeness (observable surface)", {"/truth_observable/completeness"},
                      Unit::kShare}},
                    &s.highlights);
      AddFigures(ctx, "densify", &s);
    }
    if (const auto* r = ctx.Find("poisson")) {
      AddHighlights(ctx.Results(*r), "poisson",
                    {{"vertices", {"/vertices", "/mesh/vertices"}, Unit::kCount},
                     {"faces", {"/faces", "/mesh/faces", "/triangles"}, Unit::kCount}},
                    &s.highlights);
    }
  });
}

Section Flatness(const Context& ctx) {
  return MakeSection(ctx, "flatness", "Flatness classes", {"curvature"},
                     [&](Section& s, std::ostringstream& h) {
    if (const auto* r = ctx.Find("curvature")) {
      const json& res = ctx.Results(*r);
      AddHighlights(res, "",
                    {{"measure", {"/measure"}},
                     {"high-curvature area share", {"/high_curvature_ratio"}, Unit::kShare},
                     {"mean curvature", {"/statistics/mean"}},
                     {"faces", {"/faces"}, Unit::kCount}},
                    &s.highlights);
      if (res.contains("classes") && res["classes"].is_array()) {
        h << "<table class=\"tk-rows\"><tr><th>class</th><th>from</th><th>to</th><th>area share</th>"
             "</tr>";
        for (const auto& c : res["classes"]) {
          h << "<tr><td>" << HtmlEscape(JsonScalarText(c.value("name", json("?")))) << "</td><td>"
            << HtmlEscape(JsonScalarText(c.value("lower", json(nullptr)))) << "</td><td>"
            << HtmlEscape(JsonScalarText(c.value("upper", json(nullptr)))) << "</td><td>"
            << HtmlEscape(c.contains("share") ? FormatValue(c["share"], Unit::kShare) : kNotReported)
            << "</td></tr>";
        }
        h << "</table>\n";
      }
      AddFigures(ctx, "curvature", &s);
    }
  });
}

Section Sets(const Context& ctx) {
  return MakeSection(ctx, "sets", "Discontinuity sets", {"structplanes"},
                     [&](Section& s, std::ostringstream& h) {
    if (const auto* r = ctx.Find("structplanes")) {
      const json& res = ctx.Results(*r);
      AddHighlights(res, "",
                    {{"sets", {"/sets"}},
                     {"angles", {"/angles"}},
                     {"analysed area", {"/total_area_m2"}, Unit::kSquareMetres},
                     {"unassigned area", {"/noise_area_share"}, Unit::kShare}},
                    &s.highlights);
      if (res.contains("sets") && res["sets"].is_array()) {
        h << "<table class=\"tk-rows\"><tr><th>set</th><th>dip / dip direction</th><th>Fisher k</th>"
             "<th>area share</th><th>zone</th></tr>";
        for (const auto& st : res["sets"]) {
          const json id = st.value("id", json(nullptr));
          h << "<tr><td>"
            << (id.is_number_integer() ? "S" + std::to_string(id.get<int>() + 1) : std::string("?"))
            << "</td><td>"
            << HtmlEscape(FormatValue(st.value("dip_deg", json(nullptr)), Unit::kDegrees)) << " / "
            << HtmlEscape(FormatValue(st.value("dip_direction_deg", json(nullptr)), Unit::kDegrees))
            << "</td><td>" << HtmlEscape(JsonScalarText(st.value("fisher_k", json(nullptr))))
            << "</td><td>" << HtmlEscape(FormatValue(st.value("area_share", json(nullptr)), Unit::kShare))
            << "</td><td>" << HtmlEscape(JsonScalarText(st.value("vertical_zone", json(""))))
            << " " << HtmlEscape(JsonScalarText(st.value("horizontal_zone", json("")))) << "</td></tr>";
        }
        h << "</table>\n";
      }
      AddFigures(ctx, "structplanes", &s);
    }
  });
}

Section Traces(const Context& ctx) {
  return MakeSection(ctx, "traces", "Structural traces", {"traces"},
                     [&](Section& s, std::ostringstream&) {
    if (const auto* r = ctx.Find("traces")) {
      AddHighlights(ctx.Results(*r), "",
                    {{"traces", {"/count"}, Unit::kCount},
                     {"total length", {"/total_length_m"}, Unit::kMetres},
                     {"mean length", {"/mean_length_m"}, Unit::kMetres},
                     {"density (length / projected area)", {"/density_m_per_m2"}},
                     {"share 0.1-0.9 m", {"/share_0p1_to_0p9_m"}, Unit::kShare},
                     {"share over 1 m", {"/share_over_1_m"}, Unit::kShare},
                     {"recall against the truth", {"/truth/recall"}, Unit::kShare},
                     {"precision against the truth", {"/truth/precision"}, Unit::kShare}},
                    &s.highlights);
      AddFigures(ctx, "traces", &s);
    }
  });
}

Section Blasting(const Context& ctx) {
  return MakeSection(ctx, "blasting", "Rule decisions and the adjusted design", {"blastrules"},
                     [&](Section& s, std::ostringstream& h) {
    if (const auto* r = ctx.Find("blastrules")) {
      const json& res = ctx.Results(*r);
      AddHighlights(res, "",
                    {{"rules fired", {"/fired_count"}, Unit::kCount},
                     {"rules evaluated", {"/evaluated"}},
                     {"holes before", {"/hole_counts/total/before"}, Unit::kCount},
                     {"holes after", {"/hole_counts/total/after"}, Unit::kCount},
                     {"total charge before [kg]", {"/total_charge_before_kg"}},
                     {"total charge after [kg]", {"/total_charge_after_kg"}}},
                    &s.highlights);
      // The rules that fired (evidence, the numbers that made them fire, the change) and the hole
      // counts are the point of the section: shown in full, not folded.
      if (res.contains("fired")) h << "<h3>Rules that fired</h3>" << JsonHtml(res["fired"], 0, 100) << "\n";
      if (res.contains("hole_counts")) h << "<h3>Holes by type</h3>" << JsonHtml(res["hole_counts"], 0) << "\n";
      AddFigures(ctx, "blastrules", &s);
      for (const auto& o : Outputs(*r, ctx.folder)) {
        if (o.extension() == ".html" || o.extension() == ".md" ||
            (o.extension() == ".json" && o.stem() != r->path.stem())) {
          h << "<p>" << HtmlEscape(o.extension() == ".json" ? "Adjusted design" : "Rule report")
            << ": <a href=\"" << HtmlEscape(fs::relative(o, ctx.folder).string()) << "\">"
            << HtmlEscape(o.filename().string()) << "</a></p>";
        }
      }
    }
  });
}

Section Segmentation(const Context& ctx) {
  return MakeSection(ctx, "segmentation", "Wall / object segmentation", {"segment"},
                     [&](Section& s, std::ostringstream&) {
    for (const auto& tool : s.tools) {
      if (const auto* r = ctx.Find(tool)) {
        AddHighlights(ctx.Results(*r), tool,
                      {{"method", {"/method"}},
                       {"points", {"/points", "/num_points"}, Unit::kCount},
                       {"OA", {"/metrics/oa", "/oa", "/metrics/overall_accuracy"}, Unit::kShare},
                       {"mIoU", {"/metrics/miou", "/miou", "/metrics/mIoU"}, Unit::kShare}},
                      &s.highlights);
        AddFigures(ctx, tool, &s);
      }
    }
  });
}

Section Profiles(const Context& ctx) {
  return MakeSection(ctx, "profiles", "Profiles, RMSE, over/under-break, deformation", {"profiles"},
                     [&](Section& s, std::ostringstream& h) {
    if (const auto* r = ctx.Find("profiles")) {
      const json& res = ctx.Results(*r);
      AddHighlights(res, "",
                    {{"sections", {"/accuracy/sections"}, Unit::kCount},
                     {"centreline length", {"/centreline/length_m"}, Unit::kMetres},
                     {"RMSE raw (mean)", {"/accuracy/rmse_raw_mean_m"}, Unit::kMillimetres},
                     {"RMSE filtered (mean)", {"/accuracy/rmse_filtered_mean_m"}, Unit::kMillimetres},
                     {"outlier share", {"/accuracy/outlier_share"}, Unit::kShare}},
                    &s.highlights);
      if (res.contains("sections") && res["sections"].is_array() && !res["sections"].empty()) {
        const json& secs = res["sections"];
        double over_max = -INFINITY, under_max = -INFINITY, conv = -INFINITY;
        bool design = false, deformation = false;
        for (const auto& e : secs) {
          if (e.contains("design")) {
            design = true;
            over_max = std::max(over_max, e["design"].value("max_over_m", -HUGE_VAL));
            under_max = std::max(under_max, e["design"].value("max_under_m", -HUGE_VAL));
          }
          if (e.contains("deformation")) {
            deformation = true;
            for (const char* k : {"horizontal_convergence_m", "vertical_convergence_m"}) {
              const json& d = e["deformation"];
              if (d.contains(k) && d[k].is_number()) conv = std::max(conv, std::fabs(d[k].get<double>()));
            }
          }
        }
        s.highlights.push_back({"largest over-break", design ? FormatValue(over_max, Unit::kMillimetres)
                                                            : "not run (no design profile given)"});
        s.highlights.push_back({"largest under-break", design ? FormatValue(under_max, Unit::kMillimetres)
                                                             : "not run (no design profile given)"});
        s.highlights.push_back({"largest convergence",
                                deformation && std::isfinite(conv) ? FormatValue(conv, Unit::kMillimetres)
                                                                   : "not run (no second epoch given)"});
        h << "<table class=\"tk-rows\"><tr><th>chainage</th><th>width</th><th>height</th>"
             "<th>area</th><th>RMSE raw</th><th>RMSE filtered</th><th>max over</th><th>max under</th>"
             "<th>convergence h / v</th></tr>";
        const std::size_t n = secs.size(), rows = std::min<std::size_t>(n, 40);
        for (std::size_t k = 0; k < rows; ++k) {
          const json& e = secs[rows == n ? k : k * (n - 1) / std::max<std::size_t>(1, rows - 1)];
          auto get = [&](const json& o, const char* key, Unit u) {
            return o.contains(key) ? HtmlEscape(FormatValue(o[key], u)) : std::string("&ndash;");
          };
          const json none = json::object();
          const json& d = e.contains("design") ? e["design"] : none;
          const json& f = e.contains("deformation") ? e["deformation"] : none;
          h << "<tr><td>" << get(e, "chainage_m", Unit::kMetres) << "</td><td>"
            << get(e, "width_m", Unit::kMetres) << "</td><td>" << get(e, "height_m", Unit::kMetres)
            << "</td><td>" << get(e, "area_m2", Unit::kSquareMetres) << "</td><td>"
            << get(e, "rmse_raw_m", Unit::kMillimetres) << "</td><td>"
            << get(e, "rmse_filtered_m", Unit::kMillimetres) << "</td><td>"
            << get(d, "max_over_m", Unit::kMillimetres) << "</td><td>"
            << get(d, "max_under_m", Unit::kMillimetres) << "</td><td>"
            << get(f, "horizontal_convergence_m", Unit::kMillimetres) << " / "
            << get(f, "vertical_convergence_m", Unit::kMillimetres) << "</td></tr>";
        }
        h << "</table>";
        if (rows < n) h << "<p class=\"tk-note\">" << rows << " of " << n << " sections, evenly sampled</p>";
        h << "\n";
      }
      AddFigures(ctx, "profiles", &s);
    }
  });
}

Section Twin(const Context& ctx) {
  return MakeSection(ctx, "twin", "Roadway twin", {"fuse", "regiongrow", "orthoview", "twin"},
                     [&](Section& s, std::ostringstream& h) {
    for (const auto& tool : s.tools) {
      const auto* r = ctx.Find(tool);
      if (!r) continue;
      AddHighlights(ctx.Results(*r), tool,
                    {{"depth d", {"/dimensions/d_m", "/dimensions/depth_m", "/d_m", "/depth_m"},
                      Unit::kMetres},
                     {"width w", {"/dimensions/w_m", "/dimensions/width_m", "/w_m", "/width_m"},
                      Unit::kMetres},
                     {"height h", {"/dimensions/h_m", "/dimensions/height_m", "/h_m", "/height_m"},
                      Unit::kMetres}},
                    &s.highlights);
      // Only keep the dimension lines a step actually reports.
      s.highlights.erase(std::remove_if(s.highlights.end() - 3, s.highlights.end(),
                                        [](const Highlight& x) { return x.value == kNotReported; }),
                         s.highlights.end());
      AddFigures(ctx, tool, &s);
      for (const auto& o : Outputs(*r, ctx.folder)) {
        if (o.extension() == ".html" || o.extension() == ".glb" || o.extension() == ".obj") {
          h << "<p>" << HtmlEscape(tool) << " output: <a href=\""
            << HtmlEscape(fs::relative(o, ctx.folder).string()) << "\">"
            << HtmlEscape(o.filename().string()) << "</a></p>";
        }
      }
    }
    if (s.run && s.highlights.empty()) {
      s.highlights.push_back({"dimensions d, w, h", kNotReported});
    }
  });
}

// ------------------------------------------------------------------ the 3D view

std::array<std::uint8_t, 3> Ramp(double t) {  // blue -> yellow -> red
  t = std::clamp(t, 0.0, 1.0);
  const double r = t < 0.5 ? 2 * t : 1.0, g = t < 0.5 ? 0.4 + 1.2 * t : 1.0 - 1.4 * (t - 0.5) * 1.4,
               b = t < 0.5 ? 1.0 - 2 * t : 0.0;
  return {static_cast<std::uint8_t>(255 * std::clamp(r, 0.0, 1.0)),
          static_cast<std::uint8_t>(255 * std::clamp(g, 0.0, 1.0)),
          static_cast<std::uint8_t>(255 * std::clamp(b, 0.0, 1.0))};
}

std::array<std::uint8_t, 3> Cat(int i) {
  const Rgb c = CategoryColour(i);
  return {c[0], c[1], c[2]};
}

void BuildView(Context& ctx) {
  ReportPage& page = *ctx.page;
  const ReportPageOptions& opt = *ctx.options;
  if (!opt.view_3d) return;
  // Candidate meshes: the one given, else the face meshes the curvature / structplanes steps wrote.
  std::vector<std::pair<fs::path, std::string>> meshes;  // path, the step it came from
  if (!opt.mesh.empty()) {
    meshes.emplace_back(opt.mesh, "");
  } else {
    for (const char* tool : {"curvature", "structplanes"}) {
      if (const auto* r = ctx.Find(tool)) {
        if (auto p = OutputWithExtension(*r, ctx.folder, ".ply")) meshes.emplace_back(*p, tool);
      }
    }
    if (meshes.empty()) {
      if (const auto* r = ctx.Find("twin")) {
        if (auto p = OutputWithExtension(*r, ctx.folder, ".obj")) meshes.emplace_back(*p, "twin");
      }
    }
  }
  ViewerMesh vm;
  std::vector<std::string> sources;
  for (const auto& [path, tool] : meshes) {
    io::TriangleMesh mesh;
    if (path.extension() == ".obj") {
      ObjData obj = ReadObj(path);
      mesh.vertices.positions = obj.vertices;
      mesh.faces = obj.faces;
    } else {
      mesh = io::ReadPlyMesh(path);
    }
    if (mesh.faces.empty()) {
      page.warnings.push_back("3D view: " + path.string() + " has no faces; not drawn");
      continue;
    }
    page.inputs.push_back(path);
    if (vm.faces.empty()) {
      for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
        vm.vertices.push_back(mesh.vertices.origin + mesh.vertices.positions[i]);
      }
      vm.faces = mesh.faces;
      vm.name = path.filename().string();
    } else if (mesh.faces.size() != vm.faces.size()) {
      page.warnings.push_back("3D view: " + path.string() + " has a different face count from " +
                              vm.name + "; its colours are not shown");
      continue;
    }
    sources.push_back(path.filename().string());
    const std::size_t nf = mesh.faces.size();
    if (const auto* cls = mesh.FindFaceField("class")) {
      ViewerColourLayer layer{"flatness class", {}, {}};
      for (double c : cls->values) layer.colours.push_back(Cat(static_cast<int>(c)));
      if (const auto* r = ctx.Find("curvature")) {
        const json& res = ctx.Results(*r);
        if (res.contains("classes")) {
          int i = 0;
          for (const auto& c : res["classes"]) layer.legend.push_back({JsonScalarText(c.value("name", json("?"))), Cat(i++)});
        }
      }
      vm.layers.push_back(std::move(layer));
    }
    if (const auto* set = mesh.FindFaceField("set_id")) {
      ViewerColourLayer layer{"discontinuity set", {}, {}};
      int max_set = -1;
      for (double v : set->values) {
        layer.colours.push_back(Cat(static_cast<int>(v)));
        max_set = std::max(max_set, static_cast<int>(v));
      }
      for (int i = 0; i <= max_set; ++i) layer.legend.push_back({"S" + std::to_string(i + 1), Cat(i)});
      layer.legend.push_back({"no set", Cat(-1)});
      vm.layers.push_back(std::move(layer));
    }
    const io::ScalarField* curv = mesh.FindFaceField("curvature");
    if (!curv) curv = mesh.vertices.FindField("curvature");
    if (curv) {
      std::vector<double> per_face(nf);
      const bool on_faces = curv->values.size() == nf && mesh.FindFaceField("curvature");
      for (std::size_t f = 0; f < nf; ++f) {
        per_face[f] = on_faces ? curv->values[f]
                               : (curv->values[mesh.faces[f][0]] + curv->values[mesh.faces[f][1]] +
                                  curv->values[mesh.faces[f][2]]) / 3;
      }
      std::vector<double> sorted = per_face;
      std::sort(sorted.begin(), sorted.end());
      const double hi = std::max(sorted[static_cast<std::size_t>(0.98 * (nf - 1))], 1e-12);
      ViewerColourLayer layer{"curvature", {}, {{"0", Ramp(0)}, {Number(hi / 2), Ramp(0.5)},
                                                 {">= " + Number(hi), Ramp(1)}}};
      for (double v : per_face) layer.colours.push_back(Ramp(std::fabs(v) / hi));
      vm.layers.push_back(std::move(layer));
    }
  }
  // Thin a mesh too big for a page: every k-th face (the layers follow).
  if (vm.faces.size() > opt.max_view_faces) {
    const std::size_t k = (vm.faces.size() + opt.max_view_faces - 1) / opt.max_view_faces;
    std::vector<Eigen::Vector3i> faces;
    for (std::size_t f = 0; f < vm.faces.size(); f += k) faces.push_back(vm.faces[f]);
    for (auto& layer : vm.layers) {
      std::vector<std::array<std::uint8_t, 3>> c;
      for (std::size_t f = 0; f < layer.colours.size(); f += k) c.push_back(layer.colours[f]);
      layer.colours = std::move(c);
    }
    page.warnings.push_back("3D view: " + std::to_string(vm.faces.size()) + " faces thinned to " +
                            std::to_string(faces.size()) + " (every " + std::to_string(k) +
                            "th; --max-view-faces)");
    vm.faces = std::move(faces);
  }
  ViewerPolylines traces;
  traces.name = "traces";
  traces.colour = {10, 10, 10};
  fs::path traces_path = opt.traces;
  if (traces_path.empty()) {
    if (const auto* r = ctx.Find("traces")) {
      if (auto p = OutputWithExtension(*r, ctx.folder, ".obj")) traces_path = *p;
    }
  }
  if (!traces_path.empty()) {
    ObjData obj = ReadObj(traces_path);
    traces.lines = std::move(obj.lines);
    page.inputs.push_back(traces_path);
    sources.push_back(traces_path.filename().string());
  }
  if (vm.faces.empty() && traces.lines.empty()) return;
  page.has_view = true;
  page.view_faces = vm.faces.size();
  page.view_polylines = traces.lines.size();
  if (!vm.faces.empty()) page.viewer.meshes.push_back(std::move(vm));
  if (!traces.lines.empty()) page.viewer.polylines.push_back(std::move(traces));
  std::string src;
  for (const auto& s : sources) src += (src.empty() ? "" : ", ") + s;
  page.view_source = src;
}

std::string Capitalised(std::string s) {
  if (!s.empty()) s[0] = static_cast<char>(std::toupper(static_cast<unsigned char>(s[0])));
  return s;
}

}  // namespace

ReportPage BuildReportPage(const fs::path& folder, const ReportPageOptions& options,
                           core::Progress& progress) {
  std::string why;
  if (!options.Check(&why)) throw tk::UsageError(why);
  if (!fs::is_directory(folder)) throw tk::Error("'" + folder.string() + "' is not a folder");
  progress.Start("reading reports", 0);
  ReportPage page;
  page.folder = folder;
  Context ctx{folder, &options, FindReports(folder, &page.warnings), &page};
  if (ctx.reports.empty()) {
    throw tk::Error("'" + folder.string() +
                    "' holds no run report (JSON written by a tool's --report); nothing to show");
  }
  for (const auto& [tool, r] : ctx.reports) page.inputs.push_back(r.path);

  page.kind = options.kind;
  if (page.kind == "auto") {
    auto any = [&](std::initializer_list<const char*> tools) {
      for (const char* t : tools) {
        for (const auto& [name, r] : ctx.reports) {
          if (name == t || name.rfind(std::string(t) + ":", 0) == 0) return true;
        }
      }
      return false;
    };
    if (any({"curvature", "structplanes", "traces", "blastrules", "match", "sfm", "densify",
             "poisson", "enhance"})) {
      page.kind = "face";
    } else if (any({"profiles", "segment"})) {
      page.kind = "tunnel";
    } else if (any({"fuse", "regiongrow", "orthoview", "twin"})) {
      page.kind = "roadway";
    } else {
      throw tk::Error("'" + folder.string() +
                      "': cannot tell a face, tunnel or roadway from its reports; give --kind");
    }
  }
  page.title = options.title.empty()
                   ? Capitalised(page.kind) + " report: " + fs::absolute(folder).lexically_normal().filename().string()
                   : options.title;
  if (page.title.back() == ':' || page.title.back() == ' ') page.title += folder.string();

  std::vector<std::string> steps;
  if (page.kind == "face") {
    steps = {"synth", "enhance", "match", "sfm", "densify", "poisson", "curvature", "structplanes",
             "traces", "blastrules"};
    page.sections = {Reconstruction(ctx), Flatness(ctx), Sets(ctx), Traces(ctx), Blasting(ctx)};
  } else if (page.kind == "tunnel") {
    steps = {"synth", "convert", "segment", "profiles"};
    page.sections = {Segmentation(ctx), Profiles(ctx)};
  } else {
    steps = {"synth", "fuse", "regiongrow", "orthoview", "twin"};
    page.sections = {Twin(ctx)};
  }
  for (const auto& tool : steps) {
    StepStatus st;
    st.tool = tool;
    for (const auto& [name, r] : ctx.reports) {
      if (name != tool && name.rfind(tool + ":", 0) != 0) continue;
      st.run = true;
      st.report = r.path;
      double seconds = 0;
      if (r.doc.contains("stages") && r.doc["stages"].is_array()) {
        for (const auto& s : r.doc["stages"]) seconds += s.value("seconds", 0.0);
      }
      std::string line = r.doc.value("version", std::string("?"));
      if (seconds > 0) line += ", " + Fixed(seconds, 1) + " s";
      st.summary += (st.summary.empty() ? "" : "; ") + name + " " + line;
    }
    if (!st.run) st.summary = "not run";
    page.steps.push_back(st);
  }
  // Photos of the capture (face and roadway): a few, as thumbnails.
  for (const char* sub : {"images", "photos"}) {
    const fs::path dir = folder / sub;
    if (!fs::is_directory(dir) || options.max_photos == 0) continue;
    std::vector<fs::path> pics;
    for (const auto& e : fs::directory_iterator(dir)) {
      if (e.is_regular_file() && IsPicture(e.path())) pics.push_back(e.path());
    }
    std::sort(pics.begin(), pics.end());
    for (std::size_t i = 0; i < options.max_photos && i < pics.size(); ++i) {
      page.photos.push_back(pics[i * pics.size() / options.max_photos]);
    }
    break;
  }
  BuildView(ctx);
  for (const auto& s : page.sections) {
    for (const auto& f : s.figures) page.inputs.push_back(f);
  }
  page.inputs.insert(page.inputs.end(), page.photos.begin(), page.photos.end());
  progress.Finish();
  return page;
}

std::string ReportPageHtml(const ReportPage& page) {
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>"
    << HtmlEscape(page.title) << "</title>\n<style>\n"
    << "body{font-family:sans-serif;margin:1.5em auto;max-width:1200px;color:#222}"
       "h2{border-bottom:2px solid #446;padding-bottom:.2em;margin-top:1.6em}"
       "table{border-collapse:collapse;margin:.4em 0}td,th{border:1px solid #ccc;padding:.2em .5em;"
       "text-align:left;vertical-align:top;font-size:.92em}th{background:#f2f2f6}"
       ".tk-kv th{font-weight:normal;color:#555}.tk-hl td:first-child{color:#555}"
       ".tk-hl td:last-child{font-weight:bold}.tk-not-run{color:#a33;font-style:italic}"
       ".tk-run{color:#262}.tk-note{color:#777;font-size:.85em}"
       "figure{display:inline-block;margin:.4em;vertical-align:top}figure img{max-width:560px;"
       "max-height:560px;border:1px solid #ddd}figcaption{font-size:.8em;color:#666}"
       ".tk-viewer{width:100%;border:1px solid #ccc}.tk-swatch{display:inline-block;width:1em;"
       "height:1em;vertical-align:middle;border:1px solid #999}.tk-hint{color:#777;font-size:.85em}"
       "details{margin:.4em 0}summary{cursor:pointer;color:#446}\n</style>\n";
  if (page.has_view) h << ThreeJsScriptTag();
  h << "</head><body>\n<h1>" << HtmlEscape(page.title) << "</h1>\n";
  h << "<p class=\"tk-note\">Built by <code>report</code> from " << page.inputs.size()
    << " files in <code>" << HtmlEscape(page.folder.string())
    << "</code>. A step without a report is shown as not run; a number a report does not carry "
       "is shown as not reported.</p>\n";
  h << "<h2 id=\"steps\">Steps</h2>\n<table class=\"tk-rows\"><tr><th>step</th><th>status</th>"
       "<th>report</th></tr>";
  for (const auto& s : page.steps) {
    h << "<tr><td><code>" << HtmlEscape(s.tool) << "</code></td><td class=\""
      << (s.run ? "tk-run" : "tk-not-run") << "\">" << HtmlEscape(s.run ? "run: " + s.summary : "not run")
      << "</td><td>" << (s.run ? HtmlEscape(fs::relative(s.report, page.folder).string()) : "")
      << "</td></tr>";
  }
  h << "</table>\n";
  for (const auto& w : page.warnings) h << "<p class=\"tk-note\">note: " << HtmlEscape(w) << "</p>\n";
  h << "<h2 id=\"view\">3D view</h2>\n";
  if (page.has_view) {
    h << "<p class=\"tk-note\">" << HtmlEscape(page.view_source) << ": " << page.view_faces
      << " faces, " << page.view_polylines << " polylines.</p>\n"
      << ViewerHtml(page.viewer);
  } else {
    h << "<p class=\"tk-not-run\">not run: no mesh in this folder (curvature or structplanes "
         "output, or --mesh).</p>\n";
  }
  if (!page.photos.empty()) {
    h << "<h2 id=\"photos\">Photos</h2>\n";
    for (const auto& p : page.photos) {
      h << "<figure><img alt=\"" << HtmlEscape(p.filename().string()) << "\" src=\""
        << ImageDataUri(p, 480) << "\"><figcaption>" << HtmlEscape(p.filename().string())
        << "</figcaption></figure>";
    }
    h << "\n";
  }
  for (const auto& s : page.sections) {
    h << "<h2 id=\"" << HtmlEscape(s.id) << "\">" << HtmlEscape(s.title) << "</h2>\n";
    if (!s.run) {
      std::string tools;
      for (const auto& t : s.tools) {
        if (t.find(':') == std::string::npos) tools += (tools.empty() ? "" : ", ") + t;
      }
      h << "<p class=\"tk-not-run\">not run: no report of " << HtmlEscape(tools)
        << " in this folder.</p>\n";
      continue;
    }
    if (!s.highlights.empty()) {
      h << "<table class=\"tk-hl\">";
      for (const auto& hl : s.highlights) {
        h << "<tr><td>" << HtmlEscape(hl.label) << "</td><td"
          << (hl.value == kNotReported || hl.value.rfind("not run", 0) == 0 ? " class=\"tk-not-run\"" : "")
          << ">" << HtmlEscape(hl.value) << "</td></tr>";
      }
      h << "</table>\n";
    }
    for (const auto& f : s.figures) {
      h << "<figure><img alt=\"" << HtmlEscape(f.filename().string()) << "\" src=\""
        << ImageDataUri(f, 0) << "\"><figcaption>" << HtmlEscape(f.filename().string())
        << "</figcaption></figure>";
    }
    h << "\n" << s.html;
  }
  h << "</body></html>\n";
  return h.str();
}

}  // namespace tk::report
