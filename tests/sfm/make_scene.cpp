// sfm_make_scene DB STATIONS IMAGES_PER_STATION POINTS [detections.csv control.csv]: the
// synthetic tunnel-face correspondence scene of the sfm tests, for scripts/bench-sfm.
#include <cstdio>
#include <cstdlib>
#include <exception>

#include "synthetic_scene.hpp"

int main(int argc, char** argv) {
  if (argc != 5 && argc != 7) {
    std::fprintf(stderr, "usage: sfm_make_scene DB STATIONS IMAGES_PER_STATION POINTS [detections.csv control.csv]\n");
    return 2;
  }
  try {
    tk::testing::SyntheticSceneOptions options;
    options.stations = std::atoi(argv[2]);
    options.images_per_station = std::atoi(argv[3]);
    options.num_points = std::atoi(argv[4]);
    options.station_spacing_m = 0.5;
    const auto scene = tk::testing::WriteSyntheticScene(options, argv[1], argc == 7 ? argv[5] : "",
                                                        argc == 7 ? argv[6] : "");
    std::printf("%zu images, %zu points, extent %.3f m\n", scene.names.size(), scene.points.size(),
                scene.extent_m);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sfm_make_scene: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
