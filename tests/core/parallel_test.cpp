#include "tk/core/parallel.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace tk::core {
namespace {

TEST(ParallelFor, WritesEveryIndexOnce) {
  for (int threads : {1, 2, 4}) {
    SetThreadCount(threads);
    std::vector<int> hits(1000, 0);
    ParallelFor(0, 1000, [&](std::int64_t i) { ++hits[static_cast<std::size_t>(i)]; });
    EXPECT_EQ(std::count(hits.begin(), hits.end(), 1), 1000) << threads << " threads";
  }
  SetThreadCount(0);
}

// Later indices fail first in time (the low ones are slow), yet the error reported is always the
// lowest failing index, so a tool's message does not depend on scheduling.
TEST(ParallelFor, RethrowsTheLowestFailingIndex) {
  for (int threads : {1, 2, 4}) {
    SetThreadCount(threads);
    for (int repeat = 0; repeat < 3; ++repeat) {
      try {
        ParallelFor(0, 64, [](std::int64_t i) {
          if (i < 32) std::this_thread::sleep_for(std::chrono::milliseconds(1));
          if (i % 7 == 0 && i >= 21) throw std::runtime_error("item " + std::to_string(i));
        });
        FAIL() << "no exception";
      } catch (const std::runtime_error& e) {
        EXPECT_STREQ(e.what(), "item 21") << threads << " threads";
      }
    }
  }
  SetThreadCount(0);
}

}  // namespace
}  // namespace tk::core
