// traces: structural trace lines of a face mesh by minimum-cost paths ([face-blasting] §3.2.2,
// eq. 5-9). docs/traces.md
#include <Eigen/Geometry>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "tk/core/atomic_file.hpp"
#include "tk/core/cli.hpp"
#include "tk/core/error.hpp"
#include "tk/core/log.hpp"
#include "tk/io/ply.hpp"
#include "tk/report/figures.hpp"
#include "tk/rockmass/mesh_measures.hpp"
#include "tk/rockmass/mesh_selection.hpp"
#include "tk/rockmass/traces.hpp"
#include "tk/rockmass/traces_output.hpp"

namespace {

// The face seen from the tunnel, traces in colour over the mesh shaded by its response.
void WriteTracesPng(const std::string& path, const tk::io::TriangleMesh& mesh,
                    const tk::rockmass::TraceResult& result, const Eigen::Vector3d& up) {
  const tk::rockmass::MeshMeasures measures = tk::rockmass::ComputeMeshMeasures(mesh);
  const tk::rockmass::FaceAxes axes = tk::rockmass::FaceAxesSeenFromTunnel(measures, up);
  std::vector<int> vertex_trace(mesh.vertices.size(), -1);
  for (std::size_t i = 0; i < result.traces.size(); ++i) {
    for (int v : result.traces[i].vertices) vertex_trace[v] = static_cast<int>(i);
  }
  tk::report::FaceView view;
  char title[128];
  std::snprintf(title, sizeof title, "Structural traces: %zu, %.1f m, %.2f m/m^2",
                result.stats.count, result.stats.total_length_m, result.stats.density_per_m);
  view.title = title;
  view.right = axes.right;
  view.up = axes.up;
  for (const Eigen::Vector3i& f : mesh.faces) {
    int trace = -1;
    for (int c = 0; c < 3 && trace < 0; ++c) trace = vertex_trace[f[c]];
    if (trace >= 0) {
      view.face_colours.push_back(tk::report::CategoryColour(trace % 10));
    } else {
      const double r = (result.response[f[0]] + result.response[f[1]] + result.response[f[2]]) / 3;
      const auto g = static_cast<unsigned char>(215 - 120 * std::min(1.0, r));
      view.face_colours.push_back({g, g, g});
    }
  }
  view.legend.emplace_back("trace (colour per trace)", tk::report::CategoryColour(0));
  view.legend.emplace_back("mesh, darker = higher response", tk::report::Rgb{150, 150, 150});
  tk::report::WriteFaceViewPng(path, mesh, view);
}

}  // namespace

