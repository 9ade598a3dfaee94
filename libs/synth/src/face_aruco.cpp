#include "face_aruco.hpp"

#include <opencv2/aruco/dictionary.hpp>
#include <opencv2/core.hpp>

namespace tk::synth::detail {

std::vector<std::uint8_t> ArucoModules(const io::ArucoDictionary& dictionary, int id) {
  const cv::Ptr<cv::aruco::Dictionary> dict =
      cv::aruco::getPredefinedDictionary(dictionary.opencv_id);
  const int n = dictionary.bits + 2;
  cv::Mat image;
  dict->drawMarker(id, n, image, 1);
  std::vector<std::uint8_t> modules(static_cast<std::size_t>(n) * n);
  for (int r = 0; r < n; ++r) {
    for (int c = 0; c < n; ++c) {
      modules[static_cast<std::size_t>(r) * n + c] = image.at<std::uint8_t>(r, c) > 127 ? 1 : 0;
    }
  }
  return modules;
}

}  // namespace tk::synth::detail
