// Procedural noise for the synthetic scenes: integer hashing and gradient (Perlin-style) noise.
// Everything is a pure function of (seed, coordinates), so a scene is the same whatever the
// thread count or evaluation order. Internal to tk_synth.
#pragma once

#include <cmath>
#include <cstdint>

namespace tk::synth::noise {

// splitmix64 finaliser: a well-mixed 64-bit value from any 64-bit input.
inline std::uint64_t Mix(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

inline std::uint64_t Hash(std::uint64_t seed, std::int64_t a) {
  return Mix(seed + 0x9E3779B97F4A7C15ULL * (static_cast<std::uint64_t>(a) + 0x632BE59BD9B4E019ULL));
}
inline std::uint64_t Hash(std::uint64_t seed, std::int64_t a, std::int64_t b) {
  return Hash(Hash(seed, a), b);
}
inline std::uint64_t Hash(std::uint64_t seed, std::int64_t a, std::int64_t b, std::int64_t c) {
  return Hash(Hash(Hash(seed, a), b), c);
}

// Uniform in [0, 1) from a hash.
inline double Unit(std::uint64_t h) { return static_cast<double>(h >> 11) * 0x1.0p-53; }
// Uniform in [-1, 1) from a hash.
inline double Signed(std::uint64_t h) { return 2.0 * Unit(h) - 1.0; }

// Quintic fade 6t^5 - 15t^4 + 10t^3: C2, so sums of noise have continuous curvature.
inline double Fade(double t) { return t * t * t * (t * (t * 6.0 - 15.0) + 10.0); }

inline double Lerp(double a, double b, double t) { return a + (b - a) * t; }

inline double SmoothStep(double e0, double e1, double x) {
  double t = (x - e0) / (e1 - e0);
  t = t < 0.0 ? 0.0 : (t > 1.0 ? 1.0 : t);
  return t * t * (3.0 - 2.0 * t);
}

// Dot product of the lattice gradient at (i, j, k) with the offset (x, y, z). The gradient is
// one of the 12 cube-edge directions (Perlin 2002).
// One multiply-xor mix of the lattice coordinates (cheaper than Hash; enough for gradients).
inline std::uint64_t LatticeHash(std::uint64_t seed, std::int64_t i, std::int64_t j,
                                 std::int64_t k) {
  return Mix(seed ^ (static_cast<std::uint64_t>(i) * 0x9E3779B97F4A7C15ULL) ^
             (static_cast<std::uint64_t>(j) * 0xC2B2AE3D27D4EB4FULL) ^
             (static_cast<std::uint64_t>(k) * 0x165667B19E3779F9ULL));
}

inline double Grad(std::uint64_t seed, std::int64_t i, std::int64_t j, std::int64_t k, double x,
                   double y, double z) {
  switch ((LatticeHash(seed, i, j, k) >> 32) % 12) {
    case 0: return x + y;
    case 1: return -x + y;
    case 2: return x - y;
    case 3: return -x - y;
    case 4: return x + z;
    case 5: return -x + z;
    case 6: return x - z;
    case 7: return -x - z;
    case 8: return y + z;
    case 9: return -y + z;
    case 10: return y - z;
    default: return -y - z;
  }
}

// Gradient noise in 3D with unit lattice spacing; values roughly in [-1, 1], zero at lattice
// points, C2 everywhere.
inline double Gradient3(std::uint64_t seed, double x, double y, double z) {
  const double fx = std::floor(x), fy = std::floor(y), fz = std::floor(z);
  const auto i = static_cast<std::int64_t>(fx);
  const auto j = static_cast<std::int64_t>(fy);
  const auto k = static_cast<std::int64_t>(fz);
  const double dx = x - fx, dy = y - fy, dz = z - fz;
  const double u = Fade(dx), v = Fade(dy), w = Fade(dz);
  const double n000 = Grad(seed, i, j, k, dx, dy, dz);
  const double n100 = Grad(seed, i + 1, j, k, dx - 1, dy, dz);
  const double n010 = Grad(seed, i, j + 1, k, dx, dy - 1, dz);
  const double n110 = Grad(seed, i + 1, j + 1, k, dx - 1, dy - 1, dz);
  const double n001 = Grad(seed, i, j, k + 1, dx, dy, dz - 1);
  const double n101 = Grad(seed, i + 1, j, k + 1, dx - 1, dy, dz - 1);
  const double n011 = Grad(seed, i, j + 1, k + 1, dx, dy - 1, dz - 1);
  const double n111 = Grad(seed, i + 1, j + 1, k + 1, dx - 1, dy - 1, dz - 1);
  const double x00 = Lerp(n000, n100, u), x10 = Lerp(n010, n110, u);
  const double x01 = Lerp(n001, n101, u), x11 = Lerp(n011, n111, u);
  return Lerp(Lerp(x00, x10, v), Lerp(x01, x11, v), w);
}

// Gradient noise in 2D (a slice of the 3D noise).
inline double Gradient2(std::uint64_t seed, double x, double y) {
  return Gradient3(seed, x, y, 0.5);
}

}  // namespace tk::synth::noise
