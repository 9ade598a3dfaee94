// Text point clouds: .xyz, .txt, .csv (docs/formats.md "XYZ / CSV").
//
// Reading: one point per line, values separated by commas, semicolons, tabs or spaces (detected
// from the first line unless given). The columns come from `columns`, else from a header line
// (a first line with a non-numeric value, optionally behind `//` or `#`), else they are
// x y z field_3 field_4 ... . Column names: x y z (any case); nx ny nz or normal_x normal_y
// normal_z; red green blue or r g b (integers 0-255); `_` or `skip` to ignore a column; any other
// name becomes a field. A field whose values are all integers is typed by its range (uchar,
// ushort, int), else double. Lines starting with `#` or `//` after the first are comments; blank
// lines are skipped. Errors name the file and the line. Large coordinates: origin at the first
// point rounded to whole metres.
//
// Writing: a header line with the column names, then one line per point: x y z (global, shortest
// exact double text), nx ny nz, red green blue, then every field, separated by `delimiter`
// (default: comma for .csv, space otherwise).
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "tk/io/point_cloud.hpp"

namespace tk::io {

struct XyzReadOptions {
  std::vector<std::string> columns;  // empty: header line or x y z field_3 ...
  char delimiter = 0;                // 0: detect; else ',' ';' '\t' or ' '

  bool Check(std::string* why) const;
};

struct XyzWriteOptions {
  char delimiter = 0;  // 0: ',' for .csv, ' ' otherwise
  bool header = true;  // the first line names the columns

  bool Check(std::string* why) const;
};

PointCloud ReadXyz(const std::filesystem::path& path, const XyzReadOptions& options = {});
// Reads the points in chunks of at most `chunk_points`, calling `on_chunk` with each, for clouds
// too big for memory: the same points and origin (the first point's, rounded) as ReadXyz, in
// O(chunk) memory. Fields are typed double in every chunk (ReadXyz types a field by all of its
// values, which a stream cannot know up front). Returns the point count. Errors as ReadXyz.
std::uint64_t ReadXyzChunks(const std::filesystem::path& path, std::size_t chunk_points,
                            const std::function<void(const PointCloud& chunk)>& on_chunk,
                            const XyzReadOptions& options = {});
void WriteXyz(const std::filesystem::path& path, const PointCloud& cloud,
              const XyzWriteOptions& options = {});

}  // namespace tk::io
