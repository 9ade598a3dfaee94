#include "tk/rockmass/traces_output.hpp"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>

#include "tk/core/atomic_file.hpp"
#include "tk/core/error.hpp"

namespace tk::rockmass {
namespace {

using nlohmann::json;

json Vec(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }

std::string Num(double x) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.6f", x);
  return buf;
}

}  // namespace

json TraceResultsJson(const io::TriangleMesh& mesh, const TraceResult& result,
                      const TraceOptions& options, bool with_points) {
  const TraceStatistics& st = result.stats;
  const Eigen::Vector3d& origin = mesh.vertices.origin;
  json traces = json::array();
  for (std::size_t i = 0; i < result.traces.size(); ++i) {
    const Trace& t = result.traces[i];
    json entry = {{"id", i + 1},
                  {"length_m", t.length_m},
                  {"vertices", t.vertices.size()},
                  {"trend_deg", t.trend_deg},
                  {"plunge_deg", t.plunge_deg},
                  {"mean_response", t.mean_response},
                  {"start", Vec(origin + mesh.vertices.positions[t.vertices.front()])},
                  {"end", Vec(origin + mesh.vertices.positions[t.vertices.back()])},
                  {"centroid", Vec(origin + t.centroid)}};
    if (with_points) {
      json points = json::array();
      for (const Eigen::Vector3d& q : t.points) points.push_back(Vec(origin + q));
      entry["points"] = points;
      entry["vertex_indices"] = t.vertices;
    }
    traces.push_back(entry);
  }
  json zones = json::object();
  static const char* kNames[4] = {"upper", "middle_upper", "middle", "lower"};
  for (int z = 0; z < 4; ++z) {
    zones[kNames[z]] = {{"length_m", result.zone_length_m[z]},
                        {"area_m2", result.zone_area_m2[z]},
                        {"density_m_per_m2", result.zone_density_per_m[z]}};
  }
  return {
      {"zones", zones},
      {"options",
       {{"cost", TraceCostFormName(options.cost)},
        {"weight_curvature", options.weight_curvature},
        {"weight_normal", options.weight_normal},
        {"epsilon", options.epsilon},
        {"normalisation", TraceNormalisationName(options.normalisation)},
        {"quantile", options.quantile},
        {"min_curvature_span", options.min_curvature_span},
        {"min_angle_span_deg", options.min_angle_span_deg},
        {"max_angle_span_deg", options.max_angle_span_deg},
        {"path_angle_span_deg", options.path_angle_span_deg},
        {"response_threshold", options.response_threshold},
        {"min_length_m", options.min_length_m},
        {"free_paths", options.free_paths},
        {"min_support", options.min_support},
        {"duplicate_share", options.duplicate_share},
        {"duplicate_m", options.duplicate_m},
        {"duplicate_angle_deg", options.duplicate_angle_deg},
        {"end_trim", options.end_trim},
        {"grow_threshold", options.grow_threshold},
        {"candidates", TraceCandidatesName(options.candidates)},
        {"max_branches", options.max_branches},
        {"min_branch_m", options.min_branch_m},
        {"skeleton_branch_m", options.skeleton_branch_m},
        {"smooth_half_window", options.smooth_half_window}}},
      {"curvature_source", result.curvature_source},
      {"mean_edge_length_m", result.mean_edge_length_m},
      {"normal_noise_deg", result.normal_noise_deg},
      {"normal_radius_m", result.normal_radius_m},
      {"edges", result.edges},
      {"high_response_vertices", result.high_vertices},
      {"regions", result.regions},
      {"candidate_paths", result.candidate_paths},
      {"removed_short", result.removed_short},
      {"removed_unsupported", result.removed_unsupported},
      {"removed_duplicate", result.removed_duplicate},
      {"count", st.count},
      {"total_length_m", st.total_length_m},
      {"mean_length_m", st.mean_m},
      {"median_length_m", st.median_m},
      {"min_length_m", st.min_m},
      {"max_length_m", st.max_m},
      {"std_length_m", st.std_m},
      {"share_0p1_to_0p9_m", st.share_0p1_to_0p9},
      {"share_over_1_m", st.share_over_1},
      {"histogram", {{"bin_m", st.histogram_bin_m}, {"counts", st.histogram}}},
      {"mean_normal", Vec(st.mean_normal)},
      {"projected_length_m", st.projected_length_m},
      {"projected_area_m2", st.projected_area_m2},
      {"density_m_per_m2", st.density_per_m},
      {"traces", traces}};
}

