#include "cloud_memory.hpp"

#include <cstdio>

#include "tk/core/memory.hpp"

namespace tk::io::detail {

std::uint64_t CloudBytes(std::uint64_t points, std::uint64_t fields, bool normals, bool colors,
                         std::uint64_t scratch) {
  const std::uint64_t per_point =
      24 + (normals ? 12 : 0) + (colors ? 3 : 0) + 8 * fields + scratch;
  return points * per_point;
}

void CheckCloudMemory(const InputFile& file, std::uint64_t points, std::uint64_t bytes) {
  char count[32];
  if (points >= 1000000) {
    std::snprintf(count, sizeof(count), "%.1f M points", static_cast<double>(points) / 1e6);
  } else {
    std::snprintf(count, sizeof(count), "%llu points", static_cast<unsigned long long>(points));
  }
  core::CheckMemory(file.name(), bytes, count);
}

}  // namespace tk::io::detail
