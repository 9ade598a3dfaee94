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
  std::exception_ptr error;
  std::mutex error_mutex;
  std::atomic<bool> failed{false};
#pragma omp parallel for schedule(static) num_threads(ThreadCount())
  for (std::int64_t i = begin; i < end; ++i) {
    if (failed.load(std::memory_order_relaxed)) continue;
    try {
      body(i);
    } catch (...) {
      std::lock_guard<std::mutex> lock(error_mutex);
      if (!error) error = std::current_exception();
      failed = true;
    }
  }
  if (error) std::rethrow_exception(error);
}

}  // namespace tk::core
