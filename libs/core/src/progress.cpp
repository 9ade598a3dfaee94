#include "tk/core/progress.hpp"

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <mutex>

namespace tk::core {
namespace {

class NullProgressImpl final : public Progress {
 public:
  void Start(const std::string&, std::uint64_t) override {}
  void Advance(std::uint64_t) override {}
  void Finish() override {}
};

using Clock = std::chrono::steady_clock;

std::string FormatSeconds(double s) {
  char buf[32];
  const int total = static_cast<int>(s + 0.5);
  if (total >= 3600) {
    std::snprintf(buf, sizeof buf, "%dh%02dm", total / 3600, (total / 60) % 60);
  } else {
    std::snprintf(buf, sizeof buf, "%d:%02d", total / 60, total % 60);
  }
  return buf;
}

class StderrProgress final : public Progress {
 public:
  StderrProgress(std::string tool, bool terminal, double interval_s)
      : tool_(std::move(tool)), terminal_(terminal), interval_s_(interval_s) {}

  void Start(const std::string& stage, std::uint64_t total) override {
    std::lock_guard<std::mutex> lock(mutex_);
    stage_ = stage;
    total_ = total;
    done_ = 0;
    start_ = Clock::now();
    last_draw_ = start_;
    drawn_ = false;
  }

  void Advance(std::uint64_t items) override {
    const std::uint64_t done = done_.fetch_add(items) + items;
    const auto now = Clock::now();
    const double since_draw = std::chrono::duration<double>(now - last_draw_.load()).count();
    const double min_gap = terminal_ ? 0.1 : interval_s_;
    if (since_draw < min_gap) return;
    std::unique_lock<std::mutex> lock(mutex_, std::try_to_lock);
    if (!lock.owns_lock()) return;
    last_draw_ = now;
    Draw(done, now);
  }

  void Finish() override {
    std::lock_guard<std::mutex> lock(mutex_);
    const double elapsed = std::chrono::duration<double>(Clock::now() - start_).count();
    // Short stages stay silent: progress is for steps longer than a second.
    if (!drawn_ && elapsed < 1.0) return;
    if (terminal_) {
      std::fprintf(stderr, "\r\033[K%s: %s: %llu done in %s\n", tool_.c_str(), stage_.c_str(),
                   static_cast<unsigned long long>(done_.load()), FormatSeconds(elapsed).c_str());
    } else {
      std::fprintf(stderr, "%s: %s: %llu done in %.1f s\n", tool_.c_str(), stage_.c_str(),
                   static_cast<unsigned long long>(done_.load()), elapsed);
    }
    std::fflush(stderr);
  }

 private:
  void Draw(std::uint64_t done, Clock::time_point now) {
    const double elapsed = std::chrono::duration<double>(now - start_).count();
    if (elapsed < 1.0 && !drawn_) return;
    drawn_ = true;
    if (total_ > 0) {
      const double fraction = std::min(1.0, static_cast<double>(done) / total_);
      const double eta = fraction > 0 ? elapsed * (1 - fraction) / fraction : 0;
      if (terminal_) {
        constexpr int kWidth = 30;
        const int filled = static_cast<int>(fraction * kWidth);
        std::string bar(filled, '#');
        bar.resize(kWidth, '.');
        std::fprintf(stderr, "\r\033[K%s: %s [%s] %llu/%llu %3.0f%% ETA %s", tool_.c_str(),
                     stage_.c_str(), bar.c_str(), static_cast<unsigned long long>(done),
                     static_cast<unsigned long long>(total_), 100 * fraction,
                     FormatSeconds(eta).c_str());
      } else {
        std::fprintf(stderr, "%s: %s: %llu/%llu (%.0f%%), ETA %s\n", tool_.c_str(),
                     stage_.c_str(), static_cast<unsigned long long>(done),
                     static_cast<unsigned long long>(total_), 100 * fraction,
                     FormatSeconds(eta).c_str());
      }
    } else {
      std::fprintf(stderr, terminal_ ? "\r\033[K%s: %s: %llu" : "%s: %s: %llu\n", tool_.c_str(),
                   stage_.c_str(), static_cast<unsigned long long>(done));
    }
    std::fflush(stderr);
  }

  std::string tool_;
  bool terminal_;
  double interval_s_;
  std::mutex mutex_;
  std::string stage_;
  std::uint64_t total_ = 0;
  std::atomic<std::uint64_t> done_{0};
  Clock::time_point start_ = Clock::now();
  std::atomic<Clock::time_point> last_draw_{Clock::now()};
  bool drawn_ = false;
};

}  // namespace

Progress& NullProgress() {
  static NullProgressImpl instance;
  return instance;
}

std::unique_ptr<Progress> MakeStderrProgress(const std::string& tool, bool quiet,
                                             double plain_interval_s) {
  if (quiet) return std::make_unique<NullProgressImpl>();
  return std::make_unique<StderrProgress>(tool, ::isatty(STDERR_FILENO) != 0, plain_interval_s);
}

}  // namespace tk::core
