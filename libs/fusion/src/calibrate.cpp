#include "tk/fusion/calibrate.hpp"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <array>
#include <cmath>
#include <optional>
#include <unordered_map>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "tk/core/error.hpp"
#include "tk/core/random.hpp"
#include "tk/fusion/rig.hpp"
#include "tk/geometry/point_index.hpp"
#include "tk/geometry/principal_axes.hpp"
#include "tk/io/photo_image.hpp"
#include "tk/io/point_cloud_io.hpp"
#include "tk/io/rigid_json.hpp"

namespace tk::fusion {
namespace {

// In-plane noise of a board point once it is moved along its ray onto the fitted plane: the
// range noise is gone, what is left is the angular noise (0.05 deg = 3.5 mm at 4 m) and the
// spacing of the scan at the outline.
constexpr double kEdgeSigma_m = 0.01;
constexpr double kEdgeBand_m = 0.1;  // points this close to the outline get the outline term

struct BoardInCamera {
  Eigen::Vector3d normal, centre, axis_x, axis_y;  // normal towards the camera
  double offset = 0.0;                             // normal . x = offset
  std::vector<Eigen::Vector2d> outline_px;         // OpenCV pixels of the 4 outline corners
  double rms_px = 0.0;
  double max_px = 0.0;
  int corners_over_flag = 0;
  geometry::Rigid3d camera_from_board;  // PnP
  std::vector<Eigen::Vector3d> object;  // corner grid in the board frame
  std::vector<Eigen::Vector2d> normalized;  // detected corners, undistorted (x/z, y/z)
};

struct BoardInLidar {
  std::vector<Eigen::Vector3d> points;
  Eigen::Vector3d normal, centroid;  // normal towards the LiDAR
  double offset = 0.0;
  double rms_m = 0.0;
};

template <typename T>
void BoardFromCamera(const T* board_aa, const T* board_t, const T* x, T* out) {
  // camera_from_board = [R_b | t_b]; board_from_camera x = R_b^T (x - t_b).
  const T d[3] = {x[0] - board_t[0], x[1] - board_t[1], x[2] - board_t[2]};
  const T inv[3] = {-board_aa[0], -board_aa[1], -board_aa[2]};
  ceres::AngleAxisRotatePoint(inv, d, out);
}

// A chessboard corner of one view: its reprojection in normalised camera coordinates, scaled by
// the focal lengths to pixels, over the view's corner noise. Parameters: camera_from_board.
struct CornerResidual {
  CornerResidual(const Eigen::Vector3d& object, const Eigen::Vector2d& normalized, double fx, double fy, double sigma_px)
      : object_(object), normalized_(normalized), fx_(fx), fy_(fy), sigma_(sigma_px) {}
  template <typename T>
  bool operator()(const T* const board_aa, const T* const board_t, T* r) const {
    const T o[3] = {T(object_.x()), T(object_.y()), T(object_.z())};
    T x[3];
    ceres::AngleAxisRotatePoint(board_aa, o, x);
    for (int i = 0; i < 3; ++i) x[i] += board_t[i];
    r[0] = T(fx_) * (x[0] / x[2] - T(normalized_.x())) / T(sigma_);
    r[1] = T(fy_) * (x[1] / x[2] - T(normalized_.y())) / T(sigma_);
    return true;
  }
  Eigen::Vector3d object_;
  Eigen::Vector2d normalized_;
  double fx_, fy_, sigma_;
};

// A LiDAR board point of one view, as its ray u and measured range r (the LiDAR's noise is along
// the ray): LidarPlaneResidual is the range residual r - rho to the board plane, rho = d_L /
// (n_L . u) with the plane of the current board pose moved into the LiDAR frame, over the view's
// range noise (the orthogonal distance of the raw point would tilt the plane towards the rays:
// the range noise is not isotropic); LidarEdgeResidual, for points near the outline, is the
// distance of the ray's point on that plane (rho u) to the board outline where it falls outside.
// Parameters: camera_from_lidar, camera_from_board.
template <typename T>
struct LidarPlane {
  T nl[3];
  T dl;
};
// The board plane of the current board pose, in the LiDAR frame: n_L = R^T n_c, d_L = d_c - n_c . t.
template <typename T>
LidarPlane<T> BoardPlaneInLidar(const T* aa, const T* t, const T* board_aa, const T* board_t) {
  const T z[3] = {T(0), T(0), T(1)};
  T nc[3];
  ceres::AngleAxisRotatePoint(board_aa, z, nc);
  const T dc = nc[0] * board_t[0] + nc[1] * board_t[1] + nc[2] * board_t[2];
  const T inv[3] = {-aa[0], -aa[1], -aa[2]};
  LidarPlane<T> pl;
  ceres::AngleAxisRotatePoint(inv, nc, pl.nl);
  pl.dl = dc - (nc[0] * t[0] + nc[1] * t[1] + nc[2] * t[2]);
  return pl;
}

struct LidarPlaneResidual {
  LidarPlaneResidual(const Eigen::Vector3d& p, double sigma_m) : u_(p.normalized()), range_(p.norm()), sigma_(sigma_m) {}
  template <typename T>
  bool operator()(const T* const aa, const T* const t, const T* const board_aa, const T* const board_t, T* r) const {
    const LidarPlane<T> pl = BoardPlaneInLidar(aa, t, board_aa, board_t);
    const T nu = pl.nl[0] * T(u_.x()) + pl.nl[1] * T(u_.y()) + pl.nl[2] * T(u_.z());
    r[0] = (T(range_) - pl.dl / nu) / T(sigma_);
    return true;
  }
  Eigen::Vector3d u_;
  double range_, sigma_;
};

struct LidarEdgeResidual {
  LidarEdgeResidual(const Eigen::Vector3d& p, double a, double h) : u_(p.normalized()), a_(a), h_(h) {}
  template <typename T>
  bool operator()(const T* const aa, const T* const t, const T* const board_aa, const T* const board_t, T* r) const {
    const LidarPlane<T> pl = BoardPlaneInLidar(aa, t, board_aa, board_t);
    const T rho = pl.dl / (pl.nl[0] * T(u_.x()) + pl.nl[1] * T(u_.y()) + pl.nl[2] * T(u_.z()));
    const T q[3] = {rho * T(u_.x()), rho * T(u_.y()), rho * T(u_.z())};
    T xq[3], bq[3];
    ceres::AngleAxisRotatePoint(aa, q, xq);
    for (int i = 0; i < 3; ++i) xq[i] += t[i];
    BoardFromCamera(board_aa, board_t, xq, bq);
    const T au = ceres::abs(bq[0]) - T(a_);
    const T av = ceres::abs(bq[1]) - T(h_);
    r[0] = au > T(0) ? au / T(kEdgeSigma_m) : T(0);
    r[1] = av > T(0) ? av / T(kEdgeSigma_m) : T(0);
    return true;
  }
  Eigen::Vector3d u_;
  double a_, h_;
};

// The range residual of one LiDAR point to the plane m . x = 1 (m = n / d).
struct RayPlaneResidual {
  explicit RayPlaneResidual(const Eigen::Vector3d& p) : u_(p.normalized()), range_(p.norm()) {}
  template <typename T>
  bool operator()(const T* const m, T* r) const {
    r[0] = T(range_) - T(1) / (m[0] * T(u_.x()) + m[1] * T(u_.y()) + m[2] * T(u_.z()));
    return true;
  }
  Eigen::Vector3d u_;
  double range_;
};

std::string ViewName(const CalibrationView& v) { return v.image.filename().string(); }

// Camera side; returns an empty optional with `why` set when the board is not found.
std::optional<BoardInCamera> DetectBoard(const geometry::Camera& camera, const cv::Mat& gray,
                                         const CalibrateOptions& o, std::string* why) {
  const cv::Size pattern(o.corners_x, o.corners_y);
  std::vector<cv::Point2f> corners;
  if (!cv::findChessboardCorners(gray, pattern, corners,
                                 cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE)) {
    *why = "no " + std::to_string(o.corners_x) + "x" + std::to_string(o.corners_y) + " chessboard found";
    return std::nullopt;
  }
  // Sub-pixel window from the square size in pixels (a fixed window spoils small squares).
  double spacing = 0.0;
  int pairs = 0;
  for (int j = 0; j < o.corners_y; ++j) {
    for (int i = 0; i + 1 < o.corners_x; ++i) {
      spacing += cv::norm(corners[j * o.corners_x + i + 1] - corners[j * o.corners_x + i]);
      ++pairs;
    }
  }
  spacing /= std::max(1, pairs);
  const int half = std::clamp(static_cast<int>(std::lround(0.35 * spacing)), 2, 11);
  cv::cornerSubPix(gray, corners, cv::Size(half, half), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 100, 1e-4));
  std::vector<cv::Point3d> object;
  for (int j = 0; j < o.corners_y; ++j) {
    for (int i = 0; i < o.corners_x; ++i) {
      object.emplace_back((i - 0.5 * (o.corners_x - 1)) * o.square_m, (j - 0.5 * (o.corners_y - 1)) * o.square_m, 0.0);
    }
  }
  const geometry::OpenCVCalibration cv_cal = camera.ToOpenCV();
  cv::Mat k(3, 3, CV_64F), dist(1, static_cast<int>(cv_cal.distortion.size()), CV_64F);
  for (int r = 0; r < 3; ++r) for (int c = 0; c < 3; ++c) k.at<double>(r, c) = cv_cal.camera_matrix(r, c);
  for (int i = 0; i < dist.cols; ++i) dist.at<double>(0, i) = cv_cal.distortion[i];
  std::vector<cv::Point2d> image_points(corners.begin(), corners.end());
  cv::Mat rvec, tvec;
  if (!cv::solvePnP(object, image_points, k, dist, rvec, tvec, false, cv::SOLVEPNP_IPPE) ||
      !cv::solvePnP(object, image_points, k, dist, rvec, tvec, true, cv::SOLVEPNP_ITERATIVE)) {
    *why = "the board pose (PnP) failed";
    return std::nullopt;
  }
  std::vector<cv::Point2d> reprojected;
  cv::projectPoints(object, rvec, tvec, k, dist, reprojected);
  BoardInCamera b;
  double sum2 = 0.0;
  for (std::size_t i = 0; i < reprojected.size(); ++i) {
    const double e = cv::norm(reprojected[i] - image_points[i]);
    sum2 += e * e;
    b.max_px = std::max(b.max_px, e);
    b.corners_over_flag += e > o.flag_px;
  }
  b.rms_px = std::sqrt(sum2 / static_cast<double>(reprojected.size()));
  cv::Mat rmat;
  cv::Rodrigues(rvec, rmat);
  Eigen::Matrix3d r;
  for (int i = 0; i < 3; ++i) for (int j = 0; j < 3; ++j) r(i, j) = rmat.at<double>(i, j);
  b.centre = Eigen::Vector3d(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2));
  b.axis_x = r.col(0);
  b.axis_y = r.col(1);
  b.normal = r.col(2);
  if (b.normal.dot(b.centre) > 0) b.normal = -b.normal;
  b.offset = b.normal.dot(b.centre);
  b.camera_from_board = geometry::Rigid3d(Eigen::Quaterniond(r).normalized(), b.centre);
  const double a = 0.5 * (o.corners_x + 1) * o.square_m + o.margin_m;
  const double h = 0.5 * (o.corners_y + 1) * o.square_m + o.margin_m;
  std::vector<cv::Point3d> outline = {{-a, -h, 0}, {a, -h, 0}, {a, h, 0}, {-a, h, 0}};
  std::vector<cv::Point2d> outline_px;
  cv::projectPoints(outline, rvec, tvec, k, dist, outline_px);
  for (const auto& p : outline_px) b.outline_px.emplace_back(p.x, p.y);
  for (std::size_t i = 0; i < object.size(); ++i) {
    const auto n = camera.TryCamFromImg(geometry::ColmapFromOpenCVPixel(Eigen::Vector2d(image_points[i].x, image_points[i].y)));
    if (!n) {
      *why = "a chessboard corner lies where the distortion cannot be inverted";
      return std::nullopt;
    }
    b.object.emplace_back(object[i].x, object[i].y, object[i].z);
    b.normalized.push_back(*n);
  }
  return b;
}

