// Preflight memory check: a tool that is about to hold a whole input in memory first compares what
// it needs with what this process may still take, and stops with a one-line error instead of
// being killed half-way (docs/cli.md "Memory").
//
// Available = the smallest of /proc/meminfo MemAvailable, the cgroup v2 limit (memory.max) minus
// the group's usage without its reclaimable file cache, and RLIMIT_AS / RLIMIT_DATA minus the
// process's current virtual size / data size. Whatever cannot be read is left out; when nothing
// can be read the check passes. TK_NO_MEMORY_CHECK=1 in the environment turns the check off.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace tk::core {

// The value of a "Key:   1234 kB" line of /proc/meminfo or /proc/self/status, in bytes.
std::optional<std::uint64_t> ParseKbLine(std::string_view text, std::string_view key);
// The value of a "key 1234" line of cgroup v2 memory.stat (bytes).
std::optional<std::uint64_t> ParseStatLine(std::string_view text, std::string_view key);
// Room left in a cgroup v2 group from its memory.max ("max" = no limit: nullopt), memory.current
// and memory.stat texts: max - (current - inactive_file), 0 when over.
std::optional<std::uint64_t> CgroupRoom(std::string_view max_text, std::string_view current_text,
                                        std::string_view stat_text);

// Bytes this process may still allocate (the smallest of the sources above), nullopt when none
// is known.
std::optional<std::uint64_t> AvailableMemoryBytes();

// "7.9 GB" (1e9 bytes), "512 MB" below 1 GB.
std::string FormatBytes(std::uint64_t bytes);

// Throws tk::Error "<source>: needs about X GB of memory for <what>, Y GB available" when `needed`
// bytes exceed AvailableMemoryBytes(); does nothing when TK_NO_MEMORY_CHECK=1 or nothing is known.
void CheckMemory(const std::string& source, std::uint64_t needed, const std::string& what);

}  // namespace tk::core
