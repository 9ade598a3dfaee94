// The one preflight memory check of the cloud readers: before a reader allocates a whole cloud it
// states what that cloud will take, and a cloud that does not fit in the memory left stops with
// "<file>: needs about X GB of memory for N M points, Y GB available" (tk/core/memory.hpp).
// Private to tk_io.
#pragma once

#include <cstdint>

#include "input_file.hpp"

namespace tk::io::detail {

// Bytes of the in-memory PointCloud (point_cloud.hpp) of `points` points: 24 for the double
// positions, 12 for float normals, 3 for 8-bit colours, 8 for each scalar field, plus what the
// reader holds beside it per point (`scratch`, e.g. LAS's 16-bit colours before scaling).
std::uint64_t CloudBytes(std::uint64_t points, std::uint64_t fields, bool normals, bool colors,
                         std::uint64_t scratch = 0);

// Throws the error above when `bytes` (from CloudBytes) exceed the memory available.
void CheckCloudMemory(const InputFile& file, std::uint64_t points, std::uint64_t bytes);

}  // namespace tk::io::detail
