// The `convert` tool's logic (docs/convert.md): point clouds between PLY, LAS, PCD and XYZ/CSV,
// and a JSON summary of a cloud.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "tk/core/progress.hpp"
#include "tk/io/point_cloud_io.hpp"

namespace tk::io {

struct ConvertOptions {
  std::string input;
  std::string output;
  std::string format;                // output format (ply las pcd xyz); "" = from the extension
  bool ascii = false;                // PLY / PCD text output
  std::vector<std::string> columns;  // XYZ/CSV input columns, e.g. {"x","y","z","intensity"}
  char delimiter = 0;                // XYZ/CSV delimiter; 0 = detect (input) / by extension
  double las_scale_m = 0.001;        // LAS coordinate resolution, metres
  int las_point_format = -1;         // -1 = chosen from the cloud
  bool las_extra_bytes = true;       // LAS: keep other fields and normals as Extra Bytes

  bool Check(std::string* why) const;
};

struct ConvertResult {
  std::uint64_t points = 0;
  CloudFormat input_format = CloudFormat::kPly;
  CloudFormat output_format = CloudFormat::kPly;
  std::vector<std::string> warnings;  // what the output format renamed or dropped
};

// Reads options.input, writes options.output atomically. Throws tk::Error (data, exit 1) or
// tk::UsageError (options, exit 2); a failed run leaves no output.
ConvertResult RunConvert(const ConvertOptions& options, tk::core::Progress& progress);

// Output format by name ("ply", "las", "pcd", "xyz", "csv", "txt"); throws tk::UsageError.
CloudFormat CloudFormatFromName(const std::string& name);

// The JSON summary `convert --info` prints: format, path, count, bounds (global min/max), origin,
// coordinate_type, has_normals, has_colors, and fields [{name, type, min, max}] (null min/max for
// an empty cloud), pretty-printed with sorted keys.
std::string CloudInfoJson(const PointCloud& cloud, CloudFormat format, const std::string& path);

}  // namespace tk::io
