#include "tk/report/top_view.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "tk/core/atomic_file.hpp"
#include "tk/core/error.hpp"

namespace tk::report {

void WriteTopViewPng(const std::filesystem::path& path, const TopView& view) {
  const auto project = [&](const Eigen::Vector3d& p) {
    return Eigen::Vector2d(p.dot(view.right), p.dot(view.forward));
  };
  std::vector<Eigen::Vector2d> all;
  for (const auto& p : view.points) all.push_back(project(p));
  for (const auto& p : view.camera_centers) all.push_back(project(p));
  for (const auto& p : view.reference_centers) all.push_back(project(p));
  if (all.empty()) throw Error("top view '" + path.string() + "': nothing to draw");
  // Robust bounds (0.5 / 99.5 % per axis) so a few stray points do not shrink the picture.
  const auto bounds = [&](int axis, double* lo, double* hi) {
    std::vector<double> v;
    for (const auto& p : all) v.push_back(p[axis]);
    std::sort(v.begin(), v.end());
    const std::size_t a = v.size() / 200, b = v.size() - 1 - v.size() / 200;
    *lo = v[a];
    *hi = v[b];
    for (const auto& c : view.camera_centers) {
      *lo = std::min(*lo, project(c)[axis]);
      *hi = std::max(*hi, project(c)[axis]);
    }
  };
  double xmin, xmax, ymin, ymax;
  bounds(0, &xmin, &xmax);
  bounds(1, &ymin, &ymax);
  const double span = std::max({xmax - xmin, ymax - ymin, 1e-9});
  xmin -= 0.05 * span; xmax += 0.05 * span; ymin -= 0.05 * span; ymax += 0.05 * span;
  const int margin = 40;
  const double scale = (view.width_px - 2 * margin) / (xmax - xmin);
  const int height = std::min(4000, static_cast<int>((ymax - ymin) * scale) + 2 * margin + 30);
  cv::Mat img(height, view.width_px, CV_8UC3, cv::Scalar(255, 255, 255));
  const auto pixel = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector2d q = project(p);
    return cv::Point(static_cast<int>(margin + (q.x() - xmin) * scale),
                     static_cast<int>(margin + 30 + (ymax - q.y()) * scale));
  };
  const std::size_t step = std::max<std::size_t>(1, view.points.size() / std::max<std::size_t>(1, view.max_points));
  for (std::size_t i = 0; i < view.points.size(); i += step) {
    const Rgb c = view.point_colours.empty() ? Rgb{120, 120, 120} : view.point_colours[i];
    cv::circle(img, pixel(view.points[i]), 1, cv::Scalar(c[2], c[1], c[0]), cv::FILLED);
  }
  for (const auto& c : view.reference_centers) {
    cv::circle(img, pixel(c), 7, cv::Scalar(40, 160, 40), 2, cv::LINE_AA);
  }
  const double tri = 0.02 * span;
  for (std::size_t i = 0; i < view.camera_centers.size(); ++i) {
    const Eigen::Vector3d& c = view.camera_centers[i];
    Eigen::Vector3d d = i < view.camera_directions.size() ? view.camera_directions[i]
                                                          : Eigen::Vector3d::UnitZ();
    Eigen::Vector2d d2(d.dot(view.right), d.dot(view.forward));
    if (d2.norm() < 1e-9) d2 = Eigen::Vector2d(0, 1);
    d2.normalize();
    const Eigen::Vector2d side(-d2.y(), d2.x());
    const Eigen::Vector2d c2 = project(c);
    const auto to_px = [&](const Eigen::Vector2d& q) {
      return cv::Point(static_cast<int>(margin + (q.x() - xmin) * scale),
                       static_cast<int>(margin + 30 + (ymax - q.y()) * scale));
    };
    std::vector<cv::Point> poly = {to_px(c2 + 2 * tri * d2 + tri * side),
                                   to_px(c2 + 2 * tri * d2 - tri * side), to_px(c2)};
    cv::polylines(img, poly, true, cv::Scalar(40, 40, 214), 2, cv::LINE_AA);
  }
  // Scale bar: a round length near a fifth of the width.
  const double target = 0.2 * (xmax - xmin);
  const double p10 = std::pow(10.0, std::floor(std::log10(target)));
  const double length = target / p10 >= 5 ? 5 * p10 : target / p10 >= 2 ? 2 * p10 : p10;
  const int bar_px = static_cast<int>(length * scale);
  cv::line(img, {margin, height - 15}, {margin + bar_px, height - 15}, cv::Scalar(0, 0, 0), 2);
  char label[64];
  std::snprintf(label, sizeof label, "%g %s", length, view.unit.c_str());
  cv::putText(img, label, {margin + bar_px + 8, height - 10}, cv::FONT_HERSHEY_SIMPLEX, 0.5,
              cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::putText(img, view.title, {margin, 28}, cv::FONT_HERSHEY_SIMPLEX, 0.7, cv::Scalar(0, 0, 0), 2,
              cv::LINE_AA);
  std::vector<unsigned char> bytes;
  if (!cv::imencode(".png", img, bytes)) throw Error("cannot encode PNG for '" + path.string() + "'");
  core::WriteFileAtomically(path, [&](std::ostream& out) {
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  });
}

}  // namespace tk::report
