// `synth tunnel`: writes the tunnel cloud and its ground truth into a directory
// (docs/synth.md "tunnel"):
//   cloud.ply | cloud.las    the points (x y z double, label, class, intensity), streamed
//   centreline.csv / .ply    the true axis (through the section centre, H/2 above the floor)
//   design_profile.json/.csv the design section (parameters, pieces, polyline)
//   wall_profiles.csv        the rough wall at stations: chainage, angle, x, y, z, radius...
//   trajectory.csv           the scanner path
//   scene.json               options, class ids, object list, counts
//   preview_plan.png, preview_view.png   with `preview`: pictures of the cloud (tunnel_preview.hpp)
// The cloud is generated in slabs of chainage, `threads` slabs at a time, and appended in slab
// order, so the bytes do not depend on the thread count and memory stays O(slab).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include "tk/core/progress.hpp"
#include "tk/synth/lidar_sampler.hpp"
#include "tk/synth/tunnel_scene.hpp"

namespace tk::synth {

struct TunnelOutputOptions {
  std::string cloud_format = "ply";  // ply or las
  double station_step_m = 5.0;       // wall profile stations
  double angle_step_deg = 1.0;       // polar step of the wall profiles
  bool preview = false;              // also write preview_plan.png and preview_view.png

  bool Check(std::string* why) const;
};

struct TunnelSummary {
  SlabStats stats;
  std::uint64_t points = 0;
  double wall_fraction = 0.0;              // label 0 share
  std::int64_t slabs = 0;
  std::uint64_t max_slab_points = 0;       // largest single slab
  std::uint64_t max_buffered_points = 0;   // most points held in memory at once
  std::uintmax_t cloud_bytes = 0;
  std::filesystem::path cloud_path;
};

// Generates into `output_dir` (created or replaced atomically). Throws tk::UsageError for bad
// options, tk::Error for I/O failures (nothing is left behind then).
TunnelSummary RunSynthTunnel(const TunnelOptions& options, const TunnelOutputOptions& output,
                             std::uint64_t seed, const std::filesystem::path& output_dir,
                             core::Progress& progress);

}  // namespace tk::synth
