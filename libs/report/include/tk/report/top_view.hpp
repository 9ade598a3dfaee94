// A plan view of a sparse reconstruction: points as dots and cameras as triangles pointing along
// their viewing direction, orthographic along `down` (the caller's "from above"). OpenCV draws it
// inside top_view.cpp; the writer is atomic and throws tk::Error when the file cannot be written.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

#include "tk/report/figures.hpp"

namespace tk::report {

struct TopView {
  std::string title;
  std::string unit = "units";  // of the scale bar drawn in the corner ("m", or "units")
  Eigen::Vector3d right = Eigen::Vector3d::UnitX();   // image x axis, in model coordinates
  Eigen::Vector3d forward = Eigen::Vector3d::UnitY(); // image y axis (up in the figure)
  std::vector<Eigen::Vector3d> points;
  std::vector<Rgb> point_colours;  // empty: grey
  std::vector<Eigen::Vector3d> camera_centers;
  std::vector<Eigen::Vector3d> camera_directions;  // unit viewing directions, one per camera
  std::vector<Eigen::Vector3d> reference_centers;  // optional second camera set (truth), hollow
  int width_px = 1200;
  std::size_t max_points = 50000;  // a deterministic subsample keeps the figure legible
};

void WriteTopViewPng(const std::filesystem::path& path, const TopView& view);

}  // namespace tk::report
