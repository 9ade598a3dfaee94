// Running the Debian `colmap` binary from interop tests (skipped when it is not installed).
#pragma once

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "tk/testing/temp_dir.hpp"

namespace tk::testing {

// The colmap executable on PATH, or empty.
inline std::filesystem::path FindColmap() {
  const char* path = std::getenv("PATH");
  if (!path) return {};
  std::stringstream dirs(path);
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    const std::filesystem::path candidate = std::filesystem::path(dir) / "colmap";
    std::error_code ec;
    if (std::filesystem::is_regular_file(candidate, ec)) return candidate;
  }
  return {};
}

struct ColmapRun {
  int exit_code = -1;
  std::string log;  // stdout and stderr
};

// Runs `colmap <args>` headless (QT_QPA_PLATFORM=offscreen) with its output in `log_path`.
inline ColmapRun RunColmap(const std::vector<std::string>& args,
                           const std::filesystem::path& log_path) {
  std::string command = "QT_QPA_PLATFORM=offscreen '" + FindColmap().string() + "'";
  for (const std::string& arg : args) command += " '" + arg + "'";
  command += " > '" + log_path.string() + "' 2>&1";
  ColmapRun run;
  const int status = std::system(command.c_str());
  run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128;
  run.log = ReadBytes(log_path);
  return run;
}

// The numbers `colmap model_analyzer` prints ("Cameras: 1", "Registered images: 10", ...), by
// label; a label it did not print is absent.
inline std::map<std::string, double> ParseModelAnalyzerLog(const std::string& log) {
  std::map<std::string, double> out;
  const std::regex line_re("(^|\\n)[^\\n]*?([A-Z][a-z ]+):\\s*([0-9.]+)(px)?\\s*(?=\\n|$)");
  for (auto it = std::sregex_iterator(log.begin(), log.end(), line_re); it != std::sregex_iterator();
       ++it) {
    out[(*it)[2]] = std::stod((*it)[3]);
  }
  return out;
}

}  // namespace tk::testing
