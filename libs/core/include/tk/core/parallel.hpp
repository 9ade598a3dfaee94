// Threading: one place decides how many threads a run uses (--threads, default all cores).
#pragma once

#include <cstdint>
#include <functional>

namespace tk::core {

// Sets the thread count for the process (0 = all cores). Called once by the tool from --threads.
void SetThreadCount(int threads);
int ThreadCount();

// Calls body(i) for i in [begin, end) on ThreadCount() threads, in static chunks so results that
// are written by index are deterministic. When bodies throw, the exception of the lowest failing
// index is rethrown here (items above it may be skipped), whatever the thread count.
void ParallelFor(std::int64_t begin, std::int64_t end,
                 const std::function<void(std::int64_t)>& body);

}  // namespace tk::core
