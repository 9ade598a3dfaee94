#include "tk/fusion/project.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "tk/core/atomic_file.hpp"
#include "tk/core/error.hpp"
#include "tk/core/parallel.hpp"
#include "tk/fusion/rig.hpp"
#include "tk/io/photo_image.hpp"
#include "tk/io/ply.hpp"
#include "tk/io/point_cloud_io.hpp"

namespace tk::fusion {
namespace {

constexpr std::int64_t kChunk = 4096;

cv::Vec3b DepthColour(double t) {  // t in [0, 1]: near red -> far blue
  t = std::clamp(t, 0.0, 1.0);
  const double r = std::clamp(1.5 - std::abs(4.0 * t - 1.0), 0.0, 1.0);
  const double g = std::clamp(1.5 - std::abs(4.0 * t - 2.0), 0.0, 1.0);
  const double b = std::clamp(1.5 - std::abs(4.0 * t - 3.0), 0.0, 1.0);
  return cv::Vec3b(static_cast<uchar>(255 * b), static_cast<uchar>(255 * g), static_cast<uchar>(255 * r));
}

}  // namespace

bool ProjectOptions::Check(std::string* why) const {
  if (splat_radius_px < 0 || splat_radius_px > 20) {
    if (why) *why = "splat radius must be in [0, 20] px";
    return false;
  }
  if (!(depth_tolerance > 0.0 && depth_tolerance < 1.0)) {
    if (why) *why = "depth tolerance must be in (0, 1)";
    return false;
  }
  return true;
}

Projection ProjectPoints(const geometry::Camera& camera, const geometry::Rigid3d& camera_from_points,
                         const std::vector<Eigen::Vector3d>& points, const ProjectOptions& options) {
  const auto n = static_cast<std::int64_t>(points.size());
  Projection p;
  p.pixel.assign(points.size(), Eigen::Vector2d::Zero());
  p.depth.assign(points.size(), 0.0);
  p.in_view.assign(points.size(), 0);
  p.visible.assign(points.size(), 0);
  core::ParallelFor(0, (n + kChunk - 1) / kChunk, [&](std::int64_t c) {
    for (std::int64_t i = c * kChunk; i < std::min(n, (c + 1) * kChunk); ++i) {
      const auto k = static_cast<std::size_t>(i);
      const Eigen::Vector3d x = camera_from_points * points[k];
      if (!(x.z() > 1e-6)) continue;
      const Eigen::Vector2d pixel = camera.ImgFromCam(x.hnormalized());
      if (!(pixel.x() >= 0.0 && pixel.y() >= 0.0 && pixel.x() < camera.width && pixel.y() < camera.height)) continue;
      // Beyond the fold of a strong distortion a ray outside the view lands inside the image:
      // keep only pixels whose undistortion gives the same ray back.
      if (camera.HasDistortion()) {
        const auto back = camera.TryCamFromImg(pixel);
        if (!back || (*back - x.hnormalized()).norm() > 1e-6 * (1.0 + x.hnormalized().norm())) continue;
      }
      p.pixel[k] = pixel;
      p.depth[k] = x.z();
      p.in_view[k] = 1;
    }
  });
  // Z-buffer (sequential: a min over splats).
  const int w = camera.width;
  const int h = camera.height;
  std::vector<float> zbuf(static_cast<std::size_t>(w) * h, std::numeric_limits<float>::infinity());
  const int r = options.splat_radius_px;
  for (std::size_t k = 0; k < points.size(); ++k) {
    if (!p.in_view[k]) continue;
    ++p.in_view_count;
    const int cx = static_cast<int>(p.pixel[k].x());
    const int cy = static_cast<int>(p.pixel[k].y());
    for (int y = std::max(0, cy - r); y <= std::min(h - 1, cy + r); ++y) {
      for (int x = std::max(0, cx - r); x <= std::min(w - 1, cx + r); ++x) {
        float& z = zbuf[static_cast<std::size_t>(y) * w + x];
        z = std::min(z, static_cast<float>(p.depth[k]));
      }
    }
  }
  for (std::size_t k = 0; k < points.size(); ++k) {
    if (!p.in_view[k]) continue;
    const int cx = static_cast<int>(p.pixel[k].x());
    const int cy = static_cast<int>(p.pixel[k].y());
    const double nearest = zbuf[static_cast<std::size_t>(cy) * w + cx];
    if (p.depth[k] <= nearest * (1.0 + options.depth_tolerance)) {
      p.visible[k] = 1;
      ++p.visible_count;
    }
  }
  return p;
}

nlohmann::json RunFuseProject(const FuseProjectInputs& in, const ProjectOptions& options,
                              const std::filesystem::path& output_dir, core::Progress& progress) {
  std::string why;
  if (!options.Check(&why)) throw UsageError(why);
  const geometry::Camera camera = ReadCamera(in.intrinsics);
  const geometry::Rigid3d camera_from_lidar = ReadRigid(in.extrinsics, "camera_from_lidar");
  const cv::Mat image = io::ReadPhoto(in.image, io::PhotoChannels::kBgr);  // as calibrate saw it
  CheckImageSize(camera, image.cols, image.rows, in.image, in.intrinsics);
  io::PointCloud cloud = io::ReadPointCloud(in.cloud);
  if (cloud.empty()) throw Error(in.cloud.string() + ": the LiDAR file has no points");
  std::vector<Eigen::Vector3d> points(cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) points[i] = cloud.origin + cloud.positions[i];
  progress.Start("project points", 1);
  const Projection p = ProjectPoints(camera, camera_from_lidar, points, options);
  progress.Finish();
  if (p.in_view_count == 0) {
    throw Error(in.cloud.string() + ": no LiDAR point lies in the camera's view (check " +
                in.extrinsics.string() + " and that the scan and image belong together)");
  }
  cloud.colors.assign(cloud.size(), io::Rgb8{128, 128, 128});
  auto& visible = cloud.AddField("visible", io::ScalarType::kUInt8);
  auto& u = cloud.AddField("u", io::ScalarType::kFloat32);
  auto& v = cloud.AddField("v", io::ScalarType::kFloat32);
  auto& depth = cloud.AddField("depth", io::ScalarType::kFloat32);
  cv::Mat depth_png(camera.height, camera.width, CV_16UC1, cv::Scalar(0));
  cv::Mat overlay = image.clone();
  double far = 0.0;
  for (std::size_t i = 0; i < cloud.size(); ++i) if (p.visible[i]) far = std::max(far, p.depth[i]);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    visible.values[i] = p.visible[i];
    u.values[i] = p.in_view[i] ? p.pixel[i].x() : -1.0;
    v.values[i] = p.in_view[i] ? p.pixel[i].y() : -1.0;
    depth.values[i] = p.in_view[i] ? p.depth[i] : 0.0;
    if (!p.visible[i]) continue;
    const int x = static_cast<int>(p.pixel[i].x());
    const int y = static_cast<int>(p.pixel[i].y());
    const cv::Vec3b c = image.at<cv::Vec3b>(y, x);
    cloud.colors[i] = io::Rgb8{c[2], c[1], c[0]};
    auto& d = depth_png.at<std::uint16_t>(y, x);
    const auto mm = static_cast<std::uint16_t>(std::clamp(std::lround(p.depth[i] * 1000.0), 1L, 65535L));
    d = d == 0 ? mm : std::min(d, mm);
    cv::circle(overlay, cv::Point(x, y), 1, DepthColour(p.depth[i] / std::max(far, 1e-9)), cv::FILLED);
  }
  core::AtomicDirectory dir(output_dir);
  io::WritePly(dir.path() / "colored.ply", cloud);
  if (!cv::imwrite((dir.path() / "depth.png").string(), depth_png) ||
      !cv::imwrite((dir.path() / "overlay.png").string(), overlay)) {
    throw Error("cannot write the images into " + output_dir.string());
  }
  dir.Commit();
  nlohmann::json results;
  results["points"] = cloud.size();
  results["in_view"] = p.in_view_count;
  results["visible"] = p.visible_count;
  results["occluded"] = p.in_view_count - p.visible_count;
  results["max_depth_m"] = far;
  return results;
}

}  // namespace tk::fusion
