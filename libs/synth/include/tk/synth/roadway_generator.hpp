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

// The LiDAR scan in the LiDAR frame with fields region (uchar), intensity (uchar), time (double,
// seconds). Deterministic in (scene, seed) whatever the thread count.
io::PointCloud ScanRoadwayLidar(const RoadwayScene& scene, std::uint64_t seed);

// 8-bit region ids per pixel (row-major, width x height), ray through each pixel centre.
std::vector<std::uint8_t> RenderRoadwayRegions(const RoadwayScene& scene);

RoadwaySummary RunSynthRoadway(const RoadwayOptions& options, const RoadwayOutputOptions& output,
                               std::uint64_t seed, const std::filesystem::path& output_dir,
                               core::Progress& progress);

}  // namespace tk::synth