int main(int argc, char** argv) {
  return tk::core::RunTool("traces", [&] {
    tk::core::ToolApp app(
        "traces",
        "Structural trace lines of a tunnel-face mesh by minimum-cost paths on the mesh graph\n"
        "([face-blasting] §3.2.2 eq. 5-9): length, orientation, count, density.\n"
        "  traces face.ply --only region=0 -o traces.json --csv traces.csv --png traces.png\n"
        "  traces face.ply --truth synth/traces.json --report traces_report.json");
    tk::rockmass::TraceOptions options;
    std::string input, output, csv, ply, obj, dxf, png, only, truth;
    std::string cost = "product", normalisation = "quantile", candidates = "both",
                measure = "mean";
    double truth_tolerance_m = 0.0;
    std::vector<double> up_vec = {0, 0, 1};
    auto& cli = app.cli();
    cli.add_option("input", input, "Face mesh (PLY with faces; a `curvature` vertex field is used "
                                   "when present)");
    cli.add_option("-o,--output", output, "Traces as JSON with their vertices and points");
    cli.add_option("--csv", csv, "One row per trace: length, trend, plunge, end points");
    cli.add_option("--ply", ply, "Traces as PLY vertices + edges (field `trace`)");
    cli.add_option("--obj", obj, "Traces as OBJ line elements");
    cli.add_option("--dxf", dxf, "Traces as DXF (R12) 3D polylines on layer TRACES");
    cli.add_option("--png", png, "The face seen from the tunnel with the traces drawn");
    cli.add_option("--only", only,
                   "Analyse only the faces whose per-face FIELD equals VALUE (e.g. region=0 for "
                   "the face of a `synth face` mesh)");
    cli.add_option("--cost", cost,
                   "Edge cost form: product  w = d (eps + (1 - a K)(1 - b T)), or inverse  "
                   "w = d / (eps + a K + b T)")
        ->capture_default_str();
    cli.add_option("--weight-curvature", options.weight_curvature, "a: weight of the curvature term")
        ->capture_default_str();
    cli.add_option("--weight-normal", options.weight_normal, "b: weight of the normal-angle term")
        ->capture_default_str();
    cli.add_option("--epsilon", options.epsilon, "eps: least cost per metre")->capture_default_str();
    cli.add_option("--normalisation", normalisation,
                   "minmax (eq. 6 as written) or quantile (clipped at --quantile)")
        ->capture_default_str();
    cli.add_option("--quantile", options.quantile, "Upper clip quantile for --normalisation quantile")
        ->capture_default_str();
    cli.add_option("--min-curvature-span", options.min_curvature_span,
                   "Least K_max - K_min of the normalisation, in the curvature's unit (1/m for "
                   "mean curvature; set ~0.02 for surface_variation)")
        ->capture_default_str();
    cli.add_option("--min-angle-span-deg", options.min_angle_span_deg,
                   "Least Theta_max - Theta_min of the normalisation [deg]")
        ->capture_default_str();
    cli.add_option("--max-angle-span-deg", options.max_angle_span_deg,
                   "Most Theta_max - Theta_min of the normalisation [deg]: a break this large "
                   "counts in full (0 = no cap)")
        ->capture_default_str();
    cli.add_option("--path-angle-span-deg", options.path_angle_span_deg,
                   "The same cap for the edge costs the paths follow inside a region [deg]: "
                   "wider keeps a path on a crease's sharpest edges (0 = no cap)")
        ->capture_default_str();
    char normal_radius_help[320];
    std::snprintf(normal_radius_help, sizeof normal_radius_help,
                  "Average the vertex normals over this distance before their edge angles are taken [m] "
                  "(0 = none; %g = from the mesh: %g where its normal noise is above %g deg, as on meshes "
                  "reconstructed from photos, whose noise tilts each triangle as much as a crease bends "
                  "one edge; else none)",
                  tk::rockmass::kAutoNormalRadius, tk::rockmass::kNoisyMeshNormalRadiusM,
                  tk::rockmass::kNoisyMeshNormalDeg);
    cli.add_option("--normal-radius-m", options.normal_radius_m, normal_radius_help)->capture_default_str();
    cli.add_option("--threshold", options.response_threshold,
                   "High-response region: combined response >= this (0..1)")
        ->capture_default_str();
    cli.add_option("--grow-threshold", options.grow_threshold,
                   "Hysteresis: vertices with a response >= this joined to a high-response "
                   "region belong to it (0 = none)")
        ->capture_default_str();
    cli.add_option("--min-length-m", options.min_length_m, "Shorter paths are removed [m]")
        ->capture_default_str();
    cli.add_flag("--free-paths", options.free_paths,
                 "Let the min-cost paths leave their high-response region (eq. 7 on the whole "
                 "mesh; --min-support then drops those mostly outside it)");
    cli.add_option("--min-support", options.min_support,
                   "With --free-paths: least share of a path's vertices in the high-response "
                   "region")
        ->capture_default_str();
    cli.add_option("--duplicate-share", options.duplicate_share,
                   "A path with more than this share of its vertices within --duplicate-m of a "
                   "longer trace is a duplicate")
        ->capture_default_str();
    cli.add_option("--duplicate-m", options.duplicate_m,
                   "Straight-line distance from a longer trace within which a path's vertices "
                   "count as its duplicate [m] (a groove's responding shoulder lies ~4 cm off "
                   "its bottom)")
        ->capture_default_str();
    cli.add_option("--duplicate-angle-deg", options.duplicate_angle_deg,
                   "A path's vertex counts towards its duplicate share only where the trace "
                   "beside it runs within this angle of the path: a path that crosses or meets "
                   "a trace is no duplicate of it [deg] (90 = any direction)")
        ->capture_default_str();
    cli.add_option("--end-trim", options.end_trim,
                   "Trim a path's end vertices whose response is below this share of the path's "
                   "median (the rim of a groove's end cap; 0 = none)")
        ->capture_default_str();
    cli.add_option("--candidates", candidates,
                   "Where candidate paths are sought: in each high-response region, on the "
                   "skeleton the high-response set thins to (the loops of a crease network "
                   "kept), or both, the regions' paths first (the skeleton alone takes the rim "
                   "loop round a V-groove for the groove)")
        ->capture_default_str();
    cli.add_option("--min-branch-m", options.min_branch_m,
                   "A branch of a region's paths must reach at least this far from the rest of "
                   "them; also the shortest spur the skeleton keeps [m]")
        ->capture_default_str();
    cli.add_option("--skeleton-branch-m", options.skeleton_branch_m,
                   "The same for the branches along the skeleton [m]")
        ->capture_default_str();
    cli.add_option("--max-branches", options.max_branches,
                   "Branches per region or piece of the skeleton")
        ->capture_default_str();
    cli.add_option("--smooth", options.smooth_half_window,
                   "Half-window (vertices) of the moving average along a path before its length "
                   "is measured (0 = raw mesh edges)")
        ->capture_default_str();
    cli.add_option("--curvature-field", options.curvature_field,
                   "Vertex field holding the curvature (computed when absent)")
        ->capture_default_str();
    cli.add_option("--measure", measure,
                   "Curvature computed when the field is absent: mean, surface_variation, "
                   "gaussian, max_principal")
        ->capture_default_str();
    cli.add_option("--radius", options.curvature.radius_m, "Radius for surface_variation [m]")
        ->capture_default_str();
    cli.add_option("--up", up_vec, "Up direction in mesh coordinates (trend/plunge, --png)")
        ->delimiter(',')
        ->expected(3)
        ->capture_default_str();
    cli.add_option("--truth", truth,
                   "True traces (JSON with traces[].points, e.g. synth face's traces.json): "
                   "recall, precision, length and density ratios in the report");
    cli.add_option("--truth-tolerance-m", truth_tolerance_m,
                   "Distance within which a trace matches the truth (0 = two mean edge lengths)")
        ->capture_default_str();
    if (!app.Parse(argc, argv)) return 0;

    if (input.empty()) throw tk::UsageError("no input mesh (see 'traces --help')");
    if (output.empty() && csv.empty() && ply.empty() && obj.empty() && dxf.empty() &&
        png.empty() && app.common().report_path.empty()) {
      throw tk::UsageError("nothing to write: give -o, --csv, --ply, --obj, --dxf, --png or --report");
    }
    options.cost = tk::rockmass::TraceCostFormFromName(cost);
    options.normalisation = tk::rockmass::TraceNormalisationFromName(normalisation);
    options.candidates = tk::rockmass::TraceCandidatesFromName(candidates);
    options.curvature.measure = tk::rockmass::CurvatureMeasureFromName(measure);
    options.up = Eigen::Vector3d(up_vec[0], up_vec[1], up_vec[2]);
    if (truth_tolerance_m < 0) throw tk::UsageError("--truth-tolerance-m must be >= 0");
    std::string why;
    if (!options.Check(&why)) throw tk::UsageError(why);

    tk::io::TriangleMesh mesh = tk::io::ReadPlyMesh(input);
    mesh.Validate(input);
    if (mesh.faces.empty()) {
      throw tk::Error(input + ": the file has no faces; traces need a surface mesh (run poisson "
                              "on a point cloud first)");
    }
    if (!only.empty()) {
      const auto [field, value] = tk::rockmass::ParseFaceSelection(only);
      mesh = tk::rockmass::SelectFaces(mesh, field, value, input);
    }
    app.report().AddInput(input);
    tk::rockmass::TraceResult result;
    try {
      result = tk::rockmass::ExtractTraces(mesh, options, app.progress());
    } catch (const tk::UsageError&) {
      throw;
    } catch (const tk::Error& e) {
      throw tk::Error(input + ": " + e.what());
    }
    nlohmann::json results = tk::rockmass::TraceResultsJson(mesh, result, options, false);
    if (!truth.empty()) {
      const auto true_traces = tk::rockmass::ReadTraceTruth(truth, mesh.vertices.origin);
      const double tol =
          truth_tolerance_m > 0 ? truth_tolerance_m : 2.0 * result.mean_edge_length_m;
      const auto extracted = tk::rockmass::TracePolylines(mesh, result);
      const auto cmp = tk::rockmass::CompareWithTruth(mesh, extracted, true_traces.lines, tol);
      results["truth"] = tk::rockmass::TraceComparisonJson(
          cmp, tk::rockmass::RecallByClass(extracted, true_traces.lines, true_traces.segment_class,
                                           true_traces.class_names, tol));
      app.report().AddInput(truth);
      char line[200];
      std::snprintf(line, sizeof line,
                    "against the truth: recall %.1f %%, precision %.1f %%, length ratio %.3f, "
                    "density ratio %.3f",
                    100 * cmp.recall, 100 * cmp.precision, cmp.length_ratio, cmp.density_ratio);
      tk::core::LogInfo(line);
    }
    if (!output.empty()) {
      nlohmann::json doc = {{"tool", "traces"},
                            {"schema_version", 1},
                            {"input", input},
                            {"results", tk::rockmass::TraceResultsJson(mesh, result, options, true)}};
      doc["traces"] = doc["results"]["traces"];
      doc["results"].erase("traces");
      tk::core::WriteFileAtomically(output, [&](std::ostream& out) { out << doc.dump(1) << '\n'; });
      app.report().AddOutput(output);
    }
    if (!csv.empty()) {
      tk::rockmass::WriteTracesCsv(csv, mesh, result);
      app.report().AddOutput(csv);
    }
    if (!ply.empty()) {
      tk::rockmass::WriteTracesPly(ply, mesh, result);
      app.report().AddOutput(ply);
    }
    if (!obj.empty()) {
      tk::rockmass::WriteTracesObj(obj, mesh, result);
      app.report().AddOutput(obj);
    }
    if (!dxf.empty()) {
      tk::rockmass::WriteTracesDxf(dxf, mesh, result);
      app.report().AddOutput(dxf);
    }
    if (!png.empty()) {
      WriteTracesPng(png, mesh, result, options.up);
      app.report().AddOutput(png);
    }
    app.report().results() = results;
    app.FinishReport();
    char line[200];
    std::snprintf(line, sizeof line, "%zu traces, %.2f m in all, density %.3f m/m^2",
                  result.stats.count, result.stats.total_length_m, result.stats.density_per_m);
    tk::core::LogInfo(line);
    return 0;
  });
}
