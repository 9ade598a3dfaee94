// The printed ArUco targets of `synth face` (kAruco): the module pattern of a dictionary's marker.
// Internal to tk_synth; the one face file that includes OpenCV's aruco module.
#pragma once

#include <cstdint>
#include <vector>

#include "tk/io/aruco_dictionary.hpp"

namespace tk::synth::detail {

// The marker `id` of `dictionary` with its one-module black border: (bits + 2)^2 modules,
// row-major from the top-left, 1 = white, 0 = black (cv::aruco's drawMarker at one pixel per
// module).
std::vector<std::uint8_t> ArucoModules(const io::ArucoDictionary& dictionary, int id);

}  // namespace tk::synth::detail
