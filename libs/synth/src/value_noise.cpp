#include "tk/synth/value_noise.hpp"

#include <cmath>

namespace tk::synth {
namespace {

std::uint64_t Mix(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

double Fade(double t) { return t * t * t * (t * (t * 6.0 - 15.0) + 10.0); }

}  // namespace

double LatticeValue(std::uint64_t seed, std::uint64_t octave, std::int64_t i, std::int64_t j) {
  std::uint64_t h = Mix(seed + 0x9E3779B97F4A7C15ULL * (octave + 1));
  h = Mix(h ^ static_cast<std::uint64_t>(i) * 0xD6E8FEB86659FD93ULL);
  h = Mix(h ^ static_cast<std::uint64_t>(j) * 0xA0761D6478BD642FULL);
  return static_cast<double>(h >> 11) * 0x1.0p-52 - 1.0;
}

double ValueNoise2(std::uint64_t seed, std::uint64_t octave, double x, double y,
                   std::int64_t period_y) {
  const double fx = std::floor(x);
  const double fy = std::floor(y);
  const auto i0 = static_cast<std::int64_t>(fx);
  auto j0 = static_cast<std::int64_t>(fy);
  const double tx = Fade(x - fx);
  const double ty = Fade(y - fy);
  std::int64_t j1 = j0 + 1;
  if (period_y > 0) {
    j0 = ((j0 % period_y) + period_y) % period_y;
    j1 = ((j1 % period_y) + period_y) % period_y;
  }
  const double v00 = LatticeValue(seed, octave, i0, j0);
  const double v10 = LatticeValue(seed, octave, i0 + 1, j0);
  const double v01 = LatticeValue(seed, octave, i0, j1);
  const double v11 = LatticeValue(seed, octave, i0 + 1, j1);
  const double a = v00 + (v10 - v00) * tx;
  const double b = v01 + (v11 - v01) * tx;
  return a + (b - a) * ty;
}

}  // namespace tk::synth
