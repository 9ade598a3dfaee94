// Sampling a TunnelScene like a handheld SLAM scanner, one slab of chainage at a time
// (docs/synth.md "tunnel: how points are sampled").
//
// For slab k, covering chainage [k slab_m, (k + 1) slab_m), with its own generator
// Rng::ForStream(seed, k) (so a slab's points do not depend on the other slabs or on the threads):
//  1. Surfaces are sampled on a jittered grid of cells: chainage cells of spacing / max_metric
//     and cells of `spacing` along the profile (wall) or the object's section outline; a sample is
//     kept with probability metric / max_metric, which makes the density uniform per square metre
//     on both sides of a curve. Finite objects (sleepers, carts, arches) also get their two end
//     faces, sampled on a grid of the section plane.
//  2. The scanner sees a sample from its position in the same section plane (s, h_t(s), v_t(s)),
//     or, for an end face, from cap_view_m along the tunnel on the side the face looks at.
//  3. A sample is dropped when the ray from the scanner stops inside an object (occlusion: the
//     shadow on the wall behind a duct, a pipe, a car), when it lies in the rock (an object
//     surface buried in the rough wall), or at random with keep probability
//     min(1, (full_density_range / range)^2) (density falling away from the trajectory).
//  4. The kept sample moves along the ray by N(0, noise_m + noise_per_m * range).
// Points are in the local frame (scene origin added on output), with fields `label`, `class`
// (TunnelClass ids) and `intensity` (uint16: albedo x (0.25 + 0.75 |cos incidence|) / (1 + (r/10)^2)).
#pragma once

#include <array>
#include <cstdint>

#include "tk/io/point_cloud.hpp"
#include "tk/synth/tunnel_scene.hpp"

namespace tk::synth {

struct SlabStats {
  std::uint64_t wall_samples = 0;    // wall/floor grid samples inside the tunnel
  std::uint64_t wall_occluded = 0;   // of those, hidden behind an object
  std::uint64_t thinned = 0;         // all surfaces: dropped by the range density
  std::uint64_t object_hidden = 0;   // object samples facing away, hidden or in the rock
  std::array<std::uint64_t, kTunnelClassCount> class_points{};

  void Add(const SlabStats& other);
  std::uint64_t points() const;
};

// An empty cloud with the fields every chunk has (label, class, intensity), the scene origin and
// double coordinates: the schema of the streaming writer.
io::PointCloud TunnelCloudSchema(const TunnelScene& scene);

// Number of slabs that cover the scene.
std::int64_t TunnelSlabCount(const TunnelScene& scene);

// The points of slab `slab`. Deterministic in (scene, seed, slab).
io::PointCloud SampleTunnelSlab(const TunnelScene& scene, std::uint64_t seed, std::int64_t slab,
                                SlabStats* stats = nullptr);

}  // namespace tk::synth
