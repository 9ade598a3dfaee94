// The fuzz targets for the readers of a user's files other than point clouds (see
// file_reader_targets.cpp). tk::Error is the expected answer to bad bytes and propagates;
// anything else (a crash, a sanitizer report, another exception, a huge allocation, a hang) is a
// finding.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace tk::fuzz {

// The targets' names, as scripts/fuzz and fuzz/seeds/<name>/ spell them.
inline const std::vector<std::string>& FileReaderTargets() {
  static const std::vector<std::string> names = {
      "colmap_text", "colmap_binary", "colmap_database", "camera", "config", "design_polyline", "design_json",
      "alignment", "blast_design", "blast_rules", "rig", "glb", "traces", "sfm_markers", "segment_model", "twin_orthoview"};
  return names;
}

// Feeds the bytes to the target's reader(s); throws std::invalid_argument for an unknown name.
void RunFileReaderTarget(const std::string& target, const std::uint8_t* data, std::size_t size);

}  // namespace tk::fuzz
