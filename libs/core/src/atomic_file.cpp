#include "tk/core/atomic_file.hpp"

#include <unistd.h>

#include <atomic>
#include <system_error>

#include "tk/core/error.hpp"

namespace tk::core {
namespace {

constexpr std::size_t kStreamBufferBytes = 1 << 20;  // large writes dominate: PLY/LAS bodies

std::filesystem::path TempSibling(const std::filesystem::path& final_path) {
  static std::atomic<unsigned> counter{0};
  std::filesystem::path dir = final_path.parent_path();
  if (dir.empty()) dir = ".";
  const std::string name = "." + final_path.filename().string() + ".tmp." +
                           std::to_string(::getpid()) + "." + std::to_string(counter++);
  return dir / name;
}

void CheckParentDirectory(const std::filesystem::path& final_path) {
  std::filesystem::path dir = final_path.parent_path();
  if (dir.empty()) return;
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) {
    throw Error("cannot write '" + final_path.string() + "': directory '" + dir.string() +
                "' does not exist");
  }
}

}  // namespace

AtomicFile::AtomicFile(std::filesystem::path final_path)
    : final_path_(std::move(final_path)), temp_path_(TempSibling(final_path_)) {
  CheckParentDirectory(final_path_);
  if (std::filesystem::is_directory(final_path_)) {
    throw Error("cannot write '" + final_path_.string() + "': it is a directory");
  }
  buffer_.reset(new char[kStreamBufferBytes]);
  stream_.rdbuf()->pubsetbuf(buffer_.get(), kStreamBufferBytes);
  stream_.open(temp_path_, std::ios::binary | std::ios::trunc);
  if (!stream_) {
    throw Error("cannot write '" + final_path_.string() + "': cannot create a file in '" +
                temp_path_.parent_path().string() + "'");
  }
}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    stream_.close();
    std::error_code ec;
    std::filesystem::remove(temp_path_, ec);
  }
}

void AtomicFile::Commit() {
  stream_.flush();
  const bool ok = static_cast<bool>(stream_);
  stream_.close();
  if (!ok || stream_.fail()) {
    throw Error("cannot write '" + final_path_.string() + "': write failed (disk full?)");
  }
  std::error_code ec;
  std::filesystem::rename(temp_path_, final_path_, ec);
  if (ec) {
    throw Error("cannot write '" + final_path_.string() + "': " + ec.message());
  }
  committed_ = true;
}

void WriteFileAtomically(const std::filesystem::path& path,
                         const std::function<void(std::ostream&)>& write) {
  AtomicFile file(path);
  write(file.stream());
  file.Commit();
}

AtomicDirectory::AtomicDirectory(std::filesystem::path final_path)
    : final_path_(std::move(final_path)), temp_path_(TempSibling(final_path_)) {
  CheckParentDirectory(final_path_);
  std::error_code ec;
  std::filesystem::create_directory(temp_path_, ec);
  if (ec) {
    throw Error("cannot write '" + final_path_.string() + "': " + ec.message());
  }
}

AtomicDirectory::~AtomicDirectory() {
  if (!committed_) {
    std::error_code ec;
    std::filesystem::remove_all(temp_path_, ec);
  }
}

void AtomicDirectory::Commit() {
  std::error_code ec;
  if (std::filesystem::exists(final_path_, ec)) {
    if (!std::filesystem::is_directory(final_path_, ec)) {
      throw Error("cannot write '" + final_path_.string() + "': it exists and is not a directory");
    }
    // Replace the old folder's entries only after every new file is complete. Entries the new
    // output does not have are left alone (the folder may hold the user's other files).
    for (const auto& entry : std::filesystem::directory_iterator(temp_path_)) {
      const auto target = final_path_ / entry.path().filename();
      std::filesystem::path old_aside;
      if (std::filesystem::is_directory(target, ec) ||
          (entry.is_directory(ec) && std::filesystem::exists(target, ec))) {
        // rename() cannot replace a non-empty folder: move the old one aside, drop it after.
        old_aside = TempSibling(target);
        std::filesystem::rename(target, old_aside, ec);
        if (ec) throw Error("cannot replace '" + target.string() + "': " + ec.message());
      }
      std::filesystem::rename(entry.path(), target, ec);
      if (ec) throw Error("cannot write '" + target.string() + "': " + ec.message());
      if (!old_aside.empty()) std::filesystem::remove_all(old_aside, ec);
    }
    std::filesystem::remove(temp_path_, ec);
  } else {
    std::filesystem::rename(temp_path_, final_path_, ec);
    if (ec) throw Error("cannot write '" + final_path_.string() + "': " + ec.message());
  }
  committed_ = true;
}

}  // namespace tk::core
