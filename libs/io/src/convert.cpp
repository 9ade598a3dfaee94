#include "tk/io/convert.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>

#include "tk/core/error.hpp"
#include "tk/io/las.hpp"
#include "tk/io/pcd.hpp"
#include "tk/io/ply.hpp"
#include "tk/io/xyz.hpp"

namespace tk::io {

bool ConvertOptions::Check(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (input.empty()) return fail("no input file");
  if (output.empty()) return fail("no output file (-o)");
  if (!format.empty()) {
    try {
      CloudFormatFromName(format);
    } catch (const tk::Error& e) {
      return fail(e.what());
    }
  }
  if (delimiter != 0 && delimiter != ',' && delimiter != ';' && delimiter != '\t' &&
      delimiter != ' ') {
    return fail("the delimiter must be one of , ; tab space");
  }
  LasWriteOptions las;
  las.scale_m = las_scale_m;
  las.point_format = las_point_format;
  return las.Check(why);
}

CloudFormat CloudFormatFromName(const std::string& name) {
  if (name == "ply") return CloudFormat::kPly;
  if (name == "las") return CloudFormat::kLas;
  if (name == "pcd") return CloudFormat::kPcd;
  if (name == "xyz" || name == "csv" || name == "txt") return CloudFormat::kXyz;
  throw UsageError("unknown format '" + name + "' (ply las pcd xyz csv txt)");
}

ConvertResult RunConvert(const ConvertOptions& options, tk::core::Progress& progress) {
  std::string why;
  if (!options.Check(&why)) throw UsageError(why);
  ConvertResult result;
  result.input_format = CloudFormatFromPath(options.input);
  result.output_format = options.format.empty() ? CloudFormatFromPath(options.output)
                                                : CloudFormatFromName(options.format);
  PointCloudReadOptions read;
  read.xyz.columns = options.columns;
  read.xyz.delimiter = options.delimiter;
  progress.Start("read", 0);
  const PointCloud cloud = ReadPointCloud(options.input, read);
  progress.Finish();
  result.points = cloud.size();

  progress.Start("write", 0);
  switch (result.output_format) {
    case CloudFormat::kPly: {
      PlyWriteOptions ply;
      if (options.ascii) ply.encoding = PlyEncoding::kAscii;
      WritePly(options.output, cloud, ply);
      break;
    }
    case CloudFormat::kLas: {
      LasWriteOptions las;
      las.scale_m = options.las_scale_m;
      las.point_format = options.las_point_format;
      las.extra_bytes = options.las_extra_bytes;
      WriteLas(options.output, cloud, las, &result.warnings);
      break;
    }
    case CloudFormat::kPcd: {
      PcdWriteOptions pcd;
      pcd.ascii = options.ascii;
      WritePcd(options.output, cloud, pcd);
      break;
    }
    case CloudFormat::kXyz: {
      XyzWriteOptions xyz;
      xyz.delimiter = options.delimiter;
      WriteXyz(options.output, cloud, xyz);
      break;
    }
  }
  progress.Finish();
  return result;
}

std::string CloudInfoJson(const PointCloud& cloud, CloudFormat format, const std::string& path) {
  using nlohmann::json;
  json info;
  info["path"] = path;
  info["format"] = CloudFormatName(format);
  info["count"] = cloud.size();
  info["origin"] = {cloud.origin.x(), cloud.origin.y(), cloud.origin.z()};
  info["coordinate_type"] = ScalarTypeName(cloud.coordinate_type);
  info["has_normals"] = cloud.has_normals();
  info["has_colors"] = cloud.has_colors();
  if (cloud.empty()) {
    info["bounds"] = {{"min", nullptr}, {"max", nullptr}};
  } else {
    Eigen::Vector3d lo = cloud.positions[0], hi = lo;
    for (const auto& p : cloud.positions) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    lo += cloud.origin;
    hi += cloud.origin;
    info["bounds"] = {{"min", {lo.x(), lo.y(), lo.z()}}, {"max", {hi.x(), hi.y(), hi.z()}}};
  }
  json fields = json::array();
  for (const auto& f : cloud.fields) {
    json entry = {{"name", f.name}, {"type", ScalarTypeName(f.type)}};
    if (f.values.empty()) {
      entry["min"] = nullptr;
      entry["max"] = nullptr;
    } else {
      const auto [lo, hi] = std::minmax_element(f.values.begin(), f.values.end());
      entry["min"] = *lo;
      entry["max"] = *hi;
    }
    fields.push_back(entry);
  }
  info["fields"] = fields;
  return info.dump(2) + "\n";
}

}  // namespace tk::io
