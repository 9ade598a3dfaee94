#include "tk/io/photo_image.hpp"
#include "tk/photo/calibrate.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>
#include <nlohmann/json.hpp>
#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "tk/core/atomic_file.hpp"
#include "tk/core/error.hpp"
#include "tk/core/parallel.hpp"
#include "tk/io/aruco_dictionary.hpp"
#include "tk/report/figures.hpp"
#include "tk/core/statistics.hpp"

namespace tk::photo {
namespace {

constexpr int kMinHalfWindowPx = 2;
constexpr int kMaxHalfWindowPx = 15;

int ArucoDictionaryId(const std::string& name) {
  const auto dictionary = io::FindArucoDictionary(name);
  if (!dictionary) {
    throw UsageError("unknown ArUco dictionary '" + name + "' (one of " + io::ArucoDictionaryNames() +
                     ")");
  }
  return dictionary->opencv_id;
}

using core::Median;

// Median side of the squares between neighbouring detected chessboard corners [px].
double ChessboardSquarePx(const std::vector<cv::Point2f>& corners, int cols, int rows) {
  std::vector<double> d;
  for (int j = 0; j < rows; ++j) {
    for (int i = 0; i + 1 < cols; ++i) {
      d.push_back(cv::norm(corners[j * cols + i + 1] - corners[j * cols + i]));
    }
  }
  for (int j = 0; j + 1 < rows; ++j) {
    for (int i = 0; i < cols; ++i) {
      d.push_back(cv::norm(corners[(j + 1) * cols + i] - corners[j * cols + i]));
    }
  }
  return Median(d);
}

// Per corner: the shortest distance to its grid neighbours [px], i.e. the side of the most
// foreshortened square touching the corner. A window sized from the view's median square
// reaches past the near squares of a strongly tilted board (their edges and the board's border
// then pull the corner), so the window follows the local side instead.
std::vector<double> LocalSquarePx(const std::vector<cv::Point2f>& corners, int cols, int rows) {
  std::vector<double> side(corners.size(), std::numeric_limits<double>::infinity());
  for (int j = 0; j < rows; ++j) {
    for (int i = 0; i < cols; ++i) {
      const int k = j * cols + i;
      for (const auto& [di, dj] : {std::pair{1, 0}, std::pair{0, 1}}) {
        const int ii = i + di, jj = j + dj;
        if (ii >= cols || jj >= rows) continue;
        const int m = jj * cols + ii;
        const double d = cv::norm(corners[m] - corners[k]);
        side[k] = std::min(side[k], d);
        side[m] = std::min(side[m], d);
      }
    }
  }
  return side;
}

struct Detection {
  std::vector<cv::Point3f> object;
  std::vector<cv::Point2f> image;
};

}  // namespace

bool CalibrateOptions::Check(std::string* why) const {
  auto fail = [&](const std::string& w) {
    if (why) *why = w;
    return false;
  };
  if (cols < 2 || rows < 2) return fail("--cols and --rows (inner corners) must be >= 2");
  if (board == CalibrationBoard::kChessboard && cols == rows) {
    return fail("a chessboard with as many inner corners per row as per column is ambiguous "
                "in orientation; use --cols != --rows");
  }
  if (!(square_m > 0) || !std::isfinite(square_m)) return fail("--square-m must be > 0");
  if (!(marker_ratio > 0 && marker_ratio < 1)) return fail("--marker-ratio must be in (0, 1)");
  if (!(subpix_window_fraction > 0 && subpix_window_fraction < 0.5)) {
    return fail("--subpix-window-fraction must be in (0, 0.5) (the window must stay inside the "
                "squares around a corner)");
  }
  if (subpix_window_px < 0) return fail("--subpix-window-px must be >= 0 (0 = from the square)");
  if (min_views < 1) return fail("--min-views must be >= 1");
  if (min_corners_charuco < 6) return fail("--min-corners-charuco must be >= 6");
  if (histogram_bins < 1) return fail("--histogram-bins must be >= 1");
  return true;
}

CalibrationResult RunCalibrate(const CalibrateOptions& options,
                               const std::vector<ImageInput>& images, core::Progress& progress) {
  std::string why;
  if (!options.Check(&why)) throw UsageError(why);
  if (images.empty()) throw Error("no calibration images");

  // Sizes first (cheap header reads are not available in OpenCV 4.6: decode once, keep grey).
  const std::size_t n = images.size();
  std::vector<cv::Mat> grey(n);
  core::ParallelFor(0, static_cast<std::int64_t>(n), [&](std::int64_t i) {
    // Decoded as match decodes it (stored pixel order), so the calibration fits its images.
    try {
      grey[i] = io::ReadPhoto(images[i].path, io::PhotoChannels::kGrey);
    } catch (const Error&) {
      grey[i] = cv::Mat();  // listed below with the other unreadable images
    }
  });
  std::vector<std::string> unreadable;
  for (std::size_t i = 0; i < n; ++i) {
    if (grey[i].empty()) unreadable.push_back(images[i].path.string());
  }
  if (!unreadable.empty()) {
    std::string list;
    for (const auto& u : unreadable) list += (list.empty() ? "'" : ", '") + u + "'";
    throw Error("cannot read image(s) " + list + " (missing, empty or not an image)");
  }
  const cv::Size size = grey[0].size();
  for (std::size_t i = 1; i < n; ++i) {
    if (grey[i].size() != size) {
      throw Error("image '" + images[i].path.string() + "' is " + std::to_string(grey[i].cols) +
                  " x " + std::to_string(grey[i].rows) + " px but '" + images[0].path.string() +
                  "' is " + std::to_string(size.width) + " x " + std::to_string(size.height) +
                  " px: one calibration needs one image size");
    }
  }

  cv::Ptr<cv::aruco::Dictionary> dictionary;
  cv::Ptr<cv::aruco::CharucoBoard> charuco;
  if (options.board == CalibrationBoard::kCharuco) {
    dictionary = cv::aruco::getPredefinedDictionary(ArucoDictionaryId(options.dictionary));
    charuco = cv::aruco::CharucoBoard::create(
        options.cols + 1, options.rows + 1, static_cast<float>(options.square_m),
        static_cast<float>(options.square_m * options.marker_ratio), dictionary);
  }

  CalibrationResult result;
  result.views.resize(n);
  std::vector<Detection> detections(n);
  progress.Start("corner detection", n);
  core::ParallelFor(0, static_cast<std::int64_t>(n), [&](std::int64_t i) {
    CalibrationView& view = result.views[i];
    view.name = images[i].name;
    Detection& det = detections[i];
    if (options.board == CalibrationBoard::kChessboard) {
      std::vector<cv::Point2f> corners;
      const bool found = cv::findChessboardCorners(
          grey[i], cv::Size(options.cols, options.rows), corners,
          cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE);
      if (!found) {
        view.reason = "chessboard of " + std::to_string(options.cols) + " x " +
                      std::to_string(options.rows) + " inner corners not found";
      } else {
        view.square_px = ChessboardSquarePx(corners, options.cols, options.rows);
        const std::vector<double> local = LocalSquarePx(corners, options.cols, options.rows);
        // Each corner with its own half-window (cornerSubPix refines every corner on its own,
        // so one call per corner gives what one call per window size would).
        std::vector<int> halves(corners.size());
        for (std::size_t k = 0; k < corners.size(); ++k) {
          halves[k] = options.subpix_window_px > 0
                          ? options.subpix_window_px
                          : std::clamp(static_cast<int>(std::lround(
                                           options.subpix_window_fraction * local[k])),
                                       kMinHalfWindowPx, kMaxHalfWindowPx);
          std::vector<cv::Point2f> corner = {corners[k]};
          cv::cornerSubPix(grey[i], corner, cv::Size(halves[k], halves[k]), cv::Size(-1, -1),
                           cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50,
                                            1e-4));
          corners[k] = corner[0];
        }
        std::sort(halves.begin(), halves.end());
        view.subpix_half_window_px = halves[halves.size() / 2];
        view.subpix_half_window_min_px = halves.front();
        view.subpix_half_window_max_px = halves.back();
        for (int j = 0; j < options.rows; ++j) {
          for (int c = 0; c < options.cols; ++c) {
            det.object.emplace_back(static_cast<float>(c * options.square_m),
                                    static_cast<float>(j * options.square_m), 0.f);
          }
        }
        det.image = corners;
        for (int k = 0; k < options.cols * options.rows; ++k) view.corner_ids.push_back(k);
      }
    } else {
      std::vector<std::vector<cv::Point2f>> marker_corners;
      std::vector<int> ids;
      cv::aruco::detectMarkers(grey[i], dictionary, marker_corners, ids);
      cv::Mat charuco_corners, charuco_ids;
      if (!ids.empty()) {
        cv::aruco::interpolateCornersCharuco(marker_corners, ids, grey[i], charuco, charuco_corners,
                                             charuco_ids);
      }
      const int count = static_cast<int>(charuco_ids.total());
      if (count < options.min_corners_charuco) {
        view.reason = "ChArUco board not found (" + std::to_string(ids.size()) + " markers, " +
                      std::to_string(count) + " corners < " +
                      std::to_string(options.min_corners_charuco) + ")";
      } else {
        for (int k = 0; k < count; ++k) {
          const int id = charuco_ids.at<int>(k);
          det.object.push_back(charuco->chessboardCorners[static_cast<std::size_t>(id)]);
          det.image.push_back(charuco_corners.at<cv::Point2f>(k));
          view.corner_ids.push_back(id);
        }
      }
    }
    view.corners = static_cast<int>(det.image.size());
    for (const auto& p : det.image) view.corners_px.push_back({p.x, p.y});
    for (const auto& p : det.object) view.board_points_m.push_back({p.x, p.y, p.z});
    progress.Advance();
  });
  progress.Finish();

