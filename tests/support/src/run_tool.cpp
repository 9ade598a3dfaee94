#include "tk/testing/run_tool.hpp"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <functional>
#include <map>
#include <stdexcept>

#include "tk/testing/temp_dir.hpp"

namespace tk::testing {
namespace {

namespace fs = std::filesystem;

// What a file looked like before a run: its inode and its bytes' hash.
struct FileState {
  ino_t inode = 0;
  dev_t device = 0;
  off_t size = 0;
  std::size_t hash = 0;
};

constexpr std::size_t kMaxSnapshotFiles = 4000;
constexpr std::uintmax_t kMaxSnapshotBytes = 512ull << 20;

bool State(const fs::path& path, FileState* out) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) return false;
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  out->inode = st.st_ino;
  out->device = st.st_dev;
  out->size = st.st_size;
  out->hash = std::hash<std::string>{}(bytes);
  return true;
}

// Every existing file named by an argument (or "--opt=path"), and the files under every existing
// folder so named (up to a bound; /tmp and the like are not walked).
std::map<fs::path, FileState> Snapshot(const std::vector<std::string>& args) {
  std::map<fs::path, FileState> files;
  std::uintmax_t bytes = 0;
  auto add = [&](const fs::path& p) {
    if (files.size() >= kMaxSnapshotFiles || files.count(p)) return;
    std::error_code ec;
    const auto size = fs::file_size(p, ec);
    if (ec || bytes + size > kMaxSnapshotBytes) return;
    FileState st;
    if (State(p, &st)) {
      files[p] = st;
      bytes += size;
    }
  };
  for (const auto& arg : args) {
    std::string value = arg;
    if (arg.rfind("--", 0) == 0 && arg.find('=') != std::string::npos) value = arg.substr(arg.find('=') + 1);
    if (value.empty() || value[0] == '-') continue;
    const fs::path p(value);
    std::error_code ec;
    if (fs::is_regular_file(p, ec)) {
      add(p);
    } else if (fs::is_directory(p, ec)) {
      const fs::path canonical = fs::weakly_canonical(p, ec);
      if (canonical.empty() || std::distance(canonical.begin(), canonical.end()) < 3) continue;  // "/", "/tmp"
      for (fs::recursive_directory_iterator it(p, fs::directory_options::skip_permission_denied, ec), end;
           !ec && it != end && files.size() < kMaxSnapshotFiles; it.increment(ec)) {
        if (it->is_regular_file(ec)) add(it->path());
      }
    }
  }
  return files;
}

// Files the run changed in place: same inode, other bytes. An output replaced through
// tk::core::AtomicFile is a new inode (renamed over the path), so only an input, or an output
// written in place (which docs/cli.md rules out too), shows up here.
std::vector<std::string> ModifiedInPlace(const std::map<fs::path, FileState>& before) {
  std::vector<std::string> out;
  for (const auto& [path, was] : before) {
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0) continue;  // removed: not an in-place change
    if (st.st_ino != was.inode || st.st_dev != was.device) continue;  // replaced atomically
    FileState now;
    if (!State(path, &now) || now.size != was.size || now.hash != was.hash) out.push_back(path.string());
  }
  return out;
}

}  // namespace

std::filesystem::path ToolPath(const std::string& tool) {
  const char* dir = std::getenv("TK_BIN_DIR");
  if (!dir) throw std::runtime_error("TK_BIN_DIR is not set (run the tests through ctest)");
  return std::filesystem::path(dir) / tool;
}

namespace {

// address_space_bytes: 0 = no limit.
ToolResult Run(const std::string& tool, const std::vector<std::string>& args,
               std::uint64_t address_space_bytes) {
  char out_name[] = "/tmp/tk-out-XXXXXX";
  char err_name[] = "/tmp/tk-err-XXXXXX";
  const int out_fd = ::mkstemp(out_name);
  const int err_fd = ::mkstemp(err_name);
  const std::string exe = ToolPath(tool).string();
  const auto before = Snapshot(args);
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
    if (address_space_bytes > 0) {
      const rlimit limit{address_space_bytes, address_space_bytes};
      if (::setrlimit(RLIMIT_AS, &limit) != 0) ::_exit(126);
    }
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
  // Inputs are never modified (docs/cli.md): checked on every run of every e2e test. Every file an
  // argument names (and the files in a folder it names) was fingerprinted before the run; one the
  // tool changed in place fails the calling test.
  for (const auto& path : ModifiedInPlace(before)) {
    ADD_FAILURE() << tool << " changed the file " << path << " in place (an input, or an output not written atomically)";
  }
  return result;
}

}  // namespace

ToolResult RunTool(const std::string& tool, const std::vector<std::string>& args) {
  return Run(tool, args, 0);
}

ToolResult RunToolWithAddressLimit(const std::string& tool, const std::vector<std::string>& args,
                                   std::uint64_t address_space_bytes) {
  return Run(tool, args, address_space_bytes);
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
