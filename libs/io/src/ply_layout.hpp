// The PLY vertex/face record layout shared by the in-memory writer and the stream writer.
// Private to tk_io.
#pragma once

#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

#include "tk/io/ply.hpp"
#include "tk/io/point_cloud_stream.hpp"

namespace tk::io::detail {

struct PlyColumn {
  enum class Source : std::uint8_t { kPosition, kNormal, kColor, kField };
  std::string name;
  ScalarType type;
  Source source;
  int index;               // axis / channel / field index
  std::size_t offset = 0;  // byte offset in a binary record
};

struct PlyVertexLayout {
  std::vector<PlyColumn> columns;
  std::size_t stride = 0;  // binary record bytes
};

// Coordinates as double when asked, when the cloud says so, or when `max_abs_global` >= 1e5.
ScalarType ChooseCoordinateType(const PointCloudSchema& schema, CoordinatePrecision precision,
                                double max_abs_global);
double MaxAbsGlobalCoordinate(const PointCloud& cloud);

PlyVertexLayout MakePlyVertexLayout(const PointCloudSchema& schema, ScalarType coordinate_type);

struct PlyFaceInfo {
  std::uint64_t count = 0;
  const std::vector<ScalarField>* fields = nullptr;
};

// The header text up to and including "end_header\n". With `pad_to_bytes` > 0 a blank comment line
// before end_header makes the header exactly that long (for patching the count later); throws
// if it would not fit.
std::string PlyHeaderText(const PlyWriteOptions& options, const PlyVertexLayout& layout,
                          std::uint64_t vertex_count, const PlyFaceInfo* faces,
                          std::size_t pad_to_bytes = 0);

// The value column `c` writes for point i (global coordinates: origin added).
double PlyColumnValue(const PointCloud& cloud, const PlyColumn& c, std::size_t i);
// Throws tk::Error naming `source`, the field and the point when a field value of points
// [begin, end) does not fit the column's type.
void CheckPlyFieldsFit(const PointCloud& cloud, const PlyVertexLayout& layout, std::size_t begin,
                       std::size_t end, const std::string& source);

// Writes vertices [begin, end) of `cloud` in the layout and encoding. `source` names the output
// in errors (a field value that does not fit its type).
void WritePlyVertices(std::ostream& out, const PointCloud& cloud, const PlyVertexLayout& layout,
                      PlyEncoding encoding, const std::string& source);

}  // namespace tk::io::detail
