#include "tk/core/log.hpp"

#include <cstdio>
#include <mutex>

namespace tk::core {
namespace {
std::mutex g_mutex;
std::string g_tool = "tunnelkit";
bool g_quiet = false;
}  // namespace

void SetLogTool(const std::string& tool, bool quiet) {
  std::lock_guard<std::mutex> lock(g_mutex);
  g_tool = tool;
  g_quiet = quiet;
}

void LogWarning(const std::string& message) {
  std::lock_guard<std::mutex> lock(g_mutex);
  std::fprintf(stderr, "%s: warning: %s\n", g_tool.c_str(), message.c_str());
}

void LogInfo(const std::string& message) {
  std::lock_guard<std::mutex> lock(g_mutex);
  if (!g_quiet) std::fprintf(stderr, "%s: %s\n", g_tool.c_str(), message.c_str());
}

}  // namespace tk::core
