// sfm_make_scene DB STATIONS IMAGES_PER_STATION POINTS [CENTRES.csv [detections.csv control.csv]]:
// the synthetic tunnel-face correspondence scene of the sfm tests, for scripts/bench-sfm.
// CENTRES.csv gets the true camera centres (name,x,y,z) that sfm_model_error reads.
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <stdexcept>
#include <string>

#include "synthetic_scene.hpp"

int main(int argc, char** argv) {
  if (argc != 5 && argc != 6 && argc != 8) {
    std::fprintf(stderr,
                 "usage: sfm_make_scene DB STATIONS IMAGES_PER_STATION POINTS "
                 "[CENTRES.csv [detections.csv control.csv]]\n");
    return 2;
  }
  try {
    tk::testing::SyntheticSceneOptions options;
    options.stations = std::atoi(argv[2]);
    options.images_per_station = std::atoi(argv[3]);
    options.num_points = std::atoi(argv[4]);
    options.station_spacing_m = 0.5;
    const auto scene = tk::testing::WriteSyntheticScene(options, argv[1], argc == 8 ? argv[6] : "",
                                                        argc == 8 ? argv[7] : "");
    if (argc >= 6) {
      std::ofstream centres(argv[5]);
      centres.precision(17);
      centres << "name,x,y,z\n";
      for (std::size_t i = 0; i < scene.names.size(); ++i) {
        const Eigen::Vector3d c = tk::geometry::CameraCenterInWorld(scene.cams_from_world[i]);
        centres << scene.names[i] << ',' << c.x() << ',' << c.y() << ',' << c.z() << '\n';
      }
      if (!centres) throw std::runtime_error(std::string("cannot write ") + argv[5]);
    }
    std::printf("%zu images, %zu points, extent %.3f m\n", scene.names.size(), scene.points.size(),
                scene.extent_m);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sfm_make_scene: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
