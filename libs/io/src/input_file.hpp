// Reading a file in large blocks with every error naming the file and the byte offset. Private to
// tk_io; used by every reader.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace tk::io::detail {

class InputFile {
 public:
  // Throws tk::Error when the file is missing, a directory or unreadable.
  explicit InputFile(const std::filesystem::path& path);
  ~InputFile();
  InputFile(const InputFile&) = delete;
  InputFile& operator=(const InputFile&) = delete;

  const std::string& name() const { return name_; }
  std::uint64_t size() const { return size_; }

  // Reads up to `n` bytes at `offset`; returns the count read (short only at the end of file).
  std::size_t ReadAt(std::uint64_t offset, void* out, std::size_t n) const;
  // Reads exactly `n` bytes or throws "<file>: truncated <what> at byte <offset>".
  void ReadExactly(std::uint64_t offset, void* out, std::size_t n, const char* what) const;

  // "<file>: <message>" as a tk::Error.
  [[noreturn]] void Fail(const std::string& message) const;

 private:
  std::string name_;
  int fd_ = -1;
  std::uint64_t size_ = 0;
};

// Sequential access to a file region through a large buffer. Need(n) makes the next n bytes
// contiguous and returns a pointer to them; Consume(n) moves past them.
class BlockReader {
 public:
  static constexpr std::size_t kDefaultBlockBytes = std::size_t{4} << 20;

  BlockReader(const InputFile& file, std::uint64_t offset,
              std::size_t block_bytes = kDefaultBlockBytes);

  // Throws "<file>: truncated <what> at byte X (need N more bytes)" at the end of the file.
  const unsigned char* Need(std::size_t n, const char* what);
  void Consume(std::size_t n) { pos_ += n; }
  // Moves `n` bytes on; throws when that passes the end of the file.
  void Skip(std::uint64_t n, const char* what);
  // Bytes available in the buffer without reading (at least `n` after Need(n)).
  std::size_t Buffered() const { return end_ - pos_; }
  // Like Need but returns the count actually available (<= n) without throwing at end of file.
  std::size_t Fill(std::size_t n);
  const unsigned char* data() const { return buffer_.data() + pos_; }

  std::uint64_t offset() const { return base_ + pos_; }
  bool AtEnd();

  // Text: the next line without its "\n" / "\r\n"; false at the end of the file. Lines longer than
  // the block are an error.
  bool NextLine(std::string_view* line);

 private:
  void Refill(std::size_t want);

  const InputFile& file_;
  std::vector<unsigned char> buffer_;
  std::uint64_t base_;   // file offset of buffer_[0]
  std::size_t pos_ = 0;  // current position in buffer_
  std::size_t end_ = 0;  // valid bytes in buffer_
};

}  // namespace tk::io::detail
