// The per-format half of PointCloudStreamWriter. Private to tk_io.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "tk/io/las.hpp"
#include "tk/io/point_cloud_stream.hpp"

namespace tk::io {

class PointCloudStreamWriter::Sink {
 public:
  virtual ~Sink() = default;
  // `chunk` has been checked against the schema.
  virtual void Append(const PointCloud& chunk) = 0;
  virtual void Close() = 0;

  std::uint64_t count = 0;
  std::vector<std::string> notes;  // what the format renames or drops
};

namespace detail {

std::unique_ptr<PointCloudStreamWriter::Sink> MakePlyStreamSink(const std::filesystem::path& path,
                                                                const PointCloudSchema& schema,
                                                                const PlyWriteOptions& options);

std::unique_ptr<PointCloudStreamWriter::Sink> MakeLasStreamSink(const std::filesystem::path& path,
                                                                const PointCloudSchema& schema,
                                                                const LasWriteOptions& options);

}  // namespace detail
}  // namespace tk::io
