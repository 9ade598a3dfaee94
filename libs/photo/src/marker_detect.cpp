// The one file that includes OpenCV's aruco detector for printed targets (marker_detect.hpp).
#include "tk/photo/marker_detect.hpp"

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

// Intersection of the diagonals c0-c2 and c1-c3 (homogeneous lines), or the corners' mean when
// they are parallel (a degenerate quadrilateral).
Eigen::Vector2d DiagonalIntersection(const std::array<Eigen::Vector2d, 4>& c) {
  const auto h = [](const Eigen::Vector2d& p) { return Eigen::Vector3d(p.x(), p.y(), 1.0); };
  const Eigen::Vector3d p = h(c[0]).cross(h(c[2])).cross(h(c[1]).cross(h(c[3])));
  if (std::abs(p.z()) < 1e-12) return 0.25 * (c[0] + c[1] + c[2] + c[3]);
  return p.head<2>() / p.z();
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
    for (int j = 0; j < 4; ++j) d.corners[j] = Eigen::Vector2d(quad[j].x + 0.5, quad[j].y + 0.5);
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
