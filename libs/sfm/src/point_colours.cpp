// Point colours from the images (OpenCV reads them; it stays in this file).
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <algorithm>
#include <cmath>

#include "tk/core/error.hpp"
#include "tk/io/photo_image.hpp"
#include "tk/sfm/reconstruction.hpp"

namespace tk::sfm {

void ExtractColors(const std::filesystem::path& image_dir, Reconstruction* reconstruction) {
  auto& rec = *reconstruction;
  std::vector<Eigen::Vector3d> sum(rec.tracks.size(), Eigen::Vector3d::Zero());
  std::vector<int> count(rec.tracks.size(), 0);
  for (std::size_t i = 0; i < rec.images.size(); ++i) {
    const SfmImage& image = rec.images[i];
    if (!image.registered) continue;
    const std::filesystem::path path = image_dir / image.name;
    if (!std::filesystem::exists(path)) {
      throw Error("cannot read image '" + path.string() +
                  "' for the point colours (check --image-path)");
    }
    // Decoded as match decoded it: keypoints index the stored pixel order.
    const cv::Mat bgr = io::ReadPhoto(path, io::PhotoChannels::kBgr);
    for (std::size_t k = 0; k < image.keypoints.size(); ++k) {
      const int t = image.track_of_keypoint[k];
      if (t < 0 || !rec.tracks[static_cast<std::size_t>(t)].triangulated) continue;
      // COLMAP pixel convention: pixel (c, r) has its centre at (c + 0.5, r + 0.5).
      const int c = static_cast<int>(std::floor(image.keypoints[k].x()));
      const int r = static_cast<int>(std::floor(image.keypoints[k].y()));
      if (c < 0 || r < 0 || c >= bgr.cols || r >= bgr.rows) continue;
      const cv::Vec3b v = bgr.at<cv::Vec3b>(r, c);
      sum[static_cast<std::size_t>(t)] += Eigen::Vector3d(v[2], v[1], v[0]);
      ++count[static_cast<std::size_t>(t)];
    }
  }
  for (std::size_t t = 0; t < rec.tracks.size(); ++t) {
    if (count[t] == 0) continue;
    const Eigen::Vector3d mean = sum[t] / count[t];
    for (int c = 0; c < 3; ++c) {
      rec.tracks[t].rgb[static_cast<std::size_t>(c)] =
          static_cast<std::uint8_t>(std::lround(std::clamp(mean[c], 0.0, 255.0)));
    }
  }
}

}  // namespace tk::sfm
