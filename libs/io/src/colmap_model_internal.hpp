// Shared by the COLMAP model reader/writers (colmap_model.cpp, colmap_text.cpp,
// colmap_binary.cpp). Private to tk_io.
#pragma once

#include <algorithm>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include "tk/io/colmap_model.hpp"

namespace tk::io::detail {

// Files of each format, in COLMAP's names.
inline constexpr const char* kColmapFiles[] = {"cameras", "images", "points3D"};

// Reads the three files of one format into `model` (unvalidated; the caller validates).
ColmapModel ReadColmapText(const std::filesystem::path& dir);
ColmapModel ReadColmapBinary(const std::filesystem::path& dir);
// Write the three files into `dir` (an existing folder) with plain file streams.
void WriteColmapText(const std::filesystem::path& dir, const ColmapModel& model);
void WriteColmapBinary(const std::filesystem::path& dir, const ColmapModel& model);

// The quaternion a reader stores / a writer writes: unchanged when of unit norm within 1e-12,
// normalised otherwise. Throws tk::Error (naming `where`) when zero or not finite.
Eigen::Quaterniond CanonicalQuaternion(const Eigen::Quaterniond& q, const std::string& where);

// The ids of `map` in write order: those of `order` still present (first occurrence), then the
// rest ascending.
template <typename Map, typename Id>
std::vector<Id> WriteOrder(const Map& map, const std::vector<Id>& order) {
  std::vector<Id> ids;
  ids.reserve(map.size());
  std::set<Id> seen;
  for (const Id id : order) {
    if (map.count(id) != 0 && seen.insert(id).second) ids.push_back(id);
  }
  for (const auto& entry : map) {
    if (seen.count(entry.first) == 0) ids.push_back(entry.first);
  }
  return ids;
}

}  // namespace tk::io::detail
