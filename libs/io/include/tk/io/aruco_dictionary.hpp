// Names of OpenCV's predefined ArUco dictionaries ("DICT_6X6_250"), the marker encodings a board
// file or option names: shared by `calibrate` and `sfm --detect-markers` (which detect them) and
// `synth chessboard` / `synth face` (which draw them), so it sits below all of them. No OpenCV in
// this header.
#pragma once

#include <optional>
#include <string>

namespace tk::io {

struct ArucoDictionary {
  int opencv_id = 0;   // cv::aruco::PREDEFINED_DICTIONARY_NAME value
  int num_markers = 0;  // how many distinct markers it holds
  int bits = 0;         // data bits per side of a marker (4 for DICT_4X4_*), without the border
};

// The dictionary a name stands for, or nullopt when OpenCV has none of that name.
std::optional<ArucoDictionary> FindArucoDictionary(const std::string& name);

// The names FindArucoDictionary accepts, comma-separated (for error messages and --help).
std::string ArucoDictionaryNames();

}  // namespace tk::io
