// Per-test temporary directories, removed when the test ends (kept with TK_KEEP_TEMP=1).
#pragma once

#include <filesystem>
#include <string>

namespace tk::testing {

class TempDir {
 public:
  TempDir();  // named after the running test
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

// Writes `bytes` to `path` (for hand-made bad inputs).
void WriteBytes(const std::filesystem::path& path, const std::string& bytes);
std::string ReadBytes(const std::filesystem::path& path);

}  // namespace tk::testing