  std::vector<std::vector<cv::Point3f>> object_points;
  std::vector<std::vector<cv::Point2f>> image_points;
  std::vector<std::size_t> used;
  for (std::size_t i = 0; i < n; ++i) {
    if (result.views[i].reason.empty()) {
      used.push_back(i);
      object_points.push_back(detections[i].object);
      image_points.push_back(detections[i].image);
    }
  }
  if (used.empty()) {
    throw Error("no board found in any of the " + std::to_string(n) + " image(s) (first: '" +
                images[0].path.string() + "'); check --board, --cols, --rows (inner corners)");
  }
  if (static_cast<int>(used.size()) < options.min_views) {
    std::string list;
    for (std::size_t i : used) list += (list.empty() ? "'" : ", '") + images[i].path.string() + "'";
    throw Error("the board was found in only " + std::to_string(used.size()) + " image(s) (" +
                list + "); calibration needs at least " + std::to_string(options.min_views));
  }

  int flags = 0;
  if (options.fix_aspect_ratio) flags |= cv::CALIB_FIX_ASPECT_RATIO;
  if (options.zero_tangent) flags |= cv::CALIB_ZERO_TANGENT_DIST;
  if (!options.use_k3) flags |= cv::CALIB_FIX_K3;
  if (options.fix_principal_point) flags |= cv::CALIB_FIX_PRINCIPAL_POINT;
  cv::Mat K = cv::Mat::eye(3, 3, CV_64F), dist = cv::Mat::zeros(5, 1, CV_64F);
  std::vector<cv::Mat> rvecs, tvecs;
  progress.Start("calibrateCamera", 0);
  try {
    cv::calibrateCamera(object_points, image_points, size, K, dist, rvecs, tvecs, flags,
                        cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100,
                                         1e-12));
  } catch (const cv::Exception& e) {
    throw Error("calibration failed on " + std::to_string(used.size()) + " views: " + e.what());
  }
  progress.Finish();
  result.flags = flags;

  // Per-view errors recomputed from the final parameters (what anyone re-projecting gets).
  double sum_sq = 0;
  std::size_t count = 0;
  io::CameraIntrinsicsFile& cam = result.intrinsics;
  cam.extrinsic_parameters.resize(static_cast<Eigen::Index>(used.size()), 6);
  for (std::size_t u = 0; u < used.size(); ++u) {
    CalibrationView& view = result.views[used[u]];
    std::vector<cv::Point2f> projected;
    cv::projectPoints(object_points[u], rvecs[u], tvecs[u], K, dist, projected);
    double view_sq = 0;
    for (std::size_t k = 0; k < projected.size(); ++k) {
      const double e = cv::norm(projected[k] - image_points[u][k]);
      result.corner_errors_px.push_back(e);
      view_sq += e * e;
      view.max_px = std::max(view.max_px, e);
    }
    sum_sq += view_sq;
    count += projected.size();
    view.rms_px = std::sqrt(view_sq / static_cast<double>(projected.size()));
    view.used = true;
    for (int k = 0; k < 3; ++k) {
      view.rvec[k] = rvecs[u].at<double>(k);
      view.tvec[k] = tvecs[u].at<double>(k);
      cam.extrinsic_parameters(static_cast<Eigen::Index>(u), k) = view.rvec[k];
      cam.extrinsic_parameters(static_cast<Eigen::Index>(u), k + 3) = view.tvec[k];
    }
    cam.per_view_reprojection_errors.push_back(view.rms_px);
  }
  result.rms_px = std::sqrt(sum_sq / static_cast<double>(count));

  cam.image_width = size.width;
  cam.image_height = size.height;
  cam.nr_of_frames = static_cast<int>(used.size());
  cam.board_width = options.cols;
  cam.board_height = options.rows;
  cam.square_size = options.square_m;
  cam.flags = flags;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) cam.camera_matrix(r, c) = K.at<double>(r, c);
  }
  cam.distortion_coefficients.resize(5);
  for (int k = 0; k < 5; ++k) cam.distortion_coefficients(k) = dist.at<double>(k);
  cam.avg_reprojection_error = result.rms_px;
  cam.Validate("calibration result");

  const double top = std::max(1e-9, *std::max_element(result.corner_errors_px.begin(),
                                                      result.corner_errors_px.end()));
  result.histogram_max_px = top;
  result.histogram.assign(static_cast<std::size_t>(options.histogram_bins), 0);
  for (double e : result.corner_errors_px) {
    const int b = std::min(options.histogram_bins - 1,
                           static_cast<int>(e / top * options.histogram_bins));
    ++result.histogram[static_cast<std::size_t>(b)];
  }
  return result;
}