std::optional<BoardInLidar> ExtractBoard(const io::PointCloud& cloud, const CalibrateOptions& o,
                                         std::uint64_t seed, std::string* why) {
  const io::ScalarField* intensity = cloud.FindField("intensity");
  std::vector<Eigen::Vector3d> cand;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3d p = cloud.origin + cloud.positions[i];
    const double range = p.norm();
    if (range < o.min_range_m || range > o.max_range_m) continue;
    if (intensity && intensity->values[i] < o.min_intensity) continue;
    cand.push_back(p);
  }
  if (static_cast<int>(cand.size()) < o.min_board_points) {
    *why = "only " + std::to_string(cand.size()) + " LiDAR returns within range and intensity";
    return std::nullopt;
  }
  core::Rng rng(seed);
  std::vector<int> best;
  for (int it = 0; it < 400; ++it) {
    const auto& a = cand[rng.Index(cand.size())];
    const auto& b = cand[rng.Index(cand.size())];
    const auto& c = cand[rng.Index(cand.size())];
    Eigen::Vector3d n = (b - a).cross(c - a);
    if (n.norm() < 1e-9) continue;
    n.normalize();
    std::vector<int> in;
    for (std::size_t i = 0; i < cand.size(); ++i) {
      if (std::abs(n.dot(cand[i] - a)) < o.plane_threshold_m) in.push_back(static_cast<int>(i));
    }
    if (in.size() > best.size()) best.swap(in);
  }
  std::vector<Eigen::Vector3d> inliers;
  for (int i : best) inliers.push_back(cand[static_cast<std::size_t>(i)]);
  if (static_cast<int>(inliers.size()) < o.min_board_points) {
    *why = "no plane with " + std::to_string(o.min_board_points) + " LiDAR returns";
    return std::nullopt;
  }
  // Largest connected cluster, linked on one representative point per cell of half the linking
  // radius (a dense board has thousands of points within the radius of each).
  const double cell = 0.5 * o.cluster_radius_m;
  std::unordered_map<std::uint64_t, int> cell_of;
  std::vector<Eigen::Vector3d> reps;
  std::vector<int> rep_of(inliers.size());
  for (std::size_t i = 0; i < inliers.size(); ++i) {
    const Eigen::Vector3d c = (inliers[i] / cell).array().floor();
    const std::uint64_t key = (static_cast<std::uint64_t>(static_cast<std::int64_t>(c.x()) & 0x1FFFFF) << 42) |
                              (static_cast<std::uint64_t>(static_cast<std::int64_t>(c.y()) & 0x1FFFFF) << 21) |
                              static_cast<std::uint64_t>(static_cast<std::int64_t>(c.z()) & 0x1FFFFF);
    const auto [it, fresh] = cell_of.emplace(key, static_cast<int>(reps.size()));
    if (fresh) reps.push_back(inliers[i]);
    rep_of[i] = it->second;
  }
  const geometry::PointIndex index(reps);
  std::vector<int> rep_label(reps.size(), -1);
  std::vector<int> sizes;
  std::vector<int> queue, nb;
  for (std::size_t s = 0; s < reps.size(); ++s) {
    if (rep_label[s] >= 0) continue;
    const int id = static_cast<int>(sizes.size());
    sizes.push_back(0);
    queue.assign(1, static_cast<int>(s));
    rep_label[s] = id;
    while (!queue.empty()) {
      const int q = queue.back();
      queue.pop_back();
      index.Radius(reps[static_cast<std::size_t>(q)], o.cluster_radius_m, &nb, geometry::PointIndex::Order::kAny);
      for (int j : nb) {
        if (rep_label[static_cast<std::size_t>(j)] < 0) {
          rep_label[static_cast<std::size_t>(j)] = id;
          queue.push_back(j);
        }
      }
    }
  }
  std::vector<int> label(inliers.size());
  for (std::size_t i = 0; i < inliers.size(); ++i) {
    label[i] = rep_label[static_cast<std::size_t>(rep_of[i])];
    ++sizes[static_cast<std::size_t>(label[i])];
  }
  const int biggest = static_cast<int>(std::max_element(sizes.begin(), sizes.end()) - sizes.begin());
  BoardInLidar b;
  for (std::size_t i = 0; i < inliers.size(); ++i) if (label[i] == biggest) b.points.push_back(inliers[i]);
  if (static_cast<int>(b.points.size()) < o.min_board_points) {
    *why = "the board cluster has only " + std::to_string(b.points.size()) + " LiDAR points";
    return std::nullopt;
  }
  const geometry::PrincipalAxes pca = geometry::ComputePrincipalAxes(b.points);
  b.normal = pca.axes.col(0);
  b.centroid = pca.centroid;
  if (b.normal.dot(b.centroid) > 0) b.normal = -b.normal;
  b.offset = b.normal.dot(b.centroid);
  // The orthogonal fit (PCA) tilts the plane towards the rays, along which the range noise lies:
  // refine it on the range residuals (maximum likelihood for range noise).
  if (std::abs(b.offset) > 1e-6) {
    Eigen::Vector3d m = b.normal / b.offset;
    ceres::Problem plane;
    for (const auto& p : b.points) {
      plane.AddResidualBlock(new ceres::AutoDiffCostFunction<RayPlaneResidual, 1, 3>(new RayPlaneResidual(p)), nullptr, m.data());
    }
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
    so.logging_type = ceres::SILENT;
    so.num_threads = 1;
    ceres::Solver::Summary summary;
    ceres::Solve(so, &plane, &summary);
    if (summary.IsSolutionUsable() && m.norm() > 0) {
      b.normal = m.normalized();
      b.offset = 1.0 / m.norm();
      if (b.normal.dot(b.centroid) > 0) {
        b.normal = -b.normal;
        b.offset = -b.offset;
      }
    }
  }
  double s2 = 0.0;
  for (const auto& p : b.points) s2 += std::pow(p.norm() - b.offset / b.normal.dot(p.normalized()), 2);
  b.rms_m = std::sqrt(s2 / static_cast<double>(b.points.size()));  // along the rays
  return b;
}

double Cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

// Distance of a pixel outside a convex polygon to it (0 inside).
double OutsideDistance(const std::vector<Eigen::Vector2d>& poly, const Eigen::Vector2d& p) {
  double area = 0.0;
  for (std::size_t i = 0; i < poly.size(); ++i) area += Cross2(poly[i], poly[(i + 1) % poly.size()]);
  bool inside = true;
  double best = 1e300;
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Eigen::Vector2d a = poly[i], b = poly[(i + 1) % poly.size()];
    if (Cross2(b - a, p - a) * area < 0) inside = false;
    const double t = std::clamp((p - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
    best = std::min(best, (a + t * (b - a) - p).norm());
  }
  return inside ? 0.0 : best;
}

}  // namespace

bool CalibrateOptions::Check(std::string* why) const {
  auto fail = [&](const char* s) {
    if (why) *why = s;
    return false;
  };
  if (corners_x < 3 || corners_y < 3) return fail("the board needs at least 3x3 inner corners");
  if (!(square_m > 0.0) || !(margin_m >= 0.0)) return fail("square size must be positive, margin not negative");
  if (!(max_range_m > min_range_m && min_range_m >= 0.0)) return fail("LiDAR range window is empty");
  if (!(plane_threshold_m > 0.0 && cluster_radius_m > 0.0)) return fail("plane threshold and cluster radius must be positive");
  if (min_board_points < 10) return fail("min board points must be at least 10");
  if (max_iterations < 1 || !(tolerance > 0.0)) return fail("iterations and tolerance must be positive");
  if (!(flag_px > 0.0)) return fail("flag threshold must be positive");
  return true;
}

