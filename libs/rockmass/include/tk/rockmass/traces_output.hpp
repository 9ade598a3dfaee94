// Files the `traces` tool writes (docs/formats.md "Traces"): the traces as JSON, one CSV row per
// trace, and the polylines as PLY edges, OBJ lines and DXF 3D polylines. Coordinates are global
// (the mesh origin added back). Every writer is atomic and throws tk::Error when it cannot write.
#pragma once

#include <filesystem>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "tk/io/point_cloud.hpp"
#include "tk/rockmass/traces.hpp"

namespace tk::rockmass {

// The `results` object of the run report: options, counts, statistics (eq. 8-9, Table 3 shares,
// histogram) and one entry per trace (length, trend/plunge, end points; `points` when
// `with_points`).
nlohmann::json TraceResultsJson(const io::TriangleMesh& mesh, const TraceResult& result,
                                const TraceOptions& options, bool with_points);
// The `truth` object: the comparison, and `by_class` (name, true length, recall) when given.
nlohmann::json TraceComparisonJson(const TraceTruthComparison& comparison,
                                   const std::vector<TraceRecallClass>& by_class = {});

void WriteTracesCsv(const std::filesystem::path& path, const io::TriangleMesh& mesh,
                    const TraceResult& result);
void WriteTracesPly(const std::filesystem::path& path, const io::TriangleMesh& mesh,
                    const TraceResult& result);
void WriteTracesObj(const std::filesystem::path& path, const io::TriangleMesh& mesh,
                    const TraceResult& result);
void WriteTracesDxf(const std::filesystem::path& path, const io::TriangleMesh& mesh,
                    const TraceResult& result);

// True traces from a traces JSON (`traces[].points`, as `synth face` and this tool write them),
// in the mesh-local frame of `origin` (subtracted), with a class per segment for the recall
// breakdown: the trace's `kind` ("trace" without one), and where it gives `crease_angles_deg` (one
// per point, as synth face's pull-out lines) the bin of the sharper-of-two-ends' smaller angle:
// "<20 deg", "20-40 deg", "40-90 deg", ">=90 deg", or "no angle" (a negative angle). Throws
// tk::Error naming the file and the field.
struct TraceTruth {
  std::vector<std::vector<Eigen::Vector3d>> lines;
  std::vector<std::vector<int>> segment_class;  // per line, per segment: index into class_names
  std::vector<std::string> class_names;         // in order of first appearance
};
TraceTruth ReadTraceTruth(const std::filesystem::path& path, const Eigen::Vector3d& origin);

}  // namespace tk::rockmass
