// The `profiles` step as one call (tools/profiles, docs/profiles.md): preprocessing, centreline,
// sections, profile fits, accuracy, measures, over/under-break against a design and the
// deformation against a second epoch, plus the writers of its outputs.
//
// Memory: the whole cloud is held in memory (io::PointCloud, ~32 bytes a point with a label) and
// reduced by the voxel grid before the centreline; `max_points` refuses larger inputs with a clear
// error instead of swapping. Tiled streaming along the chainage is not implemented.
#pragma once

#include <filesystem>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <vector>

#include "tk/core/progress.hpp"
#include "tk/io/point_cloud.hpp"
#include "tk/tunnel/centreline.hpp"
#include "tk/tunnel/design.hpp"
#include "tk/tunnel/preprocess.hpp"
#include "tk/tunnel/section.hpp"

namespace tk::tunnel {

struct ProfilesOptions {
  PreprocessOptions preprocess;
  CentrelineOptions centreline;
  SectionPlacementOptions sections;
  ProfileFitOptions fit;
  std::optional<DesignProfile> design;
  // Design placement: the design origin sits on this alignment (a polyline in global
  // coordinates) when given, else at `design_offset` from the centreline point when given, else
  // at the floor centre of the fitted profile.
  std::vector<Eigen::Vector3d> design_alignment;
  std::optional<Eigen::Vector2d> design_offset;
  std::size_t max_points = 400'000'000;  // larger inputs are refused (in-memory processing)
  bool keep_points = false;              // keep every section's points (figures)

  bool Check(std::string* why) const;
};

struct SectionResult {
  Profile profile;
  std::optional<BreakResult> design;
  std::optional<Profile> epoch_b;
  std::optional<Deformation> deformation;
};

struct ProfilesResult {
  PreparedCloud cloud;  // points kept for the plan view
  CentrelineResult centreline;
  std::vector<SectionResult> sections;
  std::vector<std::string> warnings;
  std::size_t skipped_sections = 0;
  std::size_t epoch_b_points = 0;
};

// `cloud_b` (optional) is a second epoch in the same coordinates: its sections are cut with the
// planes of the first. Throws tk::Error naming the file for bad inputs (empty, NaN, not a
// tunnel, too big); sections with too few points are skipped with a warning.
ProfilesResult RunProfiles(const io::PointCloud& cloud, const std::string& source,
                           const ProfilesOptions& options, const io::PointCloud* cloud_b = nullptr,
                           const std::string& source_b = "",
                           core::Progress& progress = core::NullProgress());

// Outputs (docs/profiles.md "Outputs"). Coordinates are global (the local origin added back).
nlohmann::json ProfilesJson(const ProfilesResult& result, const ProfilesOptions& options);
void WriteProfilesCsv(const std::filesystem::path& path, const ProfilesResult& result);
void WriteSectionsCsv(const std::filesystem::path& path, const ProfilesResult& result);
void WriteProfilesDxf(const std::filesystem::path& path, const ProfilesResult& result);
// .ply, .csv or .dxf by extension.
void WriteCentreline(const std::filesystem::path& path, const ProfilesResult& result);
// A centreline polyline (CSV "x,y,z" with an optional header, or PLY) in global coordinates.
std::vector<Eigen::Vector3d> ReadPolyline3d(const std::filesystem::path& path);

}  // namespace tk::tunnel
