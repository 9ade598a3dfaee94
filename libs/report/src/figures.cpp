#include "tk/report/figures.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "tk/core/atomic_file.hpp"
#include "tk/core/error.hpp"

namespace tk::report {
namespace {

const cv::Scalar kInk(40, 40, 40);
const cv::Scalar kGrid(210, 210, 210);
const cv::Scalar kWhite(255, 255, 255);
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;

cv::Scalar Bgr(const Rgb& c) { return cv::Scalar(c[2], c[1], c[0]); }

void WritePng(const std::filesystem::path& path, const cv::Mat& image) {
  std::vector<unsigned char> bytes;
  if (!cv::imencode(".png", image, bytes)) throw Error("cannot encode PNG for '" + path.string() + "'");
  core::WriteFileAtomically(path, [&](std::ostream& out) {
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  });
}

void Text(cv::Mat& img, const std::string& s, cv::Point at, double scale = 0.5,
          cv::Scalar colour = kInk, int thickness = 1) {
  cv::putText(img, s, at, kFont, scale, colour, thickness, cv::LINE_AA);
}

std::string Format(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, std::abs(v) >= 100 || v == 0 ? "%.0f" : "%.3g", v);
  return buf;
}

// Equal-area (Schmidt) projection of a lower-hemisphere direction onto the unit disc.
cv::Point2d EqualArea(Eigen::Vector3d down, double radius_px, cv::Point2d centre) {
  if (down.z() > 0) down = -down;
  const double plunge_from_vertical = std::acos(std::clamp(-down.z(), -1.0, 1.0));
  const double r = radius_px * std::sqrt(2.0) * std::sin(plunge_from_vertical / 2);
  const double trend = std::atan2(down.x(), down.y());
  return {centre.x + r * std::sin(trend), centre.y - r * std::cos(trend)};
}

}  // namespace

Rgb CategoryColour(int index) {
  static const Rgb kPalette[] = {{31, 119, 180}, {255, 127, 14}, {44, 160, 44},  {214, 39, 40},
                                 {148, 103, 189}, {140, 86, 75}, {227, 119, 194}, {188, 189, 34},
                                 {23, 190, 207}, {127, 127, 127}};
  if (index < 0) return {190, 190, 190};
  return kPalette[index % 9];
}

void WriteBarChartPng(const std::filesystem::path& path, const BarChart& chart) {
  const int w = 900, h = 530, left = 80, right = 30, top = 60, bottom = 70;
  cv::Mat img(h, w, CV_8UC3, kWhite);
  const double vmax = chart.values.empty()
                          ? 1.0
                          : std::max(1e-12, *std::max_element(chart.values.begin(), chart.values.end()));
  const int pw = w - left - right, ph = h - top - bottom;
  for (int t = 0; t <= 4; ++t) {
    const int y = top + ph - ph * t / 4;
    cv::line(img, {left, y}, {left + pw, y}, kGrid, 1);
    Text(img, Format(vmax * t / 4), {8, y + 5}, 0.45);
  }
  const std::size_t n = chart.values.size();
  for (std::size_t i = 0; i < n; ++i) {
    const int x0 = left + static_cast<int>(pw * i / n), x1 = left + static_cast<int>(pw * (i + 1) / n);
    const int y = top + ph - static_cast<int>(ph * chart.values[i] / vmax);
    const Rgb c = chart.bar_colours.size() == n ? chart.bar_colours[i] : Rgb{70, 130, 180};
    cv::rectangle(img, {x0, y}, {std::max(x0, x1 - 1), top + ph}, Bgr(c), cv::FILLED);
  }
  const double span = chart.x_max - chart.x_min;
  for (double m : chart.markers) {
    if (span <= 0 || m < chart.x_min || m > chart.x_max) continue;
    const int x = left + static_cast<int>(pw * (m - chart.x_min) / span);
    cv::line(img, {x, top}, {x, top + ph}, cv::Scalar(40, 40, 200), 2);
    Text(img, Format(m), {x + 3, top + 14}, 0.45, cv::Scalar(40, 40, 200));
  }
  cv::rectangle(img, {left, top}, {left + pw, top + ph}, kInk, 1);
  for (int t = 0; t <= 5; ++t) {
    const int x = left + pw * t / 5;
    Text(img, Format(chart.x_min + span * t / 5), {x - 12, top + ph + 20}, 0.45);
  }
  Text(img, chart.title, {left, 26}, 0.65, kInk, 2);
  Text(img, chart.x_label, {left + pw / 2 - 80, h - 20}, 0.55);
  Text(img, chart.y_label, {8, top - 10}, 0.5);
  WritePng(path, img);
}

