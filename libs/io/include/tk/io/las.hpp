// ASPRS LAS 1.0-1.4, uncompressed, point data record formats 0-3 and 6-8 (docs/formats.md "LAS").
// Formats 4, 5, 9 and 10 are read without their waveform packets.
//
// Reading: coordinates are X*scale + offset in double. When any coordinate has magnitude >= 1e5
// (UTM), `origin` is the header offset (or, if that lies far from the data, the centre of the
// header bounds rounded to whole km), so positions stay small and exact. Per-point fields, by name
// and type:
//   intensity (ushort), return_number, number_of_returns, classification (uchar),
//   gps_time (double, formats 1, 3, 6-8), nir (ushort, format 8),
//   and, only when not all zero: scan_angle_deg (float; formats 0-5 store whole degrees, 6-10
//   steps of 0.006 deg), user_data (uchar), point_source_id (ushort), scan_direction_flag,
//   edge_of_flight_line, classification_flags (synthetic 1, key-point 2, withheld 4, overlap 8),
//   scanner_channel (uchar).
// Extra bytes described by an Extra Bytes VLR (LASF_Spec 4) become fields with their names and
// types (scaled values as double); extra bytes named nx ny nz (float) become normals.
// RGB: LAS stores 16 bits per channel; colours are read as round(v / 257), the exact inverse of the
// writer's v = c * 257, and taken as they are when no channel in the file exceeds 255 (files
// that store 8-bit values).
// LAZ (compressed) files are recognised and refused with a message saying how to decompress them.
//
// Writing: LAS 1.2 for formats 0-3, 1.4 for 6-8. The format is chosen from the cloud unless
// given: 8 when there is a `nir` field, 6/7 when classification > 31 or returns > 7, else 0-3 by
// gps_time and colours. The `classification` field is written as classification, or else a
// `label` field (a note says so). Every other field, and normals (as nx ny nz), go into Extra Bytes
// (unless extra_bytes is off: then they are dropped, with a note). Coordinates are quantised with
// `scale_m` around an offset near the data; a cloud whose extent does not fit 32-bit integers at
// that scale is an error.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "tk/io/point_cloud.hpp"

namespace tk::io {

struct LasWriteOptions {
  double scale_m = 0.001;                 // coordinate resolution, metres
  std::optional<Eigen::Vector3d> offset;  // default: near the data, whole km
  int point_format = -1;                  // -1: chosen from the cloud; else 0-3 or 6-8
  bool extra_bytes = true;                // write non-standard fields and normals as Extra Bytes

  bool Check(std::string* why) const;
};

PointCloud ReadLas(const std::filesystem::path& path);

// Reads the points in chunks of at most `chunk_points`, calling `on_chunk` with each, in O(chunk)
// memory (clouds too big for it; profiles streams LAS this way). Every chunk has the same origin
// and the same fields: all standard fields of the point format (the empty ones are not dropped, as
// ReadLas drops them after seeing every point), and each chunk scales its own colours (8-bit
// values are kept when none in the chunk exceeds 255). Returns the point count. Errors as ReadLas.
std::uint64_t ReadLasChunks(const std::filesystem::path& path, std::size_t chunk_points,
                            const std::function<void(const PointCloud& chunk)>& on_chunk);

// `notes` (optional) receives what was renamed or dropped.
void WriteLas(const std::filesystem::path& path, const PointCloud& cloud,
              const LasWriteOptions& options = {}, std::vector<std::string>* notes = nullptr);

}  // namespace tk::io
