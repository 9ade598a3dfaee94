// Preview pictures of a tunnel cloud, accumulated chunk by chunk while it streams (memory is the
// image, not the cloud): a plan view with the roof cut away and a perspective view from the
// start of the tunnel looking along it, points splatted with a depth test and coloured by class
// (docs/synth.md shows them).
#pragma once

#include <filesystem>
#include <memory>

#include "tk/io/point_cloud.hpp"
#include "tk/synth/tunnel_scene.hpp"

namespace tk::synth {

class TunnelPreview {
 public:
  // Views fitted to the scene; `width_px` is the plan view's width.
  TunnelPreview(const TunnelScene& scene, int width_px = 1600);
  ~TunnelPreview();
  TunnelPreview(const TunnelPreview&) = delete;
  TunnelPreview& operator=(const TunnelPreview&) = delete;

  // Adds a chunk (local coordinates, fields label/class/intensity as TunnelCloudSchema).
  void Add(const io::PointCloud& chunk);
  // Writes plan.png and view.png (PNG) into `dir`. Throws tk::Error on a write failure.
  void Write(const std::filesystem::path& plan_path, const std::filesystem::path& view_path) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tk::synth