std::string CalibrationResultsJsonText(const CalibrationResult& r) {
  nlohmann::json j;
  const auto& K = r.intrinsics.camera_matrix;
  j["image_width"] = r.intrinsics.image_width;
  j["image_height"] = r.intrinsics.image_height;
  j["fx_px"] = K(0, 0);
  j["fy_px"] = K(1, 1);
  j["cx_px_opencv"] = K(0, 2);
  j["cy_px_opencv"] = K(1, 2);
  j["distortion"] = std::vector<double>(r.intrinsics.distortion_coefficients.data(),
                                        r.intrinsics.distortion_coefficients.data() + 5);
  j["flags"] = r.flags;
  j["rms_px"] = r.rms_px;
  int used = 0;
  nlohmann::json views = nlohmann::json::array(), rejected = nlohmann::json::array();
  for (const auto& v : r.views) {
    if (!v.used) {
      rejected.push_back({{"image", v.name}, {"reason", v.reason}});
      continue;
    }
    views.push_back({{"image", v.name},
                     {"extrinsics_row", used++},
                     {"corners", v.corners},
                     {"square_px", v.square_px},
                     {"subpix_half_window_px", v.subpix_half_window_px},
                     {"subpix_half_window_range_px",
                      {v.subpix_half_window_min_px, v.subpix_half_window_max_px}},
                     {"rms_px", v.rms_px},
                     {"max_px", v.max_px},
                     {"rvec", {v.rvec[0], v.rvec[1], v.rvec[2]}},
                     {"tvec", {v.tvec[0], v.tvec[1], v.tvec[2]}},
                     {"corner_ids", v.corner_ids},
                     {"corners_px_opencv", v.corners_px},
                     {"board_points_m", v.board_points_m}});
  }
  j["views_used"] = used;
  j["views"] = views;
  j["rejected"] = rejected;
  std::vector<double> sorted = r.corner_errors_px;
  std::sort(sorted.begin(), sorted.end());
  auto q = [&](double f) {
    return sorted.empty() ? 0.0 : sorted[std::min(sorted.size() - 1,
                                                  static_cast<std::size_t>(f * sorted.size()))];
  };
  j["corner_error_px"] = {{"count", sorted.size()},
                          {"median", q(0.5)},
                          {"p90", q(0.9)},
                          {"max", sorted.empty() ? 0.0 : sorted.back()},
                          {"histogram_max_px", r.histogram_max_px},
                          {"histogram", r.histogram}};
  return j.dump();
}