json TraceComparisonJson(const TraceTruthComparison& c,
                         const std::vector<TraceRecallClass>& by_class) {
  json out = {{"tolerance_m", c.tolerance_m},       {"true_length_m", c.true_length_m},
              {"extracted_length_m", c.extracted_length_m}, {"recall", c.recall},
              {"precision", c.precision},           {"false_share", 1.0 - c.precision},
              {"length_ratio", c.length_ratio},     {"density_ratio", c.density_ratio},
              {"true_count", c.true_count},         {"extracted_count", c.extracted_count}};
  if (!by_class.empty()) {
    json classes = json::array();
    for (const TraceRecallClass& k : by_class) {
      classes.push_back(
          {{"class", k.name}, {"true_length_m", k.true_length_m}, {"recall", k.recall}});
    }
    out["by_class"] = std::move(classes);
  }
  return out;
}

void WriteTracesCsv(const std::filesystem::path& path, const io::TriangleMesh& mesh,
                    const TraceResult& result) {
  core::WriteFileAtomically(path, [&](std::ostream& out) {
    out << "id,length_m,vertices,trend_deg,plunge_deg,mean_response,x0,y0,z0,x1,y1,z1\n";
    const Eigen::Vector3d& o = mesh.vertices.origin;
    for (std::size_t i = 0; i < result.traces.size(); ++i) {
      const Trace& t = result.traces[i];
      const Eigen::Vector3d p0 = o + mesh.vertices.positions[t.vertices.front()];
      const Eigen::Vector3d p1 = o + mesh.vertices.positions[t.vertices.back()];
      out << i + 1 << ',' << Num(t.length_m) << ',' << t.vertices.size() << ','
          << Num(t.trend_deg) << ',' << Num(t.plunge_deg) << ',' << Num(t.mean_response) << ','
          << Num(p0.x()) << ',' << Num(p0.y()) << ',' << Num(p0.z()) << ',' << Num(p1.x()) << ','
          << Num(p1.y()) << ',' << Num(p1.z()) << '\n';
    }
  });
}

void WriteTracesPly(const std::filesystem::path& path, const io::TriangleMesh& mesh,
                    const TraceResult& result) {
  std::size_t nv = 0, ne = 0;
  for (const Trace& t : result.traces) {
    nv += t.vertices.size();
    ne += t.vertices.size() - 1;
  }
  core::WriteFileAtomically(path, [&](std::ostream& out) {
    out << "ply\nformat binary_little_endian 1.0\ncomment tunnelkit traces: one polyline per "
           "trace\n"
        << "element vertex " << nv << "\nproperty double x\nproperty double y\nproperty double z\n"
        << "property int trace\nelement edge " << ne
        << "\nproperty int vertex1\nproperty int vertex2\nproperty int trace\nend_header\n";
    auto put = [&](const void* p, std::size_t n) {
      out.write(static_cast<const char*>(p), static_cast<std::streamsize>(n));
    };
    const Eigen::Vector3d& o = mesh.vertices.origin;
    for (std::size_t i = 0; i < result.traces.size(); ++i) {
      const std::int32_t id = static_cast<std::int32_t>(i + 1);
      for (const Eigen::Vector3d& q : result.traces[i].points) {
        const Eigen::Vector3d p = o + q;
        const double xyz[3] = {p.x(), p.y(), p.z()};
        put(xyz, sizeof xyz);
        put(&id, sizeof id);
      }
    }
    std::int32_t base = 0;
    for (std::size_t i = 0; i < result.traces.size(); ++i) {
      const std::int32_t id = static_cast<std::int32_t>(i + 1);
      const auto n = static_cast<std::int32_t>(result.traces[i].vertices.size());
      for (std::int32_t k = 0; k + 1 < n; ++k) {
        const std::int32_t e[3] = {base + k, base + k + 1, id};
        put(e, sizeof e);
      }
      base += n;
    }
  });
}

void WriteTracesObj(const std::filesystem::path& path, const io::TriangleMesh& mesh,
                    const TraceResult& result) {
  core::WriteFileAtomically(path, [&](std::ostream& out) {
    out << "# tunnelkit traces: one line element per trace\n";
    const Eigen::Vector3d& o = mesh.vertices.origin;
    for (const Trace& t : result.traces) {
      for (const Eigen::Vector3d& q : t.points) {
        const Eigen::Vector3d p = o + q;
        out << "v " << Num(p.x()) << ' ' << Num(p.y()) << ' ' << Num(p.z()) << '\n';
      }
    }
    std::size_t base = 1;
    for (std::size_t i = 0; i < result.traces.size(); ++i) {
      out << "o trace_" << i + 1 << "\nl";
      for (std::size_t k = 0; k < result.traces[i].vertices.size(); ++k) out << ' ' << base + k;
      out << '\n';
      base += result.traces[i].vertices.size();
    }
  });
}

