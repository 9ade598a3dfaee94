// A small 3D scene with exact ground truth for matching tests: a textured surface folded like a
// shallow V (two planes meeting at x = 0, z = depth + slope * |x|) seen by pinhole cameras that
// translate along x and look along +z (the paper's stations along a tunnel face, §2.2.2).
// Rendered by ray casting every pixel with 3 x 3 sub-samples; texture = multi-scale blurred
// noise (SIFT-rich, like rock). OpenCV pixel convention inside (pixel centre (0, 0)).
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <optional>
#include <vector>

namespace tk::photo::testing {

struct WedgeScene {
  int width_px = 400, height_px = 300;
  double f_px = 320;              // fx = fy
  double cx_px = 199.5, cy_px = 149.5;  // OpenCV convention
  double depth_m = 4.0, slope = 0.6;
  double texture_m = 12.0;        // texture covers [-texture_m/2, texture_m/2]^2 of (x, y)
  int texture_px = 1536;
  std::vector<double> centres_x_m = {-1.2, -0.6, 0.0, 0.6, 1.2};  // camera centres on x
  unsigned seed = 7;

  // Writes view_NN.png for every camera into `dir`.
  void Render(const std::filesystem::path& dir) const;
  // The surface point seen at an OpenCV pixel of camera `view`, world frame (camera frame
  // translated by centres_x_m[view]).
  std::optional<Eigen::Vector3d> Cast(int view, const Eigen::Vector2d& pixel_cv) const;
  // Projection of a world point into camera `view` (OpenCV pixels).
  Eigen::Vector2d Project(int view, const Eigen::Vector3d& point) const;
};

}  // namespace tk::photo::testing
