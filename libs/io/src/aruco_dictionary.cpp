#include "tk/io/aruco_dictionary.hpp"

#include <array>
#include <opencv2/aruco/dictionary.hpp>

namespace tk::io {
namespace {

struct NamedDictionary {
  const char* name;
  int opencv_id;
  int num_markers;
  int bits;
};

constexpr std::array<NamedDictionary, 17> kDictionaries = {{
    {"DICT_4X4_50", cv::aruco::DICT_4X4_50, 50, 4},
    {"DICT_4X4_100", cv::aruco::DICT_4X4_100, 100, 4},
    {"DICT_4X4_250", cv::aruco::DICT_4X4_250, 250, 4},
    {"DICT_4X4_1000", cv::aruco::DICT_4X4_1000, 1000, 4},
    {"DICT_5X5_50", cv::aruco::DICT_5X5_50, 50, 5},
    {"DICT_5X5_100", cv::aruco::DICT_5X5_100, 100, 5},
    {"DICT_5X5_250", cv::aruco::DICT_5X5_250, 250, 5},
    {"DICT_5X5_1000", cv::aruco::DICT_5X5_1000, 1000, 5},
    {"DICT_6X6_50", cv::aruco::DICT_6X6_50, 50, 6},
    {"DICT_6X6_100", cv::aruco::DICT_6X6_100, 100, 6},
    {"DICT_6X6_250", cv::aruco::DICT_6X6_250, 250, 6},
    {"DICT_6X6_1000", cv::aruco::DICT_6X6_1000, 1000, 6},
    {"DICT_7X7_50", cv::aruco::DICT_7X7_50, 50, 7},
    {"DICT_7X7_100", cv::aruco::DICT_7X7_100, 100, 7},
    {"DICT_7X7_250", cv::aruco::DICT_7X7_250, 250, 7},
    {"DICT_7X7_1000", cv::aruco::DICT_7X7_1000, 1000, 7},
    {"DICT_ARUCO_ORIGINAL", cv::aruco::DICT_ARUCO_ORIGINAL, 1024, 5},
}};

}  // namespace

std::optional<ArucoDictionary> FindArucoDictionary(const std::string& name) {
  for (const NamedDictionary& d : kDictionaries) {
    if (name == d.name) return ArucoDictionary{d.opencv_id, d.num_markers, d.bits};
  }
  return std::nullopt;
}

std::string ArucoDictionaryNames() {
  std::string names;
  for (const NamedDictionary& d : kDictionaries) {
    if (!names.empty()) names += ", ";
    names += d.name;
  }
  return names;
}

}  // namespace tk::io