void WriteStereonetPng(const std::filesystem::path& path, const Stereonet& net) {
  const int size = 760, legend_w = 260;
  const double radius = 330;
  const cv::Point2d c(size / 2.0, size / 2.0 + 10);
  cv::Mat img(size + 20, size + legend_w, CV_8UC3, kWhite);

  // Density of the weighted poles on a raster of the net: each pole spreads a Gaussian of 6 deg.
  constexpr double kContourSigma = 6.0 * M_PI / 180;
  const int grid = 120;
  cv::Mat density(grid, grid, CV_64F, cv::Scalar(0));
  const std::size_t n = net.poles.size();
  const std::size_t step = std::max<std::size_t>(1, n / 20000);
  for (int gy = 0; gy < grid; ++gy) {
    for (int gx = 0; gx < grid; ++gx) {
      // Inverse equal-area: disc point -> lower-hemisphere direction.
      const double px = (gx + 0.5) / grid * 2 - 1, py = 1 - (gy + 0.5) / grid * 2;
      const double rr = std::hypot(px, py);
      if (rr > 1) continue;
      const double theta = 2 * std::asin(std::min(1.0, rr / std::sqrt(2.0)));
      const double trend = std::atan2(px, py);
      const Eigen::Vector3d dir(std::sin(theta) * std::sin(trend), std::sin(theta) * std::cos(trend),
                                -std::cos(theta));
      double d = 0;
      for (std::size_t i = 0; i < n; i += step) {
        const double cosang = std::abs(dir.dot(net.poles[i].normalized()));
        const double a = std::acos(std::min(1.0, cosang));
        if (a < 3 * kContourSigma) {
          d += (net.weights.size() == n ? net.weights[i] : 1.0) *
               std::exp(-0.5 * a * a / (kContourSigma * kContourSigma));
        }
      }
      density.at<double>(gy, gx) = d;
    }
  }
  double dmax = 0;
  cv::minMaxLoc(density, nullptr, &dmax);
  if (dmax > 0) {
    const double levels[] = {0.1, 0.25, 0.5, 0.75};
    for (int li = 0; li < 4; ++li) {
      cv::Mat mask = density >= levels[li] * dmax;
      cv::Mat big;
      cv::resize(mask, big, cv::Size(static_cast<int>(2 * radius), static_cast<int>(2 * radius)), 0,
                 0, cv::INTER_NEAREST);
      std::vector<std::vector<cv::Point>> contours;
      cv::findContours(big, contours, cv::RETR_LIST, cv::CHAIN_APPROX_SIMPLE,
                       cv::Point(static_cast<int>(c.x - radius), static_cast<int>(c.y - radius)));
      const int shade = 200 - 40 * li;
      cv::drawContours(img, contours, -1, cv::Scalar(shade, shade, 255), 1, cv::LINE_AA);
    }
  }
  // Dots: a deterministic subsample.
  const std::size_t dot_step = std::max<std::size_t>(1, n / std::max<std::size_t>(1, net.max_dots));
  for (std::size_t i = 0; i < n; i += dot_step) {
    const int set = net.pole_set.size() == n ? net.pole_set[i] : -1;
    cv::circle(img, EqualArea(net.poles[i], radius, c), 1, Bgr(CategoryColour(set)), cv::FILLED);
  }
  // Great circles and mean poles.
  for (std::size_t s = 0; s < net.sets.size(); ++s) {
    const Eigen::Vector3d pole = net.sets[s].pole.normalized();
    const Eigen::Vector3d a = pole.unitOrthogonal(), b = pole.cross(a);
    std::vector<cv::Point> circle;
    for (int k = 0; k <= 360; ++k) {
      const double t = k * M_PI / 180;
      const Eigen::Vector3d v = std::cos(t) * a + std::sin(t) * b;
      if (v.z() <= 1e-12) circle.push_back(EqualArea(v, radius, c));
    }
    const cv::Scalar colour = Bgr(CategoryColour(static_cast<int>(s)));
    for (std::size_t k = 1; k < circle.size(); ++k) {
      if (cv::norm(circle[k] - circle[k - 1]) < radius) {
        cv::line(img, circle[k - 1], circle[k], colour, 2, cv::LINE_AA);
      }
    }
    const cv::Point2d p = EqualArea(pole, radius, c);
    cv::drawMarker(img, p, colour, cv::MARKER_TRIANGLE_UP, 14, 2);
    const int ly = 100 + 26 * static_cast<int>(s);
    cv::circle(img, {size + 20, ly - 5}, 7, colour, cv::FILLED);
    Text(img, net.sets[s].label, {size + 34, ly}, 0.55);
  }
  cv::circle(img, c, static_cast<int>(radius), kInk, 2, cv::LINE_AA);
  cv::line(img, c + cv::Point2d(-6, 0), c + cv::Point2d(6, 0), kInk, 1);
  cv::line(img, c + cv::Point2d(0, -6), c + cv::Point2d(0, 6), kInk, 1);
  Text(img, "N", {static_cast<int>(c.x) - 7, static_cast<int>(c.y - radius) - 8}, 0.7, kInk, 2);
  Text(img, net.title, {20, 28}, 0.65, kInk, 2);
  Text(img, "equal-area, lower hemisphere", {size + 20, 40}, 0.45);
  Text(img, "facet poles, density contours,", {size + 20, 56}, 0.45);
  Text(img, "set great circles and mean poles", {size + 20, 72}, 0.45);
  WritePng(path, img);
}

