// Writing a point cloud chunk by chunk, for clouds too big for memory (synth writes 80 M points
// this way). The format follows the extension: .ply (binary little-endian, or as the options say)
// and .las. The point count is not needed up front: the header is patched on Close().
//
//   PointCloud schema;                   // no points: the normals/colours/fields every chunk has,
//   schema.origin = {500000, 4000000, 0};  // and the origin (and coordinate_type) of the chunks
//   schema.AddField("label", ScalarType::kUInt8);
//   PointCloudStreamWriter out("cloud.ply", schema);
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

#include "tk/io/point_cloud.hpp"
#include "tk/io/point_cloud_io.hpp"

namespace tk::io {

class PointCloudStreamWriter {
 public:
  // Throws tk::Error for an unknown extension, an unwritable directory or a schema with points.
  PointCloudStreamWriter(const std::filesystem::path& path, const PointCloud& schema,
                         const PointCloudWriteOptions& options = {});
  ~PointCloudStreamWriter();
  PointCloudStreamWriter(const PointCloudStreamWriter&) = delete;
  PointCloudStreamWriter& operator=(const PointCloudStreamWriter&) = delete;

  // Throws tk::Error when the chunk's origin, normals, colours or fields differ from the schema
  // or a coordinate is NaN/infinite.
  void Append(const PointCloud& chunk);
  void Close();

  std::uint64_t count() const;

  class Sink;  // one per format (internal)

 private:
  std::unique_ptr<Sink> sink_;
};

}  // namespace tk::io
