// Deterministic lattice value noise for procedural surfaces (tunnel wall roughness, roadway
// textures). The value at a lattice node is a hash of (seed, octave, i, j), so the field is a pure
// function of its arguments: any slab, thread or pixel can evaluate it independently and gets the
// same number. Between nodes the values are blended with the quintic fade 6t^5 - 15t^4 + 10t^3,
// which makes the field C2-smooth.
#pragma once

#include <cstdint>

namespace tk::synth {

// Hash of four integers to a double uniform in [-1, 1).
double LatticeValue(std::uint64_t seed, std::uint64_t octave, std::int64_t i, std::int64_t j);

// 2D value noise at (x, y) in lattice units, range (-1, 1). When period_y > 0 the field is
// periodic in y with that many lattice cells (node j and j + period_y are the same node), which
// closes a field wrapped around a tunnel profile.
double ValueNoise2(std::uint64_t seed, std::uint64_t octave, double x, double y,
                   std::int64_t period_y = 0);

}  // namespace tk::synth
