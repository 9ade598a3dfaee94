// The preflight memory check's parsing of /proc and cgroup text (pure functions on strings) and
// its error. No limit is lowered here: the sanitizer build runs these tests, and AddressSanitizer
// reserves far more address space than any RLIMIT_AS a test could set (the limit is tested on the
// real tool in tests/tools/convert_test.cpp).
#include "tk/core/memory.hpp"

#include <gtest/gtest.h>

#include <cstdlib>

#include "tk/core/error.hpp"

namespace tk::core {
namespace {

constexpr const char* kMeminfo =
    "MemTotal:       24576000 kB\n"
    "MemFree:        16000000 kB\n"
    "MemAvailable:   22000000 kB\n"
    "Buffers:          100000 kB\n";

TEST(Memory, ParsesMeminfoAndStatusLines) {
  EXPECT_EQ(ParseKbLine(kMeminfo, "MemAvailable"), 22000000ULL * 1024);
  EXPECT_EQ(ParseKbLine(kMeminfo, "MemTotal"), 24576000ULL * 1024);
  // A key must match whole: "Mem" is no line's key.
  EXPECT_FALSE(ParseKbLine(kMeminfo, "Mem").has_value());
  EXPECT_FALSE(ParseKbLine(kMeminfo, "SwapTotal").has_value());
  EXPECT_FALSE(ParseKbLine("", "MemAvailable").has_value());
  EXPECT_FALSE(ParseKbLine("MemAvailable:   lots kB\n", "MemAvailable").has_value());
  EXPECT_EQ(ParseKbLine("Name:\tconvert\nVmSize:\t  123456 kB\nVmData:\t 2048 kB", "VmData"),
            2048ULL * 1024);  // last line without a newline
}

TEST(Memory, CgroupRoomIsTheLimitLessUsageLessReclaimableCache) {
  const char* stat = "anon 1000\nfile 5000\ninactive_file 3000\nactive_file 2000\n";
  EXPECT_EQ(ParseStatLine(stat, "inactive_file"), 3000u);
  EXPECT_EQ(ParseStatLine(stat, "file"), 5000u);
  EXPECT_FALSE(ParseStatLine(stat, "shmem").has_value());
  // 8 GB limit, 6 GB charged of which 1 GB inactive page cache: 3 GB left.
  EXPECT_EQ(CgroupRoom("8000000000\n", "6000000000\n", "inactive_file 1000000000\n"),
            3000000000u);
  EXPECT_FALSE(CgroupRoom("max\n", "6000000000\n", "").has_value());  // no limit
  EXPECT_FALSE(CgroupRoom("", "", "").has_value());                    // no cgroup v2
  EXPECT_EQ(CgroupRoom("1000\n", "5000\n", ""), 0u);                   // over its limit
  EXPECT_EQ(CgroupRoom("1000\n", "", ""), 1000u);
}

TEST(Memory, FormatsBytesInDecimalUnits) {
  EXPECT_EQ(FormatBytes(7'900'000'000ULL), "7.9 GB");
  EXPECT_EQ(FormatBytes(512'000'000ULL), "512 MB");
  EXPECT_EQ(FormatBytes(0), "0 MB");
}

TEST(Memory, CheckNamesTheSourceTheNeedAndWhatIsAvailable) {
  ASSERT_TRUE(AvailableMemoryBytes().has_value());  // /proc/meminfo on Linux
  ::unsetenv("TK_NO_MEMORY_CHECK");
  EXPECT_NO_THROW(CheckMemory("small.las", 1000, "10 points"));
  const std::uint64_t huge = std::uint64_t{1} << 62;
  try {
    CheckMemory("scan.las", huge, "240.0 M points");
    FAIL() << "4.6 EB were reported as available";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.rfind("scan.las: needs about 4611686018.4 GB of memory for 240.0 M points, ", 0),
              0u)
        << m;
    EXPECT_NE(m.find(" available"), std::string::npos) << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
    EXPECT_EQ(e.code(), ExitCode::kDataError);
  }
  ::setenv("TK_NO_MEMORY_CHECK", "1", 1);
  EXPECT_NO_THROW(CheckMemory("scan.las", huge, "240.0 M points"));
  ::unsetenv("TK_NO_MEMORY_CHECK");
}

}  // namespace
}  // namespace tk::core
