// libFuzzer target for one point-cloud reader (chosen by TK_FUZZ_READER at compile time: ply,
// las, pcd, xyz). The reader gets the bytes as a file; tk::Error is the expected outcome for bad
// input, anything else (a crash, a sanitizer report, another exception, a huge allocation) is a
// finding.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>

#include "tk/core/error.hpp"
#include "tk/io/las.hpp"
#include "tk/io/pcd.hpp"
#include "tk/io/ply.hpp"
#include "tk/io/xyz.hpp"

namespace {

const std::filesystem::path& ScratchPath() {
  static const std::filesystem::path path = [] {
    const std::filesystem::path dir = std::filesystem::is_directory("/dev/shm")
                                          ? "/dev/shm"
                                          : std::filesystem::temp_directory_path();
    return dir / ("tk-fuzz-" + std::to_string(::getpid()) + ".bin");
  }();
  return path;
}

// The chunked readers get a small chunk so that the inputs cross chunk boundaries.
constexpr std::size_t kChunkPoints = 3;
void IgnoreChunk(const tk::io::PointCloud&) {}

// Each reader runs whole, then chunked (the chunked read runs only when the whole read accepted
// the bytes: both share their checks, so a file one refuses the other refuses too).
void Read(const std::filesystem::path& path) {
#if TK_FUZZ_READER_PLY
  tk::io::ReadPly(path);
  std::vector<std::string> notes;
  tk::io::ReadPlyMesh(path, &notes);
  tk::io::ReadPlyChunks(path, kChunkPoints, IgnoreChunk);
#elif TK_FUZZ_READER_LAS
  tk::io::ReadLas(path);
  tk::io::ReadLasChunks(path, kChunkPoints, IgnoreChunk);
#elif TK_FUZZ_READER_PCD
  tk::io::ReadPcd(path);
  tk::io::ReadPcdChunks(path, kChunkPoints, IgnoreChunk);
#elif TK_FUZZ_READER_XYZ
  tk::io::ReadXyz(path);
  tk::io::ReadXyzChunks(path, kChunkPoints, IgnoreChunk);
  tk::io::XyzReadOptions options;
  options.columns = {"x", "y", "z", "label", "r", "g", "b"};
  tk::io::ReadXyz(path, options);
#else
#error "define one TK_FUZZ_READER_<FORMAT>"
#endif
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto& path = ScratchPath();
  if (std::FILE* f = std::fopen(path.c_str(), "wb")) {
    if (size > 0) std::fwrite(data, 1, size, f);
    std::fclose(f);
  } else {
    return 0;
  }
  try {
    Read(path);
  } catch (const tk::Error&) {
    // the expected answer to bad bytes
  }
  return 0;
}
