// Progress reporting for long steps. Libraries receive a Progress& and call Start/Advance/Finish;
// the tool decides how it is shown (stderr bar on a terminal, periodic plain lines otherwise, or
// nothing with --quiet). Advance() is thread-safe and cheap enough to call per item.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

namespace tk::core {

class Progress {
 public:
  virtual ~Progress() = default;
  // Begins a stage; `total` is the number of work items (0 when unknown).
  virtual void Start(const std::string& stage, std::uint64_t total) = 0;
  virtual void Advance(std::uint64_t items = 1) = 0;
  virtual void Finish() = 0;
  // Long loops poll this and stop early with tk::Error("cancelled") when it is true.
  virtual bool Cancelled() const { return false; }
};

// A Progress that shows nothing.
Progress& NullProgress();

// Renders to stderr: a bar with counts and ETA when stderr is a terminal, otherwise one plain line
// every `plain_interval_s` seconds. Nothing at all when `quiet`.
std::unique_ptr<Progress> MakeStderrProgress(const std::string& tool, bool quiet,
                                             double plain_interval_s = 5.0);

}  // namespace tk::core
