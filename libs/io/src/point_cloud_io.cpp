#include "tk/io/point_cloud_io.hpp"

#include <algorithm>
#include <cctype>

#include "tk/core/error.hpp"

namespace tk::io {

CloudFormat CloudFormatFromPath(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext == ".ply") return CloudFormat::kPly;
  if (ext == ".las") return CloudFormat::kLas;
  if (ext == ".pcd") return CloudFormat::kPcd;
  if (ext == ".xyz" || ext == ".txt" || ext == ".csv") return CloudFormat::kXyz;
  if (ext == ".laz") {
    throw Error(path.string() +
                ": compressed LAS (LAZ) is not supported; decompress with `laszip` or `pdal "
                "translate` first");
  }
  throw Error(path.string() + ": unknown point cloud format '" + ext +
              "' (known: .ply .las .pcd .xyz .txt .csv)");
}

const char* CloudFormatName(CloudFormat format) {
  switch (format) {
    case CloudFormat::kPly:
      return "ply";
    case CloudFormat::kLas:
      return "las";
    case CloudFormat::kPcd:
      return "pcd";
    case CloudFormat::kXyz:
      return "xyz";
  }
  return "?";
}

bool PointCloudWriteOptions::Check(std::string* why) const {
  return ply.Check(why) && las.Check(why) && xyz.Check(why);
}

PointCloud ReadPointCloud(const std::filesystem::path& path, const PointCloudReadOptions& options) {
  std::string why;
  if (!options.Check(&why)) throw UsageError(path.string() + ": " + why);
  switch (CloudFormatFromPath(path)) {
    case CloudFormat::kPly:
      return ReadPly(path);
    case CloudFormat::kLas:
      return ReadLas(path);
    case CloudFormat::kPcd:
      return ReadPcd(path);
    case CloudFormat::kXyz:
      return ReadXyz(path, options.xyz);
  }
  return {};
}

std::uint64_t ReadPointCloudChunks(const std::filesystem::path& path, std::size_t chunk_points,
                                   const std::function<void(const PointCloud& chunk)>& on_chunk,
                                   const PointCloudReadOptions& options) {
  std::string why;
  if (!options.Check(&why)) throw UsageError(path.string() + ": " + why);
  switch (CloudFormatFromPath(path)) {
    case CloudFormat::kPly:
      return ReadPlyChunks(path, chunk_points, on_chunk);
    case CloudFormat::kLas:
      return ReadLasChunks(path, chunk_points, on_chunk);
    case CloudFormat::kPcd:
      return ReadPcdChunks(path, chunk_points, on_chunk);
    case CloudFormat::kXyz:
      return ReadXyzChunks(path, chunk_points, on_chunk, options.xyz);
  }
  return 0;
}

void WritePointCloud(const std::filesystem::path& path, const PointCloud& cloud,
                     const PointCloudWriteOptions& options, std::vector<std::string>* notes) {
  std::string why;
  if (!options.Check(&why)) throw UsageError(path.string() + ": " + why);
  switch (CloudFormatFromPath(path)) {
    case CloudFormat::kPly:
      WritePly(path, cloud, options.ply);
      return;
    case CloudFormat::kLas:
      WriteLas(path, cloud, options.las, notes);
      return;
    case CloudFormat::kPcd:
      WritePcd(path, cloud, options.pcd);
      return;
    case CloudFormat::kXyz:
      WriteXyz(path, cloud, options.xyz);
      return;
  }
}

}  // namespace tk::io
