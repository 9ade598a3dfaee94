// Errors and exit codes shared by every library and tool.
//
// Library code throws tk::Error with a message that names the file and the problem; it never
// exits, aborts or prints. Each tool's main() runs inside tk::core::RunTool (cli.hpp), which turns
// the exception into "tool: error: <message>" on stderr and the exit code below.
#pragma once

#include <stdexcept>
#include <string>

namespace tk {

enum class ExitCode : int {
  kOk = 0,
  kDataError = 1,   // bad input data, failed computation, I/O failure
  kUsageError = 2,  // bad command line or options
};

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what, ExitCode code = ExitCode::kDataError)
      : std::runtime_error(what), code_(code) {}
  ExitCode code() const { return code_; }

 private:
  ExitCode code_;
};

// A usage error: wrong or inconsistent options. Exit code 2.
class UsageError : public Error {
 public:
  explicit UsageError(const std::string& what) : Error(what, ExitCode::kUsageError) {}
};

}  // namespace tk
