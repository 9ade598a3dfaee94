// PNG figures of the `profiles` tool: the plan view with the centreline and section marks, a
// cross-section with its points, fitted curve (coloured by sector RMSE, [tunnel-pointnet] Figure 9 right),
// design and second epoch, and the RMSE boxplot (Figure 10). Plain data here; OpenCV draws them
// in profile_figures.cpp. Writers are atomic and throw tk::Error when the file cannot be written.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace tk::report {

struct PlanView {
  std::string title;
  std::vector<Eigen::Vector2d> points;      // x, y of (a subsample of) the cloud
  std::vector<Eigen::Vector2d> centreline;  // x, y
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> marks;  // section lines
  int width_px = 1200;
};
void WritePlanViewPng(const std::filesystem::path& path, const PlanView& view);

struct ProfilePlot {
  std::string title;
  std::vector<Eigen::Vector2d> points;  // section coordinates (h, v)
  std::vector<Eigen::Vector2d> curve;   // the fit
  bool closed = true;
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  std::vector<double> sector_rmse_m;    // colours the fit by sector (NaN: grey)
  std::vector<Eigen::Vector2d> design;  // closed, empty = none
  std::vector<Eigen::Vector2d> second;  // second epoch fit, empty = none
  // Arcs of the fit no point sees (polar angles about `centre`, counterclockwise from the first
  // to the second): drawn dashed in dark grey, as interpolated.
  std::vector<std::pair<double, double>> unseen_deg;
  int size_px = 900;
};
void WriteProfilePlotPng(const std::filesystem::path& path, const ProfilePlot& plot);

struct BoxPlot {
  std::string title, y_label;
  std::vector<std::pair<std::string, std::vector<double>>> groups;
};
// Boxes at the quartiles, median line, whiskers at 1.5 IQR, outliers as dots.
void WriteBoxPlotPng(const std::filesystem::path& path, const BoxPlot& plot);

}  // namespace tk::report
