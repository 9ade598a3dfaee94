// End-to-end tests run the real binaries: RunTool("convert", {"a.ply", "-o", "b.las"}).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace tk::testing {

struct ToolResult {
  int exit_code = -1;
  std::string out;  // stdout
  std::string err;  // stderr
};

// Path of a built tool (from TK_BIN_DIR, set by ctest).
std::filesystem::path ToolPath(const std::string& tool);

// Runs the tool with the arguments (no shell), stdin from /dev/null, and collects its output.
ToolResult RunTool(const std::string& tool, const std::vector<std::string>& args);
// The same with the tool's address space limited (RLIMIT_AS, set in the child before exec), as
// `prlimit --as` or `ulimit -v` would.
ToolResult RunToolWithAddressLimit(const std::string& tool, const std::vector<std::string>& args,
                                   std::uint64_t address_space_bytes);

// The source tree the tests were built from (compiled in; TK_SOURCE_DIR overrides).
std::filesystem::path SourceDir();

// ../shared/datasets beside the source tree, or empty when it is absent (tests then GTEST_SKIP).
std::filesystem::path SharedDatasetsDir();

}  // namespace tk::testing
