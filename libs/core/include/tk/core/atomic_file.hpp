// Outputs are written to a temporary file beside the target and renamed into place on Commit(),
// so a failed run never leaves a half-written file and never truncates an existing one.
#pragma once

#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>

namespace tk::core {

class AtomicFile {
 public:
  // Opens "<dir>/.<name>.tmp.<pid>.<n>" for binary writing. Throws tk::Error if the directory
  // does not exist or is not writable.
  explicit AtomicFile(std::filesystem::path final_path);
  ~AtomicFile();  // removes the temporary file unless Commit() succeeded
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  std::ostream& stream() { return stream_; }
  const std::filesystem::path& final_path() const { return final_path_; }
  const std::filesystem::path& temp_path() const { return temp_path_; }

  // Flushes, checks the stream for errors, renames over the final path. Throws tk::Error on any
  // failure (disk full, permissions), leaving the final path untouched.
  void Commit();

 private:
  std::filesystem::path final_path_;
  std::filesystem::path temp_path_;
  std::unique_ptr<char[]> buffer_;
  std::ofstream stream_;
  bool committed_ = false;
};

// Convenience: writes a whole file through `write` and commits it.
void WriteFileAtomically(const std::filesystem::path& path,
                         const std::function<void(std::ostream&)>& write);

// A directory output (e.g. a COLMAP model folder): files go into a temporary sibling directory,
// which replaces the final directory on Commit().
class AtomicDirectory {
 public:
  explicit AtomicDirectory(std::filesystem::path final_path);
  ~AtomicDirectory();
  AtomicDirectory(const AtomicDirectory&) = delete;
  AtomicDirectory& operator=(const AtomicDirectory&) = delete;

  const std::filesystem::path& path() const { return temp_path_; }  // write files here
  void Commit();

 private:
  std::filesystem::path final_path_;
  std::filesystem::path temp_path_;
  bool committed_ = false;
};

}  // namespace tk::core