void WriteFaceViewPng(const std::filesystem::path& path, const io::TriangleMesh& mesh,
                      const FaceView& view) {
  if (view.face_colours.size() != mesh.faces.size()) {
    throw Error("face view of '" + path.string() + "': one colour per face is needed");
  }
  const Eigen::Vector3d right = view.right.normalized();
  const Eigen::Vector3d up = (view.up - view.up.dot(right) * right).normalized();
  const Eigen::Vector3d toward = right.cross(up);
  const auto& p = mesh.vertices.positions;
  double xmin = 1e300, xmax = -1e300, ymin = 1e300, ymax = -1e300;
  for (const auto& q : p) {
    xmin = std::min(xmin, q.dot(right)), xmax = std::max(xmax, q.dot(right));
    ymin = std::min(ymin, q.dot(up)), ymax = std::max(ymax, q.dot(up));
  }
  if (!(xmax > xmin) || !(ymax > ymin)) throw Error("face view: the mesh has no extent to draw");
  const int margin = 40, legend_h = 30 + 22 * static_cast<int>(view.legend.size() + 1) / 2;
  const double scale = (view.width_px - 2 * margin) / (xmax - xmin);
  const int height = static_cast<int>((ymax - ymin) * scale) + 2 * margin + legend_h;
  cv::Mat img(height, view.width_px, CV_8UC3, kWhite);
  std::vector<std::size_t> order(mesh.faces.size());
  std::iota(order.begin(), order.end(), 0);
  std::vector<double> depth(mesh.faces.size());
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    const auto& t = mesh.faces[f];
    depth[f] = (p[t[0]] + p[t[1]] + p[t[2]]).dot(toward);
  }
  std::stable_sort(order.begin(), order.end(), [&](auto a, auto b) { return depth[a] < depth[b]; });
  // Shade by the facet's tilt towards the viewer so relief stays readable.
  for (std::size_t f : order) {
    const auto& t = mesh.faces[f];
    cv::Point pts[3];
    for (int k = 0; k < 3; ++k) {
      pts[k] = cv::Point(static_cast<int>(margin + (p[t[k]].dot(right) - xmin) * scale),
                         static_cast<int>(margin + (ymax - p[t[k]].dot(up)) * scale));
    }
    const Eigen::Vector3d n = (p[t[1]] - p[t[0]]).cross(p[t[2]] - p[t[0]]);
    const double lit = n.norm() > 0 ? 0.55 + 0.45 * std::abs(n.normalized().dot(toward)) : 1.0;
    const Rgb& c = view.face_colours[f];
    cv::fillConvexPoly(img, pts, 3,
                       cv::Scalar(c[2] * lit, c[1] * lit, c[0] * lit), cv::LINE_8);
  }
  Text(img, view.title, {margin, 28}, 0.65, kInk, 2);
  for (std::size_t i = 0; i < view.legend.size(); ++i) {
    const int x = margin + static_cast<int>(i % 2) * (view.width_px / 2);
    const int y = height - legend_h + 22 + 22 * static_cast<int>(i / 2);
    cv::rectangle(img, {x, y - 12}, {x + 16, y + 2}, Bgr(view.legend[i].second), cv::FILLED);
    Text(img, view.legend[i].first, {x + 24, y}, 0.5);
  }
  WritePng(path, img);
}

}  // namespace tk::report
