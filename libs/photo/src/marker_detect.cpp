// The one file that includes OpenCV's aruco detector for printed targets (marker_detect.hpp).
#include "tk/photo/marker_detect.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <opencv2/aruco.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "tk/core/atomic_file.hpp"
#include "tk/core/error.hpp"
#include "tk/core/parallel.hpp"

namespace tk::photo {
namespace {

// Corner refinement: the window must stay within one module of the corner, where the marker's
// outer edges are the only edges (a module further in, the data bits start; a module further out,
// the sheet ends), so its half-size is 0.65 modules of the shortest side, at least 2 px and at
// most 8 px. (OpenCV's own sub-pixel refinement uses one window for every marker: 5 px, wider
// than the modules of a small target. On the unit test's renderings 0.5 / 0.65 / 0.8 modules
// gave a median centre error of 0.076 / 0.072 / 0.093 px.)
constexpr double kWindowModules = 0.65;
constexpr int kMinHalfWindowPx = 2;
constexpr int kMaxHalfWindowPx = 8;
// The corners are then moved to the intersections of lines fitted to the four outer edges: each
// edge point is where the intensity across the side crosses the mean of the border's middle (dark)
// and the margin's middle (bright), searched within this many modules of the side. On the unit
// test's renderings the median centre error fell from 0.072 to 0.017 px (max 0.36 to 0.14 px); on
// a 15-deg convergent `synth face` capture with 3 px modules from 0.32 to 0.18 px.
constexpr double kEdgeReachModules = 0.45;

// Intersection of the diagonals c0-c2 and c1-c3 (homogeneous lines), or the corners' mean when
// they are parallel (a degenerate quadrilateral).
Eigen::Vector2d DiagonalIntersection(const std::array<Eigen::Vector2d, 4>& c) {
  const auto h = [](const Eigen::Vector2d& p) { return Eigen::Vector3d(p.x(), p.y(), 1.0); };
  const Eigen::Vector3d p = h(c[0]).cross(h(c[2])).cross(h(c[1]).cross(h(c[3])));
  if (std::abs(p.z()) < 1e-12) return 0.25 * (c[0] + c[1] + c[2] + c[3]);
  return p.head<2>() / p.z();
}

// Bilinear intensity at (x, y) in OpenCV's pixel convention; false outside the image.
bool Sample(const cv::Mat& img, double x, double y, double* v) {
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  if (x0 < 0 || y0 < 0 || x0 + 1 >= img.cols || y0 + 1 >= img.rows) return false;
  const double fx = x - x0, fy = y - y0;
  const std::uint8_t* r0 = img.ptr<std::uint8_t>(y0);
  const std::uint8_t* r1 = img.ptr<std::uint8_t>(y0 + 1);
  *v = (1 - fy) * ((1 - fx) * r0[x0] + fx * r0[x0 + 1]) + fy * ((1 - fx) * r1[x0] + fx * r1[x0 + 1]);
  return true;
}

// The marker's outer edges as lines fitted to sub-pixel edge points (where the intensity along the
// outward normal, dark border to white sheet, crosses the mean of the two, within `reach` px of
// the side), and the corners as the lines' intersections. Uses the whole side rather than a
// window at the corner, which on small markers holds a few pixels only. False, with `corners`
// untouched, when a side gives too few points or a fitted corner lands far from its window's.
bool FitEdgeCorners(const cv::Mat& img, std::array<Eigen::Vector2d, 4>* corners, double module,
                    double reach) {
  const std::array<Eigen::Vector2d, 4> c = *corners;
  const Eigen::Vector2d centroid = 0.25 * (c[0] + c[1] + c[2] + c[3]);
  std::array<Eigen::Vector3d, 4> lines;
  constexpr double kStep = 0.25;
  const int m = static_cast<int>(std::floor(reach / kStep));
  for (int j = 0; j < 4; ++j) {
    const Eigen::Vector2d a = c[j], b = c[(j + 1) % 4];
    const double len = (b - a).norm();
    if (!(len > 4)) return false;
    const Eigen::Vector2d u = (b - a) / len;
    Eigen::Vector2d n(-u.y(), u.x());
    if (n.dot(0.5 * (a + b) - centroid) < 0) n = -n;  // outward
    std::vector<Eigen::Vector2d> pts;
    for (double s = 0.2 * len; s <= 0.8 * len; s += 0.5) {
      const Eigen::Vector2d p = a + s * u;
      // The dark level in the middle of the border, the bright one in the middle of the sheet's
      // margin; the edge where the profile between them crosses their mean.
      double dark = 0, bright = 0;
      if (!Sample(img, p.x() - module * n.x() * 0.5, p.y() - module * n.y() * 0.5, &dark) ||
          !Sample(img, p.x() + module * n.x() * 0.5, p.y() + module * n.y() * 0.5, &bright) ||
          !(bright - dark > 10)) {
        continue;
      }
      const double level = 0.5 * (dark + bright);
      double prev = 0, cur = 0;
      bool ok = Sample(img, p.x() - m * kStep * n.x(), p.y() - m * kStep * n.y(), &prev);
      double t = std::numeric_limits<double>::quiet_NaN();
      for (int k = -m + 1; k <= m && ok; ++k) {
        ok = Sample(img, p.x() + k * kStep * n.x(), p.y() + k * kStep * n.y(), &cur);
        if (ok && prev < level && cur >= level) {
          t = (k - 1 + (level - prev) / (cur - prev)) * kStep;
          break;
        }
        prev = cur;
      }
      if (!std::isfinite(t)) continue;
      pts.push_back(p + t * n);
    }
    if (pts.size() < 4) return false;
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (const auto& q : pts) mean += q;
    mean /= static_cast<double>(pts.size());
    Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
    for (const auto& q : pts) cov += (q - mean) * (q - mean).transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(cov);
    const Eigen::Vector2d normal = es.eigenvectors().col(0);
    lines[j] = Eigen::Vector3d(normal.x(), normal.y(), -normal.dot(mean));
  }
  std::array<Eigen::Vector2d, 4> fitted;
  for (int j = 0; j < 4; ++j) {
    // Corner j lies on sides j - 1 and j.
    const Eigen::Vector3d p = lines[(j + 3) % 4].cross(lines[j]);
    if (std::abs(p.z()) < 1e-12) return false;
    fitted[j] = p.head<2>() / p.z();
    if ((fitted[j] - c[j]).norm() > 2 * reach + 1) return false;  // a fit gone astray
  }
  *corners = fitted;
  return true;
}

}  // namespace

std::vector<MarkerDetection> DetectArucoMarkers(const std::uint8_t* grey, int width, int height,
                                                const io::ArucoDictionary& dictionary,
                                                const std::string& image) {
  const cv::Mat mat(height, width, CV_8UC1, const_cast<std::uint8_t*>(grey));
  const cv::Ptr<cv::aruco::Dictionary> dict =
      cv::aruco::getPredefinedDictionary(dictionary.opencv_id);
  const cv::Ptr<cv::aruco::DetectorParameters> params = cv::aruco::DetectorParameters::create();
  params->cornerRefinementMethod = cv::aruco::CORNER_REFINE_NONE;  // per marker, below
  std::vector<std::vector<cv::Point2f>> corners;
  std::vector<int> ids;
  cv::aruco::detectMarkers(mat, dict, corners, ids, params);
  std::map<int, int> count;
  for (int id : ids) ++count[id];
  std::vector<MarkerDetection> out;
  const int modules = dictionary.bits + 2;
  for (std::size_t k = 0; k < ids.size(); ++k) {
    if (count[ids[k]] != 1) continue;
    std::vector<cv::Point2f>& quad = corners[k];
    // The module along the marker's shortest side (perspective shrinks one side).
    double side = std::numeric_limits<double>::infinity();
    for (int j = 0; j < 4; ++j) side = std::min(side, cv::norm(quad[j] - quad[(j + 1) % 4]));
    const double module_px = side / modules;
    const int half = std::clamp(static_cast<int>(std::floor(kWindowModules * module_px)),
                                kMinHalfWindowPx, kMaxHalfWindowPx);
    cv::cornerSubPix(mat, quad, cv::Size(half, half), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-3));
    MarkerDetection d;
    d.image = image;
    d.id = ids[k];
    // OpenCV puts the top-left pixel's centre at (0, 0), COLMAP at (0.5, 0.5).
    std::array<Eigen::Vector2d, 4> refined;
    for (int j = 0; j < 4; ++j) refined[j] = Eigen::Vector2d(quad[j].x, quad[j].y);
    // The corners from the fitted edges where every side gives its line; else cornerSubPix's.
    FitEdgeCorners(mat, &refined, module_px, std::clamp(kEdgeReachModules * module_px, 1.0, 4.0));
    for (int j = 0; j < 4; ++j) d.corners[j] = refined[j] + Eigen::Vector2d(0.5, 0.5);
    d.centre = DiagonalIntersection(d.corners);
    out.push_back(d);
  }
  std::sort(out.begin(), out.end(),
            [](const MarkerDetection& a, const MarkerDetection& b) { return a.id < b.id; });
  return out;
}

