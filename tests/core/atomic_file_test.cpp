#include "tk/core/atomic_file.hpp"

#include <gtest/gtest.h>

#include "tk/core/error.hpp"
#include "tk/testing/temp_dir.hpp"

namespace tk::core {
namespace {

using tk::testing::ReadBytes;
using tk::testing::TempDir;
using tk::testing::WriteBytes;

TEST(AtomicFile, CommitReplacesTheTarget) {
  TempDir dir;
  const auto target = dir / "out.txt";
  WriteBytes(target, "old");
  {
    AtomicFile file(target);
    file.stream() << "new contents";
    EXPECT_EQ(ReadBytes(target), "old");  // nothing visible before Commit
    file.Commit();
  }
  EXPECT_EQ(ReadBytes(target), "new contents");
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir.path()), {}), 1);
}

TEST(AtomicFile, WithoutCommitLeavesTheOldFileAndNoTemporary) {
  TempDir dir;
  const auto target = dir / "out.txt";
  WriteBytes(target, "old");
  {
    AtomicFile file(target);
    file.stream() << "half";
  }
  EXPECT_EQ(ReadBytes(target), "old");
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir.path()), {}), 1);
}

TEST(AtomicFile, FailureInsideWriterLeavesNothing) {
  TempDir dir;
  const auto target = dir / "out.txt";
  EXPECT_THROW(WriteFileAtomically(target,
                                   [](std::ostream& out) {
                                     out << "partial";
                                     throw Error("boom");
                                   }),
               Error);
  EXPECT_FALSE(std::filesystem::exists(target));
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
}

TEST(AtomicFile, MissingDirectoryIsAClearError) {
  TempDir dir;
  try {
    AtomicFile file(dir / "no" / "such" / "out.txt");
    FAIL() << "expected tk::Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("does not exist"), std::string::npos) << e.what();
  }
}

TEST(AtomicDirectory, CommitMovesFilesIntoPlace) {
  TempDir dir;
  const auto target = dir / "model";
  {
    AtomicDirectory out(target);
    WriteBytes(out.path() / "cameras.txt", "c");
    EXPECT_FALSE(std::filesystem::exists(target));
    out.Commit();
  }
  EXPECT_EQ(ReadBytes(target / "cameras.txt"), "c");
  {
    AtomicDirectory out(target);
    WriteBytes(out.path() / "cameras.txt", "d");
  }  // abandoned: old content stays
  EXPECT_EQ(ReadBytes(target / "cameras.txt"), "c");
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir.path()), {}), 1);
}

TEST(AtomicDirectory, CommitReplacesSubfoldersAndKeepsOtherEntries) {
  TempDir dir;
  const auto target = dir / "scene";
  for (const std::string content : {"first", "second"}) {
    AtomicDirectory out(target);
    std::filesystem::create_directory(out.path() / "sparse");
    WriteBytes(out.path() / "sparse" / "points3D.txt", content);
    WriteBytes(out.path() / "scene.json", content);
    out.Commit();
  }
  EXPECT_EQ(ReadBytes(target / "sparse" / "points3D.txt"), "second");
  EXPECT_EQ(ReadBytes(target / "scene.json"), "second");
  WriteBytes(target / "notes.txt", "mine");
  {
    AtomicDirectory out(target);
    WriteBytes(out.path() / "scene.json", "third");
    out.Commit();
  }
  EXPECT_EQ(ReadBytes(target / "notes.txt"), "mine");
  EXPECT_EQ(ReadBytes(target / "sparse" / "points3D.txt"), "second");
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir.path()), {}), 1);
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(target), {}), 3);
}

}  // namespace
}  // namespace tk::core
