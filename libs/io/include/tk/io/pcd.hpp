// PCL's PCD format, version 0.7 (and 0.6 headers) (docs/formats.md "PCD").
//
// Reading: DATA ascii, binary and binary_compressed (LZF, decompressed here). Fields x y z become
// positions, normal_x normal_y normal_z normals, rgb / rgba (4 bytes packed 0x00RRGGBB, as float
// or unsigned) colours; every other field a ScalarField with its type (I/U 1, 2, 4 bytes, F 4, 8;
// 8-byte integers as double); fields with COUNT > 1 become `name_0`, `name_1`, ...; `_` padding
// is skipped. VIEWPOINT is not applied. NaN coordinates (PCL's invalid points in organised
// clouds) are an error like every other reader's. Large coordinates: origin at the first point
// rounded to whole metres, as the PLY reader does.
//
// Writing: DATA binary (default) or ascii; x y z F 4 (F 8 when coordinates need double, as PLY),
// normal_x normal_y normal_z F 4, rgb F 4 packed as PCL writes it (ascii: the packed integer), then
// every field with its type. WIDTH = POINTS, HEIGHT 1. Atomic.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>

#include "tk/io/ply.hpp"
#include "tk/io/point_cloud.hpp"

namespace tk::io {

struct PcdWriteOptions {
  bool ascii = false;
  CoordinatePrecision coordinates = CoordinatePrecision::kAuto;
};

PointCloud ReadPcd(const std::filesystem::path& path);
// Reads the points in chunks of at most `chunk_points`, calling `on_chunk` with each, for clouds
// too big for memory: ascii and binary bodies stream in O(chunk) memory with the same points,
// fields and origin (the first point's, rounded) as ReadPcd; binary_compressed (one LZF block)
// is read whole and given as one chunk. Returns the point count. Errors as ReadPcd.
std::uint64_t ReadPcdChunks(const std::filesystem::path& path, std::size_t chunk_points,
                            const std::function<void(const PointCloud& chunk)>& on_chunk);
void WritePcd(const std::filesystem::path& path, const PointCloud& cloud,
              const PcdWriteOptions& options = {});

}  // namespace tk::io
