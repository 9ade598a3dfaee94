// Shared by the reader tests: a read must throw tk::Error naming the file and the problem.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "tk/core/error.hpp"
#include "tk/testing/temp_dir.hpp"

namespace tk::io {

template <typename Read>
void ExpectIoError(const Read& read, const std::filesystem::path& path, const std::string& what) {
  try {
    read(path);
    ADD_FAILURE() << "no error for " << path << " (expected '" << what << "')";
  } catch (const tk::Error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(path.string()), std::string::npos) << message;
    EXPECT_NE(message.find(what), std::string::npos) << message;
  }
}

// The cases every reader shares: a missing file, an empty file, a directory, and a file of another
// format (`foreign` bytes, `foreign_what` expected in the message).
template <typename Read>
void ExpectCommonBadFiles(const Read& read, const std::filesystem::path& dir,
                          const std::string& ext, const std::string& foreign,
                          const std::string& foreign_what) {
  ExpectIoError(read, dir / ("missing" + ext), "no such file");
  tk::testing::WriteBytes(dir / ("empty" + ext), "");
  ExpectIoError(read, dir / ("empty" + ext), "empty file");
  std::filesystem::create_directory(dir / ("dir" + ext));
  ExpectIoError(read, dir / ("dir" + ext), "not a regular file");
  tk::testing::WriteBytes(dir / ("foreign" + ext), foreign);
  ExpectIoError(read, dir / ("foreign" + ext), foreign_what);
}

}  // namespace tk::io
