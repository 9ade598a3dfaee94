#include "tk/report/profile_figures.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "tk/core/atomic_file.hpp"
#include "tk/core/error.hpp"

namespace tk::report {
namespace {

const cv::Scalar kInk(40, 40, 40);
const cv::Scalar kGrid(215, 215, 215);
const cv::Scalar kWhite(255, 255, 255);
const cv::Scalar kGreyDots(170, 170, 170);
const cv::Scalar kRed(40, 40, 220);
const cv::Scalar kBlue(200, 110, 30);
const cv::Scalar kGreen(60, 160, 40);
const cv::Scalar kOrange(20, 130, 250);
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
constexpr double kPi = 3.14159265358979323846;

void WritePng(const std::filesystem::path& path, const cv::Mat& image) {
  std::vector<unsigned char> bytes;
  if (!cv::imencode(".png", image, bytes)) throw Error("cannot encode PNG for '" + path.string() + "'");
  core::WriteFileAtomically(path, [&](std::ostream& out) {
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  });
}

void Text(cv::Mat& img, const std::string& s, cv::Point at, double scale = 0.5, cv::Scalar c = kInk) {
  cv::putText(img, s, at, kFont, scale, c, 1, cv::LINE_AA);
}

// Maps a metric box onto the image with equal scales, y up.
struct Mapper {
  double x0 = 0, y0 = 0, scale = 1;
  int left = 0, bottom = 0;
  cv::Point operator()(const Eigen::Vector2d& p) const {
    return {left + static_cast<int>(std::lround((p.x() - x0) * scale)),
            bottom - static_cast<int>(std::lround((p.y() - y0) * scale))};
  }
};

Mapper Fit(const std::vector<const std::vector<Eigen::Vector2d>*>& sets, int left, int top, int w, int h) {
  Eigen::Vector2d lo(1e300, 1e300), hi(-1e300, -1e300);
  for (const auto* s : sets) {
    for (const auto& p : *s) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
  }
  if (lo.x() > hi.x()) {
    lo.setZero();
    hi.setOnes();
  }
  const Eigen::Vector2d span = (hi - lo).cwiseMax(Eigen::Vector2d(1e-6, 1e-6));
  Mapper m;
  m.scale = std::min(w / span.x(), h / span.y());
  m.x0 = lo.x() - 0.5 * (w / m.scale - span.x());
  m.y0 = lo.y() - 0.5 * (h / m.scale - span.y());
  m.left = left;
  m.bottom = top + h;
  return m;
}

void ScaleBar(cv::Mat& img, const Mapper& m, cv::Point at) {
  // A round length about a sixth of the width.
  const double target = img.cols / 6.0 / m.scale;
  const double p = std::pow(10.0, std::floor(std::log10(target)));
  double len = p;
  for (double f : {2.0, 5.0, 10.0}) {
    if (f * p <= target) len = f * p;
  }
  const int px = static_cast<int>(std::lround(len * m.scale));
  cv::line(img, at, {at.x + px, at.y}, kInk, 2);
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g m", len);
  Text(img, buf, {at.x, at.y - 6});
}

// Blue (low) -> yellow -> red (high).
cv::Scalar Heat(double f) {
  f = std::clamp(f, 0.0, 1.0);
  const double r = std::clamp(2 * f, 0.0, 1.0), g = f < 0.5 ? 2 * f : 2 - 2 * f + 0.3, b = std::clamp(1 - 2 * f, 0.0, 1.0);
  return cv::Scalar(255 * b, 255 * std::min(1.0, g), 255 * r);
}

}  // namespace

void WritePlanViewPng(const std::filesystem::path& path, const PlanView& view) {
  const int w = view.width_px, h = w * 3 / 4, margin = 50;
  cv::Mat img(h, w, CV_8UC3, kWhite);
  const Mapper m = Fit({&view.points, &view.centreline}, margin, margin, w - 2 * margin, h - 2 * margin);
  for (const auto& p : view.points) {
    const cv::Point q = m(p);
    if (q.x >= 0 && q.y >= 0 && q.x < w && q.y < h) img.at<cv::Vec3b>(q) = cv::Vec3b(185, 185, 185);
  }
  for (const auto& [a, b] : view.marks) cv::line(img, m(a), m(b), kBlue, 1, cv::LINE_AA);
  for (std::size_t i = 1; i < view.centreline.size(); ++i) {
    cv::line(img, m(view.centreline[i - 1]), m(view.centreline[i]), kRed, 2, cv::LINE_AA);
  }
  Text(img, view.title, {margin, 30}, 0.7);
  ScaleBar(img, m, {margin, h - 15});
  Text(img, "red: centreline, blue: sections (x east, y north)", {w / 2, h - 15}, 0.45);
  WritePng(path, img);
}

void WriteProfilePlotPng(const std::filesystem::path& path, const ProfilePlot& plot) {
  const int w = plot.size_px, h = plot.size_px, margin = 60;
  cv::Mat img(h, w, CV_8UC3, kWhite);
  const Mapper m = Fit({&plot.points, &plot.curve, &plot.design}, margin, margin, w - 2 * margin, h - 2 * margin - 40);
  for (const auto& p : plot.points) cv::circle(img, m(p), 1, kGreyDots, cv::FILLED);
  auto poly = [&](const std::vector<Eigen::Vector2d>& c, bool closed, cv::Scalar colour, int thick) {
    for (std::size_t i = 0; i + 1 < c.size() + (closed ? 1 : 0); ++i) {
      cv::line(img, m(c[i]), m(c[(i + 1) % c.size()]), colour, thick, cv::LINE_AA);
    }
  };
  if (!plot.design.empty()) poly(plot.design, true, kGreen, 2);
  if (!plot.second.empty()) poly(plot.second, true, kOrange, 2);
  // The fit, coloured by the RMSE of its sector.
  double vmax = 1e-9;
  for (double r : plot.sector_rmse_m) {
    if (std::isfinite(r)) vmax = std::max(vmax, r);
  }
  const int sectors = static_cast<int>(plot.sector_rmse_m.size());
  for (std::size_t i = 0; i + 1 < plot.curve.size() + (plot.closed ? 1 : 0); ++i) {
    const auto& a = plot.curve[i];
    const auto& b = plot.curve[(i + 1) % plot.curve.size()];
    const Eigen::Vector2d mid = 0.5 * (a + b) - plot.centre;
    double deg = std::atan2(mid.y(), mid.x()) * 180 / kPi;
    if (deg < 0) deg += 360;
    bool unseen = false;
    for (const auto& [from, to] : plot.unseen_deg) {
      unseen = unseen || (from <= to ? deg >= from && deg <= to : deg >= from || deg <= to);
    }
    if (unseen) {
      if ((i / 4) % 2 == 0) cv::line(img, m(a), m(b), kInk, 3, cv::LINE_AA);  // dashed
      continue;
    }
    cv::Scalar colour = kBlue;
    if (sectors > 0) {
      const int s = std::min(sectors - 1, static_cast<int>(deg / (360.0 / sectors)));
      const double r = plot.sector_rmse_m[static_cast<std::size_t>(s)];
      colour = std::isfinite(r) ? Heat(r / vmax) : kGreyDots;
    }
    cv::line(img, m(a), m(b), colour, 3, cv::LINE_AA);
  }
  Text(img, plot.title, {margin, 30}, 0.6);
  ScaleBar(img, m, {margin, h - 20});
  // Colour bar of the sector RMSE.
  const int bx = w - 300, by = h - 35;
  for (int i = 0; i < 200; ++i) cv::line(img, {bx + i, by}, {bx + i, by + 12}, Heat(i / 199.0));
  char buf[64];
  std::snprintf(buf, sizeof buf, "sector RMSE 0 - %.1f cm", 100 * vmax);
  Text(img, buf, {bx, by - 6}, 0.45);
  Text(img, "grey: points  green: design  orange: 2nd epoch  dashed: unseen (no point sees it)", {margin, 52}, 0.45);
  WritePng(path, img);
}

void WriteBoxPlotPng(const std::filesystem::path& path, const BoxPlot& plot) {
  const int w = 700, h = 520, left = 80, right = 30, top = 60, bottom = 60;
  cv::Mat img(h, w, CV_8UC3, kWhite);
  double vmin = 1e300, vmax = -1e300;
  for (const auto& [name, v] : plot.groups) {
    for (double x : v) {
      vmin = std::min(vmin, x);
      vmax = std::max(vmax, x);
    }
  }
  if (vmin > vmax) {
    vmin = 0;
    vmax = 1;
  }
  const double pad = 0.08 * std::max(1e-9, vmax - vmin);
  vmin = std::max(0.0, vmin - pad);
  vmax += pad;
  const int ph = h - top - bottom, pw = w - left - right;
  auto y_of = [&](double v) { return top + ph - static_cast<int>(std::lround(ph * (v - vmin) / (vmax - vmin))); };
  for (int t = 0; t <= 5; ++t) {
    const double v = vmin + (vmax - vmin) * t / 5;
    cv::line(img, {left, y_of(v)}, {left + pw, y_of(v)}, kGrid, 1);
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.2f", v);
    Text(img, buf, {10, y_of(v) + 5}, 0.45);
  }
  const cv::Scalar colours[] = {kRed, kBlue, kGreen, kOrange};
  const int n = static_cast<int>(plot.groups.size());
  for (int g = 0; g < n; ++g) {
    std::vector<double> v = plot.groups[static_cast<std::size_t>(g)].second;
    const int cx = left + pw * (2 * g + 1) / (2 * std::max(1, n));
    Text(img, plot.groups[static_cast<std::size_t>(g)].first, {cx - 30, h - 25}, 0.55);
    if (v.empty()) continue;
    std::sort(v.begin(), v.end());
    auto q = [&](double f) {
      const double x = f * (v.size() - 1);
      const std::size_t i = static_cast<std::size_t>(x);
      const std::size_t j = std::min(i + 1, v.size() - 1);
      return v[i] + (x - i) * (v[j] - v[i]);
    };
    const double q1 = q(0.25), q2 = q(0.5), q3 = q(0.75), iqr = q3 - q1;
    double lo = q1, hi = q3;
    for (double x : v) {
      if (x >= q1 - 1.5 * iqr) lo = std::min(lo, x);
      if (x <= q3 + 1.5 * iqr) hi = std::max(hi, x);
    }
    const cv::Scalar c = colours[g % 4];
    const int bw = 50;
    cv::rectangle(img, {cx - bw, y_of(q3)}, {cx + bw, y_of(q1)}, c, 2);
    cv::line(img, {cx - bw, y_of(q2)}, {cx + bw, y_of(q2)}, c, 3);
    cv::line(img, {cx, y_of(q3)}, {cx, y_of(hi)}, c, 1);
    cv::line(img, {cx, y_of(q1)}, {cx, y_of(lo)}, c, 1);
    cv::line(img, {cx - bw / 2, y_of(hi)}, {cx + bw / 2, y_of(hi)}, c, 1);
    cv::line(img, {cx - bw / 2, y_of(lo)}, {cx + bw / 2, y_of(lo)}, c, 1);
    for (double x : v) {
      if (x < lo || x > hi) cv::circle(img, {cx, y_of(x)}, 3, c, 1, cv::LINE_AA);
    }
  }
  Text(img, plot.title, {left, 35}, 0.7);
  Text(img, plot.y_label, {10, top - 15}, 0.5);
  WritePng(path, img);
}

}  // namespace tk::report
