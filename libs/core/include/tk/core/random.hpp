// Deterministic random numbers. Every random step takes an Rng& seeded from --seed.
//
// std::uniform_real_distribution / std::normal_distribution are implementation-defined, so the
// same seed could give other numbers with another standard library; these draws are defined here
// from the raw 64-bit mt19937_64 stream, which the standard fixes exactly.
#pragma once

#include <cstdint>
#include <random>

namespace tk::core {

class Rng {
 public:
  explicit Rng(std::uint64_t seed) : engine_(seed) {}

  std::uint64_t Bits() { return engine_(); }
  // Uniform in [0, 1) with 53 random bits.
  double Uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  // Uniform integer in [0, n), n > 0 (Lemire's multiply-shift; bias below 2^-64 * n).
  std::uint64_t Index(std::uint64_t n);
  // Standard normal by the Box-Muller transform (both values are used).
  double Normal();
  double Normal(double mean, double sigma) { return mean + sigma * Normal(); }

  // A child generator for an independent stream (per tile, per thread) that does not depend on
  // how many draws the parent made before: derived from (seed, stream id).
  static Rng ForStream(std::uint64_t seed, std::uint64_t stream);

 private:
  std::mt19937_64 engine_;
  bool has_spare_ = false;
  double spare_ = 0.0;
};

}  // namespace tk::core