void WriteReprojectionErrorPng(const std::filesystem::path& path, const CalibrationResult& r,
                               const CalibrateOptions&) {
  report::BarChart chart;
  char title[160];
  std::snprintf(title, sizeof title, "Mean reprojection error per view (overall RMS %.3f px)",
                r.rms_px);
  chart.title = title;
  chart.x_label = "view (accepted, in input order)";
  chart.y_label = "RMS reprojection error [px]";
  for (const auto& v : r.views) {
    if (v.used) chart.values.push_back(v.rms_px);
  }
  chart.x_min = 0.5;
  chart.x_max = static_cast<double>(chart.values.size()) + 0.5;
  report::WriteBarChartPng(path, chart);
}

void WriteBoardPosesPng(const std::filesystem::path& path, const CalibrationResult& r,
                        const CalibrateOptions& options) {
  // Board outlines in the camera frame, seen by a virtual camera above and behind the real one.
  const double w = (options.cols - 1) * options.square_m, h = (options.rows - 1) * options.square_m;
  std::vector<std::vector<cv::Point3d>> outlines;
  double depth = 0;
  for (const auto& v : r.views) {
    if (!v.used) continue;
    cv::Mat R;
    cv::Rodrigues(cv::Vec3d(v.rvec[0], v.rvec[1], v.rvec[2]), R);
    std::vector<cv::Point3d> o;
    for (const auto& c : {cv::Vec3d(0, 0, 0), cv::Vec3d(w, 0, 0), cv::Vec3d(w, h, 0),
                          cv::Vec3d(0, h, 0)}) {
      cv::Mat p = R * cv::Mat(c) + cv::Mat(cv::Vec3d(v.tvec[0], v.tvec[1], v.tvec[2]));
      o.emplace_back(p.at<double>(0), p.at<double>(1), p.at<double>(2));
    }
    depth += (o[0].z + o[2].z) / 2;
    outlines.push_back(o);
  }
  if (outlines.empty()) throw Error("no board poses to draw");
  depth /= static_cast<double>(outlines.size());
  // Virtual view: rotate about the x axis by 35 deg and about y by -30 deg around the point
  // (0, 0, depth / 2), then look from 2.2 * depth away.
  const double ax = -35.0 * M_PI / 180, ay = 30.0 * M_PI / 180;
  const cv::Matx33d Rx(1, 0, 0, 0, std::cos(ax), -std::sin(ax), 0, std::sin(ax), std::cos(ax));
  const cv::Matx33d Ry(std::cos(ay), 0, std::sin(ay), 0, 1, 0, -std::sin(ay), 0, std::cos(ay));
  const cv::Matx33d Rv = Rx * Ry;
  const cv::Vec3d pivot(0, 0, depth / 2);
  const int W = 900, H = 700;
  const double f = 1250;
  auto project = [&](const cv::Point3d& p) {
    cv::Vec3d q = Rv * (cv::Vec3d(p.x, p.y, p.z) - pivot) + cv::Vec3d(0, 0, 2.2 * depth);
    return cv::Point(static_cast<int>(W / 2 + f * q[0] / q[2]),
                     static_cast<int>(H / 2 + f * q[1] / q[2]));
  };
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  // Camera frustum (image plane at depth * 0.2).
  const auto& K = r.intrinsics.camera_matrix;
  const double s = 0.2 * depth;
  std::vector<cv::Point3d> fr;
  for (const auto& [u, v] : {std::pair<double, double>{0, 0}, {r.intrinsics.image_width, 0},
                             {r.intrinsics.image_width, r.intrinsics.image_height},
                             {0, r.intrinsics.image_height}}) {
    fr.emplace_back(s * (u - K(0, 2)) / K(0, 0), s * (v - K(1, 2)) / K(1, 1), s);
  }
  const cv::Point c0 = project({0, 0, 0});
  for (int k = 0; k < 4; ++k) {
    cv::line(img, c0, project(fr[k]), cv::Scalar(60, 60, 60), 2, cv::LINE_AA);
    cv::line(img, project(fr[k]), project(fr[(k + 1) % 4]), cv::Scalar(60, 60, 60), 2, cv::LINE_AA);
  }
  cv::putText(img, "camera", c0 + cv::Point(6, 18), cv::FONT_HERSHEY_SIMPLEX, 0.5,
              cv::Scalar(60, 60, 60), 1, cv::LINE_AA);
  for (std::size_t b = 0; b < outlines.size(); ++b) {
    const report::Rgb rgb = report::CategoryColour(static_cast<int>(b));
    const cv::Scalar colour(rgb[2], rgb[1], rgb[0]);
    std::vector<cv::Point> poly;
    for (const auto& p : outlines[b]) poly.push_back(project(p));
    cv::polylines(img, poly, true, colour, 2, cv::LINE_AA);
    cv::circle(img, poly[0], 4, colour, cv::FILLED, cv::LINE_AA);  // board origin
    cv::putText(img, std::to_string(b), poly[2] + cv::Point(4, 4), cv::FONT_HERSHEY_SIMPLEX, 0.45,
                colour, 1, cv::LINE_AA);
  }
  cv::putText(img, "Board poses relative to the camera (camera frame, dot = board origin)",
              cv::Point(16, 28), cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(0, 0, 0), 1,
              cv::LINE_AA);
  std::vector<unsigned char> png;
  if (!cv::imencode(".png", img, png)) throw Error("cannot encode '" + path.string() + "'");
  core::WriteFileAtomically(path, [&](std::ostream& out) {
    out.write(reinterpret_cast<const char*>(png.data()), static_cast<std::streamsize>(png.size()));
  });
}

