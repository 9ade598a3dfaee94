// Diagnostics on stderr: warnings and info lines prefixed by the tool name. stdout is for data.
#pragma once

#include <string>

namespace tk::core {

// Set once by the tool; before that messages are prefixed "tunnelkit".
void SetLogTool(const std::string& tool, bool quiet);
// "tool: warning: ..." on stderr (shown even with --quiet: warnings matter).
void LogWarning(const std::string& message);
// "tool: ..." on stderr unless --quiet.
void LogInfo(const std::string& message);

}  // namespace tk::core
