#include "tk/core/memory.hpp"

#include <sys/resource.h>

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "tk/core/error.hpp"

namespace tk::core {
namespace {

std::optional<std::uint64_t> ParseNumber(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  std::uint64_t v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || end == s.data()) return std::nullopt;
  return v;
}

// The rest of the line that starts with `key` followed by `sep`, if any.
std::optional<std::string_view> LineValue(std::string_view text, std::string_view key, char sep) {
  std::size_t at = 0;
  while (at < text.size()) {
    std::size_t end = text.find('\n', at);
    if (end == std::string_view::npos) end = text.size();
    const std::string_view line = text.substr(at, end - at);
    if (line.size() > key.size() && line.substr(0, key.size()) == key && line[key.size()] == sep) {
      return line.substr(key.size() + 1);
    }
    at = end + 1;
  }
  return std::nullopt;
}

std::string ReadSmallFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) return {};
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Room under one resource limit given the process's current use of it (bytes).
std::optional<std::uint64_t> RlimitRoom(int resource, std::optional<std::uint64_t> used) {
  rlimit r{};
  if (::getrlimit(resource, &r) != 0 || r.rlim_cur == RLIM_INFINITY) return std::nullopt;
  const std::uint64_t limit = r.rlim_cur;
  const std::uint64_t u = used.value_or(0);
  return limit > u ? limit - u : 0;
}

// The process's own cgroup v2 folder (from /proc/self/cgroup "0::/path"), else the mount root.
std::string CgroupDir() {
  const std::string self = ReadSmallFile("/proc/self/cgroup");
  const auto path = LineValue(self, "0:", ':');
  if (path) {
    std::string dir = "/sys/fs/cgroup" + std::string(path->substr(0, path->find('\n')));
    if (std::ifstream(dir + "/memory.max")) return dir;
  }
  return "/sys/fs/cgroup";
}

}  // namespace

std::optional<std::uint64_t> ParseKbLine(std::string_view text, std::string_view key) {
  const auto value = LineValue(text, key, ':');
  if (!value) return std::nullopt;
  const auto kb = ParseNumber(*value);
  if (!kb) return std::nullopt;
  return *kb * 1024;
}

std::optional<std::uint64_t> ParseStatLine(std::string_view text, std::string_view key) {
  const auto value = LineValue(text, key, ' ');
  return value ? ParseNumber(*value) : std::nullopt;
}

std::optional<std::uint64_t> CgroupRoom(std::string_view max_text, std::string_view current_text,
                                        std::string_view stat_text) {
  const auto limit = ParseNumber(max_text);  // "max" (no limit) does not parse
  if (!limit) return std::nullopt;
  std::uint64_t used = ParseNumber(current_text).value_or(0);
  // The page cache the kernel can drop under the limit is not in use.
  used -= std::min(used, ParseStatLine(stat_text, "inactive_file").value_or(0));
  return *limit > used ? *limit - used : 0;
}

std::optional<std::uint64_t> AvailableMemoryBytes() {
  std::optional<std::uint64_t> best;
  auto take = [&](std::optional<std::uint64_t> v) {
    if (v && (!best || *v < *best)) best = v;
  };
  take(ParseKbLine(ReadSmallFile("/proc/meminfo"), "MemAvailable"));
  const std::string dir = CgroupDir();
  take(CgroupRoom(ReadSmallFile(dir + "/memory.max"), ReadSmallFile(dir + "/memory.current"),
                  ReadSmallFile(dir + "/memory.stat")));
  const std::string status = ReadSmallFile("/proc/self/status");
  take(RlimitRoom(RLIMIT_AS, ParseKbLine(status, "VmSize")));
  take(RlimitRoom(RLIMIT_DATA, ParseKbLine(status, "VmData")));
  return best;
}

std::string FormatBytes(std::uint64_t bytes) {
  char text[32];
  if (bytes >= 1000000000ULL) {
    std::snprintf(text, sizeof(text), "%.1f GB", static_cast<double>(bytes) / 1e9);
  } else {
    std::snprintf(text, sizeof(text), "%.0f MB", static_cast<double>(bytes) / 1e6);
  }
  return text;
}

void CheckMemory(const std::string& source, std::uint64_t needed, const std::string& what) {
  const char* off = std::getenv("TK_NO_MEMORY_CHECK");
  if (off != nullptr && std::string_view(off) == "1") return;
  const auto available = AvailableMemoryBytes();
  if (!available || needed <= *available) return;
  throw Error(source + ": needs about " + FormatBytes(needed) + " of memory for " + what + ", " +
              FormatBytes(*available) + " available (TK_NO_MEMORY_CHECK=1 skips this check)");
}

}  // namespace tk::core