std::vector<MarkerDetection> DetectArucoMarkersInImages(const std::filesystem::path& folder,
                                                        const std::vector<std::string>& names,
                                                        const io::ArucoDictionary& dictionary) {
  std::vector<std::vector<MarkerDetection>> per_image(names.size());
  std::vector<std::string> unreadable(names.size());
  tk::core::ParallelFor(0, static_cast<std::int64_t>(names.size()), [&](std::int64_t i) {
    const std::filesystem::path path = folder / names[static_cast<std::size_t>(i)];
    const cv::Mat grey = cv::imread(path.string(), cv::IMREAD_GRAYSCALE);
    if (grey.empty() || !grey.isContinuous()) {
      unreadable[static_cast<std::size_t>(i)] = path.string();
      return;
    }
    per_image[static_cast<std::size_t>(i)] = DetectArucoMarkers(
        grey.ptr<std::uint8_t>(), grey.cols, grey.rows, dictionary, names[static_cast<std::size_t>(i)]);
  });
  for (const std::string& path : unreadable) {
    if (!path.empty()) throw Error(path + ": cannot read the image (marker detection)");
  }
  std::vector<MarkerDetection> out;
  for (auto& list : per_image) out.insert(out.end(), list.begin(), list.end());
  return out;
}

void WriteMarkerDetectionsCsv(const std::filesystem::path& path,
                              const std::vector<MarkerDetection>& detections) {
  tk::core::WriteFileAtomically(path, [&](std::ostream& os) {
    os << "image,id,x,y\n";
    char line[64];
    for (const MarkerDetection& d : detections) {
      std::snprintf(line, sizeof line, ",%d,%.4f,%.4f\n", d.id, d.centre.x(), d.centre.y());
      os << d.image << line;
    }
  });
}

}  // namespace tk::photo
