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
  throw Error(path.string() + ": unknown point cloud format '" + ext + "' (known: .ply)");
}

const char* CloudFormatName(CloudFormat format) {
  switch (format) {
    case CloudFormat::kPly:
      break;
  }
  return "ply";
}

bool PointCloudWriteOptions::Check(std::string* why) const { return ply.Check(why); }

PointCloud ReadPointCloud(const std::filesystem::path& path) {
  switch (CloudFormatFromPath(path)) {
    case CloudFormat::kPly:
      break;
  }
  return ReadPly(path);
}

void WritePointCloud(const std::filesystem::path& path, const PointCloud& cloud,
                     const PointCloudWriteOptions& options) {
  std::string why;
  if (!options.Check(&why)) throw UsageError(path.string() + ": " + why);
  switch (CloudFormatFromPath(path)) {
    case CloudFormat::kPly:
      break;
  }
  WritePly(path, cloud, options.ply);
}

}  // namespace tk::io
