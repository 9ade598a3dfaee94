#include "wedge_scene.hpp"

#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

namespace tk::photo::testing {
namespace {

cv::Mat Texture(int size, unsigned seed) {
  cv::RNG rng(seed);
  cv::Mat sum = cv::Mat::zeros(size, size, CV_32F);
  for (double sigma : {1.5, 4.0, 10.0, 24.0}) {
    cv::Mat noise(size, size, CV_32F);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, 1.0);
    cv::GaussianBlur(noise, noise, cv::Size(0, 0), sigma);
    cv::Scalar mean, sd;
    cv::meanStdDev(noise, mean, sd);
    sum += noise / sd[0];
  }
  cv::normalize(sum, sum, 20, 235, cv::NORM_MINMAX);
  return sum;
}

float Bilinear(const cv::Mat& t, double u, double v) {
  u = std::clamp(u, 0.0, t.cols - 1.001);
  v = std::clamp(v, 0.0, t.rows - 1.001);
  const int x = static_cast<int>(u), y = static_cast<int>(v);
  const double a = u - x, b = v - y;
  return static_cast<float>((1 - a) * (1 - b) * t.at<float>(y, x) + a * (1 - b) * t.at<float>(y, x + 1) +
                            (1 - a) * b * t.at<float>(y + 1, x) + a * b * t.at<float>(y + 1, x + 1));
}

}  // namespace

std::optional<Eigen::Vector3d> WedgeScene::Cast(int view, const Eigen::Vector2d& pixel) const {
  const Eigen::Vector3d c(centres_x_m[static_cast<std::size_t>(view)], 0, 0);
  const Eigen::Vector3d d((pixel.x() - cx_px) / f_px, (pixel.y() - cy_px) / f_px, 1.0);
  std::optional<Eigen::Vector3d> best;
  double best_t = 1e300;
  for (double side : {1.0, -1.0}) {
    // z = depth + side * slope * x on the half x * side >= 0.
    const double den = d.z() - side * slope * d.x();
    if (std::abs(den) < 1e-12) continue;
    const double t = (depth_m + side * slope * c.x() - c.z()) / den;
    const Eigen::Vector3d p = c + t * d;
    if (t > 0 && p.x() * side >= -1e-12 && t < best_t) {
      best_t = t;
      best = p;
    }
  }
  return best;
}

Eigen::Vector2d WedgeScene::Project(int view, const Eigen::Vector3d& p) const {
  const Eigen::Vector3d q = p - Eigen::Vector3d(centres_x_m[static_cast<std::size_t>(view)], 0, 0);
  return {cx_px + f_px * q.x() / q.z(), cy_px + f_px * q.y() / q.z()};
}

void WedgeScene::Render(const std::filesystem::path& dir) const {
  const cv::Mat tex = Texture(texture_px, seed);
  const double px_per_m = texture_px / texture_m;
  constexpr int kSub = 3;
  for (std::size_t v = 0; v < centres_x_m.size(); ++v) {
    cv::Mat img(height_px, width_px, CV_8U);
    for (int y = 0; y < height_px; ++y) {
      for (int x = 0; x < width_px; ++x) {
        double sum = 0;
        for (int sy = 0; sy < kSub; ++sy) {
          for (int sx = 0; sx < kSub; ++sx) {
            const Eigen::Vector2d p(x - 0.5 + (sx + 0.5) / kSub, y - 0.5 + (sy + 0.5) / kSub);
            const auto hit = Cast(static_cast<int>(v), p);
            // Texture in surface coordinates: (arc length along the fold, y).
            const double s = hit ? hit->x() * std::sqrt(1 + slope * slope) : 0;
            sum += hit ? Bilinear(tex, (s + texture_m / 2) * px_per_m,
                                  (hit->y() + texture_m / 2) * px_per_m)
                       : 0.0;
          }
        }
        img.at<std::uint8_t>(y, x) = cv::saturate_cast<std::uint8_t>(sum / (kSub * kSub));
      }
    }
    char name[32];
    std::snprintf(name, sizeof name, "view_%02zu.png", v);
    cv::imwrite((dir / name).string(), img);
  }
}

}  // namespace tk::photo::testing
