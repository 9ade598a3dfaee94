#include "tk/core/parallel.hpp"

#include <omp.h>

#include <atomic>
#include <exception>
#include <mutex>
#include <thread>

namespace tk::core {
namespace {
std::atomic<int> g_threads{0};
}

void SetThreadCount(int threads) {
  const int hw = static_cast<int>(std::thread::hardware_concurrency());
  g_threads = threads > 0 ? threads : (hw > 0 ? hw : 1);
  omp_set_num_threads(g_threads);
}

int ThreadCount() {
  if (g_threads == 0) SetThreadCount(0);
  return g_threads;
}

void ParallelFor(std::int64_t begin, std::int64_t end,
                 const std::function<void(std::int64_t)>& body) {
  if (end <= begin) return;
  // After a failure, items above the lowest failed index are skipped but those below still run,
  // so the error rethrown is always that of the lowest failing index: the same message at any
  // thread count and timing.
  std::exception_ptr error;
  std::int64_t error_index = end;
  std::mutex error_mutex;
  std::atomic<std::int64_t> first_failed{end};
#pragma omp parallel for schedule(static) num_threads(ThreadCount())
  for (std::int64_t i = begin; i < end; ++i) {
    if (i > first_failed.load(std::memory_order_relaxed)) continue;
    try {
      body(i);
    } catch (...) {
      std::lock_guard<std::mutex> lock(error_mutex);
      if (i < error_index) {
        error_index = i;
        error = std::current_exception();
        first_failed = i;
      }
    }
  }
  if (error) std::rethrow_exception(error);
}

}  // namespace tk::core
