#include "tk/testing/run_tool.hpp"

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <stdexcept>

#include "tk/testing/temp_dir.hpp"

namespace tk::testing {

std::filesystem::path ToolPath(const std::string& tool) {
  const char* dir = std::getenv("TK_BIN_DIR");
  if (!dir) throw std::runtime_error("TK_BIN_DIR is not set (run the tests through ctest)");
  return std::filesystem::path(dir) / tool;
}

ToolResult RunTool(const std::string& tool, const std::vector<std::string>& args) {
  char out_name[] = "/tmp/tk-out-XXXXXX";
  char err_name[] = "/tmp/tk-err-XXXXXX";
  const int out_fd = ::mkstemp(out_name);
  const int err_fd = ::mkstemp(err_name);
  const std::string exe = ToolPath(tool).string();
  std::vector<char*> argv;
  argv.push_back(const_cast<char*>(exe.c_str()));
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);

  const pid_t pid = ::fork();
  if (pid == 0) {
    const int null_fd = ::open("/dev/null", O_RDONLY);
    ::dup2(null_fd, 0);
    ::dup2(out_fd, 1);
    ::dup2(err_fd, 2);
    ::execv(exe.c_str(), argv.data());
    ::_exit(127);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  ::close(out_fd);
  ::close(err_fd);
  ToolResult result;
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  result.out = ReadBytes(out_name);
  result.err = ReadBytes(err_name);
  ::unlink(out_name);
  ::unlink(err_name);
  return result;
}

std::filesystem::path SourceDir() {
  const char* src = std::getenv("TK_SOURCE_DIR");
  return src ? std::filesystem::path(src) : std::filesystem::path(TK_DEFAULT_SOURCE_DIR);
}

std::filesystem::path SharedDatasetsDir() {
  const auto dir = SourceDir().parent_path() / "shared" / "datasets";
  std::error_code ec;
  return std::filesystem::is_directory(dir, ec) ? dir : std::filesystem::path();
}

}  // namespace tk::testing