std::vector<CalibrationView> FindCalibrationViews(const std::filesystem::path& dir) {
  if (!std::filesystem::is_directory(dir)) throw Error("'" + dir.string() + "' is not a directory of calibration views");
  std::vector<CalibrationView> views;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    const auto ext = e.path().extension().string();
    if (ext != ".png" && ext != ".jpg" && ext != ".jpeg") continue;
    for (const char* c : {".ply", ".pcd", ".las", ".xyz"}) {
      auto cloud = e.path();
      cloud.replace_extension(c);
      if (std::filesystem::exists(cloud)) {
        views.push_back({e.path(), cloud});
        break;
      }
    }
  }
  std::sort(views.begin(), views.end(), [](const auto& a, const auto& b) { return a.image < b.image; });
  return views;
}

CalibrationResult CalibrateCameraLidar(const geometry::Camera& camera, const std::vector<CalibrationView>& views,
                                       const CalibrateOptions& o, std::uint64_t seed, core::Progress& progress) {
  std::string why;
  if (!o.Check(&why)) throw UsageError(why);
  struct Used {
    std::string name;
    BoardInCamera cam;
    BoardInLidar lidar;
  };
  std::vector<Used> used;
  nlohmann::json report;
  report["views"] = nlohmann::json::array();
  std::string rejected;
  progress.Start("calibration views", views.size());
  for (std::size_t v = 0; v < views.size(); ++v) {
    const cv::Mat gray = io::ReadPhoto(views[v].image, io::PhotoChannels::kGrey);
    CheckImageSize(camera, gray.cols, gray.rows, views[v].image, "the intrinsics");
    nlohmann::json entry = {{"image", views[v].image.string()}, {"lidar", views[v].cloud.string()}};
    auto cam = DetectBoard(camera, gray, o, &why);
    std::optional<BoardInLidar> lidar;
    if (cam) lidar = ExtractBoard(io::ReadPointCloud(views[v].cloud), o, seed + v, &why);
    if (!cam || !lidar) {
      entry["used"] = false;
      entry["why"] = why;
      rejected += " " + ViewName(views[v]) + ": " + why + ";";
    } else {
      entry["used"] = true;
      entry["corner_rms_px"] = cam->rms_px;
      entry["corner_max_px"] = cam->max_px;
      entry["corners_over_flag"] = cam->corners_over_flag;
      entry["lidar_board_points"] = lidar->points.size();
      entry["lidar_plane_rms_m"] = lidar->rms_m;
      entry["camera_from_board_pnp"] = io::RigidJson(cam->camera_from_board, "board pose from the corners (PnP)");
      entry["lidar_plane"] = {{"normal", {lidar->normal.x(), lidar->normal.y(), lidar->normal.z()}}, {"offset_m", lidar->offset}};
      used.push_back({ViewName(views[v]), *cam, *lidar});
    }
    report["views"].push_back(entry);
    progress.Advance();
  }
  progress.Finish();
  if (used.size() < 3) {
    throw Error("the calibration needs the board in at least 3 views (camera and LiDAR); it was found in " +
                std::to_string(used.size()) + " of " + std::to_string(views.size()) +
                (rejected.empty() ? std::string() : " —" + rejected));
  }
  // Closed-form start: rotation aligning the normals (Kabsch), translation from the offsets.
  Eigen::Matrix3d cross = Eigen::Matrix3d::Zero();
  for (const auto& u : used) cross += u.cam.normal * u.lidar.normal.transpose();
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(cross, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d fix = Eigen::Matrix3d::Identity();
  fix(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  const Eigen::Matrix3d r0 = svd.matrixU() * fix * svd.matrixV().transpose();
  Eigen::MatrixXd a(used.size(), 3);
  Eigen::VectorXd b(used.size());
  for (std::size_t i = 0; i < used.size(); ++i) {
    a.row(static_cast<Eigen::Index>(i)) = used[i].cam.normal.transpose();
    b[static_cast<Eigen::Index>(i)] = used[i].cam.offset - used[i].cam.normal.dot(r0 * used[i].lidar.centroid);
  }
  const Eigen::Vector3d t0 = a.colPivHouseholderQr().solve(b);
  double aa[3];
  ceres::RotationMatrixToAngleAxis(ceres::ColumnMajorAdapter3x3(r0.data()), aa);
  double t[3] = {t0.x(), t0.y(), t0.z()};
  ceres::Problem problem;
  const double half_w = 0.5 * (o.corners_x + 1) * o.square_m + o.margin_m;
  const double half_h = 0.5 * (o.corners_y + 1) * o.square_m + o.margin_m;
  // Joint maximum-likelihood refinement: camera_from_lidar and each view's camera_from_board
  // (started from PnP) against the chessboard corners in the image and the board points in the
  // LiDAR. The camera sees the board's position across the image precisely and its tilt poorly
  // (a small board far away); the LiDAR the reverse (its plane normal from thousands of points),
  // so neither sensor's board pose is taken as exact.
  const geometry::OpenCVCalibration cv_cal = camera.ToOpenCV();
  const double fx = cv_cal.camera_matrix(0, 0), fy = cv_cal.camera_matrix(1, 1);
  std::vector<std::array<double, 6>> board(used.size());
  for (std::size_t v = 0; v < used.size(); ++v) {
    const Used& u = used[v];
    const Eigen::Matrix3d rb = u.cam.camera_from_board.rotation.toRotationMatrix();
    ceres::RotationMatrixToAngleAxis(ceres::ColumnMajorAdapter3x3(rb.data()), board[v].data());
    for (int i = 0; i < 3; ++i) board[v][3 + static_cast<std::size_t>(i)] = u.cam.camera_from_board.translation[i];
    const double n = static_cast<double>(u.cam.object.size());
    const double sigma_px = std::max(0.05, u.cam.rms_px * std::sqrt(2.0 * n / (2.0 * n - 6.0)));
    for (std::size_t i = 0; i < u.cam.object.size(); ++i) {
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<CornerResidual, 2, 3, 3>(
                                   new CornerResidual(u.cam.object[i], u.cam.normalized[i], fx, fy, sigma_px)),
                               nullptr, board[v].data(), board[v].data() + 3);
    }
    const double sigma_m = std::max(1e-3, u.lidar.rms_m);
    // The outline term only for points whose ray meets the start's board plane within
    // kEdgeBand_m of the outline or outside it (elsewhere it stays 0).
    const geometry::Rigid3d board_from_lidar =
        u.cam.camera_from_board.Inverse() * geometry::Rigid3d(Eigen::Quaterniond(r0), t0);
    const geometry::Rigid3d lidar_from_board = board_from_lidar.Inverse();
    const Eigen::Vector3d n_l = lidar_from_board.rotation * Eigen::Vector3d::UnitZ();
    const double d_l = n_l.dot(lidar_from_board.translation);
    for (const auto& p : u.lidar.points) {
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<LidarPlaneResidual, 1, 3, 3, 3, 3>(
                                   new LidarPlaneResidual(p, sigma_m)),
                               nullptr, aa, t, board[v].data(), board[v].data() + 3);
      const Eigen::Vector3d ray = p.normalized();
      const Eigen::Vector3d in_board = board_from_lidar * (ray * (d_l / n_l.dot(ray)));
      if (std::abs(in_board.x()) < half_w - kEdgeBand_m && std::abs(in_board.y()) < half_h - kEdgeBand_m) continue;
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<LidarEdgeResidual, 2, 3, 3, 3, 3>(
                                   new LidarEdgeResidual(p, half_w, half_h)),
                               nullptr, aa, t, board[v].data(), board[v].data() + 3);
    }
  }
  ceres::Solver::Options so;
  so.minimizer_type = ceres::TRUST_REGION;
  so.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  so.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
  so.max_num_iterations = o.max_iterations;
  so.function_tolerance = o.tolerance;
  so.logging_type = ceres::SILENT;
  so.num_threads = 1;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  if (!summary.IsSolutionUsable()) throw Error("the extrinsics refinement failed: " + summary.message);
  Eigen::Matrix3d r;
  ceres::AngleAxisToRotationMatrix(aa, ceres::ColumnMajorAdapter3x3(r.data()));
  CalibrationResult result;
  result.camera_from_lidar = geometry::Rigid3d(Eigen::Quaterniond(r).normalized(), Eigen::Vector3d(t[0], t[1], t[2]));
  // Residuals and the reprojection check per view.
  int flagged_total = 0;
  std::size_t k = 0;
  for (auto& entry : report["views"]) {
    if (!entry["used"].get<bool>()) continue;
    const Used& u = used[k++];
    double s2 = 0.0;
    int flagged = 0;
    double worst = 0.0;
    for (const auto& p : u.lidar.points) {
      const Eigen::Vector3d x = result.camera_from_lidar * p;
      s2 += std::pow(u.cam.normal.dot(x) - u.cam.offset, 2);
      if (!(x.z() > 0)) {
        ++flagged;
        continue;
      }
      const Eigen::Vector2d px = geometry::OpenCVFromColmapPixel(camera.ImgFromCam(x.hnormalized()));
      const double out = OutsideDistance(u.cam.outline_px, px);
      worst = std::max(worst, out);
      flagged += out > o.flag_px;
    }
    {
      const auto& bv = board[k - 1];
      Eigen::Matrix3d rb;
      ceres::AngleAxisToRotationMatrix(bv.data(), ceres::ColumnMajorAdapter3x3(rb.data()));
      entry["camera_from_board"] = io::RigidJson(geometry::Rigid3d(Eigen::Quaterniond(rb).normalized(), Eigen::Vector3d(bv[3], bv[4], bv[5])),
                                                 "board pose refined with the extrinsics");
    }
    entry["plane_residual_rms_m"] = std::sqrt(s2 / static_cast<double>(u.lidar.points.size()));
    entry["points_outside_board_over_flag"] = flagged;
    entry["worst_outside_board_px"] = worst;
    flagged_total += flagged;
  }
  report["views_used"] = used.size();
  report["solver"] = {{"iterations", summary.iterations.size()},
                      {"initial_cost", summary.initial_cost},
                      {"final_cost", summary.final_cost},
                      {"termination", ceres::TerminationTypeToString(summary.termination_type)},
                      {"max_iterations", o.max_iterations},
                      {"function_tolerance", o.tolerance}};
  report["reprojection_check"] = {{"flag_px", o.flag_px}, {"flagged_points", flagged_total}};
  const geometry::Rigid3d start(Eigen::Quaterniond(r0), t0);
  report["closed_form_start"] = io::RigidJson(start, "camera_from_lidar before the refinement");
  result.report = report;
  return result;
}

}  // namespace tk::fusion
