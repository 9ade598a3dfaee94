// `synth roadway`: a LiDAR scan and a camera image of the roadway of roadway_scene.hpp with their
// ground truth, into a directory (docs/synth.md "roadway"):
//   lidar.ply              points in the LiDAR frame: x y z, region, intensity, time
//   lidar_in_roadway.ply   the same points in the roadway frame Or
//   image.png | image.jpg  the camera image (ray cast per pixel through the OPENCV model)
//   region.png             8-bit region id per pixel (ray through the pixel centre)
//   camera.yml             intrinsics (OpenCV calibration keys, tk/io/camera_yaml.hpp)
//   extrinsics.json        camera_from_lidar, lidar_from_camera, nav_from_lidar, nav_from_camera,
//                          roadway_from_nav, roadway_from_lidar, roadway_from_camera
//   navigation.json        the roadheader pose (position, yaw, pitch, roll)
//   corners.json           inner and outer face corners (roadway, camera, pixel), d, w, h
//   scene.json             options, region ids, counts
//   rig.json               nav_from_lidar: the LiDAR mount on the roadheader (measured once)
//   calib/view_NN.png      camera image of the calibration board in pose NN (at least 4 x 4
//                          samples per pixel: a 2 x 2 render biases the chessboard corners)
//   calib/view_NN.ply      LiDAR scan of the same pose, board_scan_s long (board points have region 0, intensity
//                          from a white board of reflectivity 1)
//   calib/board.json       board geometry (inner corners, square, margin) and the true
//                          camera_from_board of each view
// navigation.json holds the pose the navigation system reports: the truth plus noise
// (RoadwayOptions::nav_*_noise); extrinsics.json holds the true roadway_from_nav.
//
// The LiDAR follows the Livox Avia's non-repetitive rosette: two counter-rotating Risley prisms
// deflect the beam by the sum of two rotating vectors, p(t) = (e^{i w1 t} + e^{-i w2 t}) / 2 with
// incommensurate w1 = 2 pi 121.57 Hz and w2 = 2 pi 77.73 Hz, scaled to the 70.4 x 77.2 deg field
// of view; each shot is ray cast exactly against the roadway planes and duct cylinders, then gets
// angular noise (before the cast) and range noise (after).
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>

#include "tk/core/progress.hpp"
#include "tk/io/point_cloud.hpp"
#include "tk/synth/roadway_scene.hpp"

namespace tk::synth {

struct RoadwayOutputOptions {
  std::string image_format = "png";  // png or jpg
  int supersample = 2;               // per axis, for the colour image

  bool Check(std::string* why) const;
};

struct RoadwaySummary {
  std::uint64_t points = 0;
  std::array<std::uint64_t, 7> region_points{};
  double depth_m = 0.0;  // d
};

// The calibration board of view `view` (0-based; the poses cycle after 8): board frame with its
// origin at the centre of the inner-corner grid, x along the columns, y along the rows, z along
// the board normal away from the camera; camera_from_board puts it 3.4-4.6 m in front of the
// camera, tilted 10-25 deg.
struct RoadwayBoard {
  int cols = 7;
  int rows = 5;
  double square_m = 0.12;
  double margin_m = 0.08;
  geometry::Rigid3d camera_from_board;
  double half_width() const { return 0.5 * (cols + 1) * square_m + margin_m; }
  double half_height() const { return 0.5 * (rows + 1) * square_m + margin_m; }
};
RoadwayBoard RoadwayBoardView(const RoadwayOptions& options, int view);

// The LiDAR scan in the LiDAR frame with fields region (uchar), intensity (uchar), time (double,
// seconds): `shots` shots (0 = the scene's lidar_points). Deterministic in (scene, seed) whatever
// the thread count.
io::PointCloud ScanRoadwayLidar(const RoadwayScene& scene, std::uint64_t seed,
                                const RoadwayBoard* board = nullptr, std::int64_t shots = 0);

// 8-bit region ids per pixel (row-major, width x height), ray through each pixel centre.
std::vector<std::uint8_t> RenderRoadwayRegions(const RoadwayScene& scene);

RoadwaySummary RunSynthRoadway(const RoadwayOptions& options, const RoadwayOutputOptions& output,
                               std::uint64_t seed, const std::filesystem::path& output_dir,
                               core::Progress& progress);

}  // namespace tk::synth
