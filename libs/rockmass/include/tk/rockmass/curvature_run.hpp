// The `curvature` step as one call (tools/curvature): curvature per vertex and face, flatness
// classes by area, the high-curvature mask, and the report numbers. Also the pre/post comparison
// of two earlier runs' reports (`curvature --compare`).
#pragma once

#include <nlohmann/json_fwd.hpp>

#include "tk/core/progress.hpp"
#include "tk/io/point_cloud.hpp"
#include "tk/rockmass/curvature.hpp"
#include "tk/rockmass/flatness.hpp"
#include "tk/rockmass/mesh_measures.hpp"

namespace tk::rockmass {

struct CurvatureRunOptions {
  CurvatureOptions curvature;
  FlatnessOptions flatness;
  bool Check(std::string* why) const;
};

struct CurvatureRun {
  MeshMeasures measures;
  CurvatureField field;
  FlatnessResult flatness;
  bool point_cloud = false;  // input had no faces: per-point values, shares by point count
  std::vector<std::string> warnings;
};

// A mesh without faces is treated as a point cloud (surface variation only; every point weighs
// the same). Throws tk::Error for an empty input or one whose faces all have zero area.
CurvatureRun RunCurvature(const io::TriangleMesh& mesh, const CurvatureRunOptions& options,
                          core::Progress& progress = core::NullProgress());

// Writes `curvature` (vertex and face), `class` and `high` (face) fields into the mesh.
void AddCurvatureFields(const CurvatureRun& run, io::TriangleMesh* mesh);

// The `results` object of the run report; FlatnessSummaryFromJson reads it back for --compare.
nlohmann::json CurvatureResultsJson(const CurvatureRun& run, const CurvatureRunOptions& options);
FlatnessSummary FlatnessSummaryFromJson(const nlohmann::json& results, const std::string& source);
nlohmann::json ComparisonJson(const FlatnessComparison& comparison);

}  // namespace tk::rockmass
