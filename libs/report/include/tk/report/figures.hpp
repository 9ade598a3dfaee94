// PNG figures the analysis tools write beside their reports: bar charts (histograms), equal-area
// stereonets and orthographic views of a mesh coloured per face. OpenCV draws them inside
// figures.cpp only; this header is plain data. Every writer is atomic (tk::core::AtomicFile) and
// throws tk::Error when the file cannot be written.
#pragma once

#include <Eigen/Core>
#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "tk/io/point_cloud.hpp"

namespace tk::report {

using Rgb = std::array<unsigned char, 3>;

// A categorical colour for set / class `index` (Tableau-10 like); grey for index < 0.
Rgb CategoryColour(int index);

struct BarChart {
  std::string title, x_label, y_label;
  double x_min = 0, x_max = 1;     // the bars split [x_min, x_max] evenly
  std::vector<double> values;      // bar heights
  std::vector<double> markers;     // vertical lines at these x (class thresholds)
  std::vector<Rgb> bar_colours;    // per bar, or empty for one colour
};
void WriteBarChartPng(const std::filesystem::path& path, const BarChart& chart);

struct StereonetSet {
  Eigen::Vector3d pole = Eigen::Vector3d::UnitZ();  // upward unit normal, x east y north z up
  std::string label;                                // e.g. "S1 65/358"
};
struct Stereonet {
  std::string title;
  std::vector<Eigen::Vector3d> poles;  // upward normals (ENU) of the facets
  std::vector<double> weights;         // facet areas (for the density contours)
  std::vector<int> pole_set;           // set per pole (-1 noise), colours the dots
  std::vector<StereonetSet> sets;      // mean poles and their great circles
  std::size_t max_dots = 20000;        // a deterministic subsample keeps the figure legible
};
// Schmidt (equal-area) net, lower hemisphere, north up: poles as dots coloured by set, Gaussian
// density contours of the weighted poles, each set's great circle and mean pole.
void WriteStereonetPng(const std::filesystem::path& path, const Stereonet& net);

struct FaceView {
  std::string title;
  Eigen::Vector3d right = Eigen::Vector3d::UnitX();  // image x axis, in mesh coordinates
  Eigen::Vector3d up = Eigen::Vector3d::UnitZ();     // image y axis (up)
  std::vector<Rgb> face_colours;                     // one per face
  std::vector<std::pair<std::string, Rgb>> legend;
  int width_px = 1200;
};
// Orthographic view along right x up (towards the viewer), painter's algorithm by depth.
void WriteFaceViewPng(const std::filesystem::path& path, const io::TriangleMesh& mesh,
                      const FaceView& view);

}  // namespace tk::report