void RefuseOutputOverInputs(const std::vector<ImageInput>& images,
                            const std::filesystem::path& output_dir) {
  std::error_code ec;
  const auto out = std::filesystem::weakly_canonical(output_dir, ec);
  for (const auto& im : images) {
    const auto folder = std::filesystem::weakly_canonical(im.path, ec).parent_path();
    if (folder == out) {
      throw UsageError("output folder '" + output_dir.string() + "' holds the input '" +
                       im.path.string() + "': choose another -o (inputs are never overwritten)");
    }
  }
}

void UndistortImages(const io::CameraIntrinsicsFile& camera, const std::vector<ImageInput>& images,
                     const std::filesystem::path& output_dir, core::Progress& progress) {
  RefuseOutputOverInputs(images, output_dir);
  cv::Mat K(3, 3, CV_64F), dist(static_cast<int>(camera.distortion_coefficients.size()), 1, CV_64F);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) K.at<double>(r, c) = camera.camera_matrix(r, c);
  }
  for (int k = 0; k < dist.rows; ++k) dist.at<double>(k) = camera.distortion_coefficients(k);
  const cv::Size size(camera.image_width, camera.image_height);
  cv::Mat map1, map2;
  cv::initUndistortRectifyMap(K, dist, cv::Mat(), K, size, CV_32FC1, map1, map2);
  core::AtomicDirectory out(output_dir);
  progress.Start("undistort", images.size());
  core::ParallelFor(0, static_cast<std::int64_t>(images.size()), [&](std::int64_t i) {
    const auto& im = images[static_cast<std::size_t>(i)];
    const cv::Mat src = cv::imread(im.path.string(), cv::IMREAD_UNCHANGED);
    if (src.empty()) throw Error("cannot read image '" + im.path.string() + "'");
    if (src.size() != size) {
      throw Error("image '" + im.path.string() + "' is " + std::to_string(src.cols) + " x " +
                  std::to_string(src.rows) + " px but the camera file is for " +
                  std::to_string(size.width) + " x " + std::to_string(size.height) + " px");
    }
    cv::Mat dst;
    cv::remap(src, dst, map1, map2, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
    const auto target = out.path() / im.name;
    if (!cv::imwrite(target.string(), dst)) {
      throw Error("cannot write '" + (output_dir / im.name).string() + "'");
    }
    progress.Advance();
  });
  progress.Finish();
  bool named_camera = false;
  for (const auto& im : images) named_camera |= im.name == "camera.yml";
  if (!named_camera) {
    io::CameraIntrinsicsFile pinhole;
    pinhole.image_width = camera.image_width;
    pinhole.image_height = camera.image_height;
    pinhole.camera_matrix = camera.camera_matrix;
    pinhole.distortion_coefficients = Eigen::VectorXd::Zero(5);
    io::WriteCameraYaml(out.path() / "camera.yml", pinhole);
  }
  out.Commit();
}

}  // namespace tk::photo