void WriteTracesDxf(const std::filesystem::path& path, const io::TriangleMesh& mesh,
                    const TraceResult& result) {
  core::WriteFileAtomically(path, [&](std::ostream& out) {
    // AutoCAD R12 ASCII: one 3D POLYLINE (flag 8) per trace on layer TRACES.
    out << "0\nSECTION\n2\nENTITIES\n";
    const Eigen::Vector3d& o = mesh.vertices.origin;
    for (const Trace& t : result.traces) {
      out << "0\nPOLYLINE\n8\nTRACES\n66\n1\n70\n8\n10\n0.0\n20\n0.0\n30\n0.0\n";
      for (const Eigen::Vector3d& q : t.points) {
        const Eigen::Vector3d p = o + q;
        out << "0\nVERTEX\n8\nTRACES\n10\n" << Num(p.x()) << "\n20\n" << Num(p.y()) << "\n30\n"
            << Num(p.z()) << "\n70\n32\n";
      }
      out << "0\nSEQEND\n8\nTRACES\n";
    }
    out << "0\nENDSEC\n0\nEOF\n";
  });
}

namespace {

const char* CreaseAngleBin(double smaller_end_angle_deg) {
  if (smaller_end_angle_deg < 0) return "no angle";
  if (smaller_end_angle_deg < 20) return "<20 deg";
  if (smaller_end_angle_deg < 40) return "20-40 deg";
  if (smaller_end_angle_deg < 90) return "40-90 deg";
  return ">=90 deg";
}

}  // namespace

TraceTruth ReadTraceTruth(const std::filesystem::path& path, const Eigen::Vector3d& origin) {
  std::ifstream in(path);
  if (!in) throw Error("cannot open '" + path.string() + "'");
  json doc;
  try {
    doc = json::parse(in);
  } catch (const json::exception& e) {
    throw Error(path.string() + ": not valid JSON (" + e.what() + ")");
  }
  const json* traces = nullptr;
  if (doc.contains("traces") && doc["traces"].is_array()) traces = &doc["traces"];
  if (!traces && doc.contains("results") && doc["results"].contains("traces")) {
    traces = &doc["results"]["traces"];
  }
  if (!traces || !traces->is_array()) throw Error(path.string() + ": no \"traces\" array");
  TraceTruth truth;
  auto class_index = [&](const std::string& name) {
    const auto it = std::find(truth.class_names.begin(), truth.class_names.end(), name);
    if (it != truth.class_names.end()) return static_cast<int>(it - truth.class_names.begin());
    truth.class_names.push_back(name);
    return static_cast<int>(truth.class_names.size()) - 1;
  };
  for (std::size_t i = 0; i < traces->size(); ++i) {
    const json& t = (*traces)[i];
    const std::string field = path.string() + ": traces[" + std::to_string(i) + "]";
    if (!t.is_object() || !t.contains("points") || !t["points"].is_array()) {
      throw Error(field + ".points is missing");
    }
    std::vector<Eigen::Vector3d> line;
    for (const json& p : t["points"]) {
      if (!p.is_array() || p.size() != 3 || !p[0].is_number() || !p[1].is_number() ||
          !p[2].is_number()) {
        throw Error(field + ".points holds a point that is not [x, y, z]");
      }
      line.emplace_back(Eigen::Vector3d(p[0].get<double>(), p[1].get<double>(), p[2].get<double>()) -
                        origin);
    }
    std::string kind = "trace";
    if (t.contains("kind")) {
      if (!t["kind"].is_string()) throw Error(field + ".kind is not a string");
      kind = t["kind"].get<std::string>();
    }
    std::vector<double> angles;
    if (t.contains("crease_angles_deg")) {
      const json& a = t["crease_angles_deg"];
      if (!a.is_array() || a.size() != line.size()) {
        throw Error(field + ".crease_angles_deg is not one number per point");
      }
      for (const json& x : a) {
        if (!x.is_number()) throw Error(field + ".crease_angles_deg holds a value that is not a number");
        angles.push_back(x.get<double>());
      }
    }
    std::vector<int> classes;
    for (std::size_t s = 1; s < line.size(); ++s) {
      if (angles.empty()) {
        classes.push_back(class_index(kind));
      } else {
        const double a0 = angles[s - 1], a1 = angles[s];
        const double smaller = a0 < 0 || a1 < 0 ? -1.0 : std::min(a0, a1);
        classes.push_back(class_index(kind + " " + CreaseAngleBin(smaller)));
      }
    }
    truth.lines.push_back(std::move(line));
    truth.segment_class.push_back(std::move(classes));
  }
  return truth;
}

}  // namespace tk::rockmass
