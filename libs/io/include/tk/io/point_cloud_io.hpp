// Reading and writing point clouds by file extension (docs/formats.md).
//
//   .ply                 PLY (ply.hpp)
//   .las                 LAS (las.hpp)
//   .pcd                 PCD (pcd.hpp)
//   .xyz .txt .csv       text columns (xyz.hpp)
//
// Unknown extensions are a tk::Error that lists the known ones.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "tk/io/las.hpp"
#include "tk/io/pcd.hpp"
#include "tk/io/ply.hpp"
#include "tk/io/point_cloud.hpp"
#include "tk/io/xyz.hpp"

namespace tk::io {

enum class CloudFormat : std::uint8_t { kPly, kLas, kPcd, kXyz };

// Throws tk::Error naming the file when the extension is not a known cloud format.
CloudFormat CloudFormatFromPath(const std::filesystem::path& path);
const char* CloudFormatName(CloudFormat format);

// Per-format write settings; each writer looks only at its own.
struct PointCloudWriteOptions {
  PlyWriteOptions ply;
  LasWriteOptions las;
  PcdWriteOptions pcd;
  XyzWriteOptions xyz;

  bool Check(std::string* why) const;
};

struct PointCloudReadOptions {
  XyzReadOptions xyz;

  bool Check(std::string* why) const { return xyz.Check(why); }
};

PointCloud ReadPointCloud(const std::filesystem::path& path,
                          const PointCloudReadOptions& options = {});
// Reads the cloud in chunks of at most `chunk_points` (by extension: ReadPlyChunks,
// ReadLasChunks, ReadPcdChunks, ReadXyzChunks), for clouds too big for memory; every chunk has
// the same origin and fields. What streams and what is read whole: each function's comment.
std::uint64_t ReadPointCloudChunks(const std::filesystem::path& path, std::size_t chunk_points,
                                   const std::function<void(const PointCloud& chunk)>& on_chunk,
                                   const PointCloudReadOptions& options = {});
// `notes` (optional) receives what the format renamed or could not hold (dropped).
void WritePointCloud(const std::filesystem::path& path, const PointCloud& cloud,
                     const PointCloudWriteOptions& options = {},
                     std::vector<std::string>* notes = nullptr);

}  // namespace tk::io
