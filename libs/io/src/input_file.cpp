#include "input_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "tk/core/error.hpp"

namespace tk::io::detail {

InputFile::InputFile(const std::filesystem::path& path) : name_(path.string()) {
  fd_ = ::open(name_.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd_ < 0) {
    const int err = errno;
    if (err == ENOENT) throw Error(name_ + ": no such file");
    throw Error(name_ + ": cannot open: " + std::strerror(err));
  }
  struct stat st {};
  if (::fstat(fd_, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd_);
    fd_ = -1;
    throw Error(name_ + ": not a regular file");
  }
  size_ = static_cast<std::uint64_t>(st.st_size);
#ifdef POSIX_FADV_SEQUENTIAL
  ::posix_fadvise(fd_, 0, 0, POSIX_FADV_SEQUENTIAL);
#endif
}

InputFile::~InputFile() {
  if (fd_ >= 0) ::close(fd_);
}

std::size_t InputFile::ReadAt(std::uint64_t offset, void* out, std::size_t n) const {
  std::size_t done = 0;
  auto* bytes = static_cast<char*>(out);
  while (done < n) {
    const ssize_t got = ::pread(fd_, bytes + done, n - done, static_cast<off_t>(offset + done));
    if (got < 0) {
      if (errno == EINTR) continue;
      Fail("read error at byte " + std::to_string(offset + done) + ": " + std::strerror(errno));
    }
    if (got == 0) break;
    done += static_cast<std::size_t>(got);
  }
  return done;
}

void InputFile::ReadExactly(std::uint64_t offset, void* out, std::size_t n,
                            const char* what) const {
  if (ReadAt(offset, out, n) != n) {
    Fail(std::string("truncated ") + what + " at byte " + std::to_string(offset) + " (file has " +
         std::to_string(size_) + " bytes)");
  }
}

void InputFile::Fail(const std::string& message) const { throw Error(name_ + ": " + message); }

BlockReader::BlockReader(const InputFile& file, std::uint64_t offset, std::size_t block_bytes)
    : file_(file), base_(offset) {
  // Small files get a buffer of their size (+1 so that the end of file is seen in one read).
  const std::uint64_t remaining = file.size() - std::min(file.size(), offset);
  buffer_.resize(static_cast<std::size_t>(std::min<std::uint64_t>(block_bytes, remaining + 1)));
}

void BlockReader::Refill(std::size_t want) {
  // Move the unread tail to the front, grow if one request is larger than the buffer, read more.
  const std::size_t tail = end_ - pos_;
  if (pos_ > 0) {
    std::memmove(buffer_.data(), buffer_.data() + pos_, tail);
    base_ += pos_;
    pos_ = 0;
    end_ = tail;
  }
  if (want > buffer_.size()) buffer_.resize(want);
  end_ += file_.ReadAt(base_ + end_, buffer_.data() + end_, buffer_.size() - end_);
}

std::size_t BlockReader::Fill(std::size_t n) {
  if (end_ - pos_ < n) Refill(n);
  return std::min(n, end_ - pos_);
}

const unsigned char* BlockReader::Need(std::size_t n, const char* what) {
  if (Fill(n) < n) {
    file_.Fail(std::string("truncated ") + what + " at byte " + std::to_string(offset()) +
               " (need " + std::to_string(n) + " bytes, file ends after " +
               std::to_string(end_ - pos_) + ")");
  }
  return buffer_.data() + pos_;
}

void BlockReader::Skip(std::uint64_t n, const char* what) {
  if (n <= end_ - pos_) {
    pos_ += n;
    return;
  }
  const std::uint64_t target = offset() + n;
  if (target > file_.size() || target < offset()) {
    file_.Fail(std::string("truncated ") + what + " at byte " + std::to_string(offset()) +
               " (need " + std::to_string(n) + " bytes, file has " + std::to_string(file_.size()) +
               ")");
  }
  base_ = target;
  pos_ = end_ = 0;
}

bool BlockReader::AtEnd() { return Fill(1) == 0; }

bool BlockReader::NextLine(std::string_view* line) {
  for (std::size_t scanned = 0;;) {
    const auto* begin = buffer_.data() + pos_;
    const std::size_t avail = end_ - pos_;
    const void* nl = std::memchr(begin + scanned, '\n', avail - scanned);
    if (nl != nullptr) {
      std::size_t len = static_cast<const unsigned char*>(nl) - begin;
      const std::size_t consumed = len + 1;
      if (len > 0 && begin[len - 1] == '\r') --len;
      *line = std::string_view(reinterpret_cast<const char*>(begin), len);
      pos_ += consumed;
      return true;
    }
    scanned = avail;
    if (avail >= buffer_.size() && pos_ == 0) {
      file_.Fail("line longer than " + std::to_string(buffer_.size()) + " bytes at byte " +
                 std::to_string(offset()));
    }
    const std::size_t before = avail;
    Refill(avail + 1);
    scanned = before;
    if (end_ - pos_ == before) {  // end of file: the last line has no newline
      if (before == 0) return false;
      std::size_t len = before;
      const auto* b = buffer_.data() + pos_;
      if (b[len - 1] == '\r') --len;
      *line = std::string_view(reinterpret_cast<const char*>(b), len);
      pos_ += before;
      return true;
    }
  }
}

}  // namespace tk::io::detail
