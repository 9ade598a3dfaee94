// Writing a point cloud chunk by chunk, for clouds too big for memory (synth writes 80 M points
// this way). The format follows the extension: .ply (binary little-endian, or as the options say)
// and .las (point format from the schema unless options.las says: 8 with a `nir` field, 2/3 with
// colours, 0/1 without, by gps_time; offset = the origin rounded to whole km unless given). The
// point count is not needed up front: the header is patched on Close().
//
//   PointCloudSchema schema;             // what every chunk carries
//   schema.origin = {500000, 4000000, 0};
//   schema.normals = true;
//   schema.fields = {{"label", ScalarType::kUInt8}};
//   PointCloudStreamWriter out("cloud.ply", schema);   // or PointCloudSchema::Like(first_chunk)
//   for (...) out.Append(chunk);         // chunk: same origin, same layout as the schema
//   out.Close();                         // commits atomically
//
// Without Close() (an exception, a cancelled run) the destructor removes the partial output: the
// final path is created only by a successful Close(). For PLY the coordinate type is chosen at
// open time from the schema: double when schema.coordinate_type is double or any |origin|
// component >= 1e5 (or as options.ply.coordinates says).
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "tk/io/point_cloud.hpp"
#include "tk/io/point_cloud_io.hpp"

namespace tk::io {

struct PointCloudSchema {
  struct Field {
    std::string name;
    ScalarType type = ScalarType::kFloat32;
  };
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  ScalarType coordinate_type = ScalarType::kFloat32;
  bool normals = false;
  bool colors = false;
  std::vector<Field> fields;

  // The layout of `cloud` (origin, coordinate type, normals/colours when present, field names and
  // types); its points are not part of the schema.
  static PointCloudSchema Like(const PointCloud& cloud);
  // Whether `cloud` has this layout (the same origin included).
  bool Matches(const PointCloud& cloud, std::string* why) const;
};

class PointCloudStreamWriter {
 public:
  // Throws tk::Error for an unknown extension or an unwritable directory.
  PointCloudStreamWriter(const std::filesystem::path& path, const PointCloudSchema& schema,
                         const PointCloudWriteOptions& options = {});
  ~PointCloudStreamWriter();
  PointCloudStreamWriter(const PointCloudStreamWriter&) = delete;
  PointCloudStreamWriter& operator=(const PointCloudStreamWriter&) = delete;

  // Throws tk::Error when the chunk's origin, normals, colours or fields differ from the schema
  // or a coordinate is NaN/infinite.
  void Append(const PointCloud& chunk);
  void Close();

  std::uint64_t count() const;
  // What the format renamed or dropped (e.g. LAS without extra bytes drops normals).
  const std::vector<std::string>& notes() const;

  class Sink;  // one per format (internal)

 private:
  std::unique_ptr<Sink> sink_;
};

}  // namespace tk::io
