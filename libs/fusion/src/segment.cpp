#include "tk/fusion/segment.hpp"

#include <algorithm>
#include <cmath>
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
#include "tk/io/rigid_json.hpp"

namespace tk::fusion {
namespace {

double Cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

// Inside a convex polygon of either winding (edges included).
bool InsideConvex(const std::array<Eigen::Vector2d, 4>& q, const Eigen::Vector2d& p) {
  int sign = 0;
  for (int i = 0; i < 4; ++i) {
    const double c = Cross(q[(i + 1) % 4] - q[i], p - q[i]);
    if (c == 0.0) continue;
    const int s = c > 0 ? 1 : -1;
    if (sign == 0) sign = s;
    else if (s != sign) return false;
  }
  return true;
}

bool SectionFits(const geometry::Camera& camera, const geometry::Rigid3d& camera_from_roadway,
                 const std::array<Eigen::Vector3d, 4>& corners) {
  for (const auto& c : corners) {
    const Eigen::Vector3d x = camera_from_roadway * c;
    if (!(x.z() > 1e-6)) return false;
    const Eigen::Vector2d pixel = camera.ImgFromCam(x.hnormalized());
    if (pixel.x() < 0.0 || pixel.y() < 0.0 || pixel.x() > camera.width || pixel.y() > camera.height) return false;
    const auto back = camera.TryCamFromImg(pixel);
    if (!back || (*back - x.hnormalized()).norm() > 1e-6) return false;
  }
  return true;
}

std::array<Eigen::Vector3d, 4> Shifted(const std::array<Eigen::Vector3d, 4>& c, double d) {
  std::array<Eigen::Vector3d, 4> out = c;
  for (auto& p : out) p.y() -= d;
  return out;
}

const cv::Scalar kRegionColour[6] = {{0, 0, 0},       {255, 160, 60}, {60, 110, 160},
                                     {90, 200, 90},   {200, 90, 200}, {60, 60, 230}};

}  // namespace

const char* SurfaceName(int id) {
  switch (id) {
    case kRoof: return "roof";
    case kFloor: return "floor";
    case kLeftRib: return "left";
    case kRightRib: return "right";
    case kFace: return "face";
    default: return "none";
  }
}

int RoadwaySplit::RegionOf(const Eigen::Vector2d& n) const {
  const auto& p = inner_normalized;
  const auto& q = outer_normalized;
  if (!InsideConvex(q, n)) return kNoSurface;
  if (InsideConvex(p, n)) return kFace;
  if (InsideConvex({p[0], p[1], q[1], q[0]}, n)) return kRoof;
  if (InsideConvex({p[1], p[2], q[2], q[1]}, n)) return kRightRib;
  if (InsideConvex({p[2], p[3], q[3], q[2]}, n)) return kFloor;
  if (InsideConvex({p[3], p[0], q[0], q[3]}, n)) return kLeftRib;
  return kNoSurface;
}

RoadwaySplit SplitRoadway(const geometry::Camera& camera, const geometry::Rigid3d& roadway_from_camera,
                          const std::array<Eigen::Vector3d, 4>& inner) {
  RoadwaySplit s;
  s.roadway_from_camera = roadway_from_camera;
  s.inner_roadway = inner;
  const geometry::Rigid3d camera_from_roadway = roadway_from_camera.Inverse();
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector3d x = camera_from_roadway * inner[i];
    if (!(x.z() > 0.05)) {
      throw Error("face corner " + std::to_string(i + 1) + " lies " + std::to_string(x.z()) +
                  " m in front of the camera: the pose puts the camera at or behind the face");
    }
  }
  const double camera_y = roadway_from_camera.translation.y();
  const double face_y = 0.25 * (inner[0].y() + inner[1].y() + inner[2].y() + inner[3].y());
  if (!(camera_y < face_y - 0.1)) {
    throw Error("the camera (Y = " + std::to_string(camera_y) + " m) is not in front of the face (Y = " +
                std::to_string(face_y) + " m): the pose puts the camera behind the face");
  }
  if (!SectionFits(camera, camera_from_roadway, inner)) {
    throw Error("the face does not fit in the image from this pose (a corner falls outside)");
  }
  double lo = 0.0;                           // fits
  double hi = face_y - camera_y - 0.05;      // the section at the camera never fits
  if (SectionFits(camera, camera_from_roadway, Shifted(inner, hi))) {
    lo = hi;
  } else {
    for (int it = 0; it < 60; ++it) {
      const double mid = 0.5 * (lo + hi);
      (SectionFits(camera, camera_from_roadway, Shifted(inner, mid)) ? lo : hi) = mid;
    }
  }
  s.outer_depth_m = lo;
  s.outer_roadway = Shifted(inner, lo);
  for (int i = 0; i < 4; ++i) {
    s.inner_normalized[i] = (camera_from_roadway * s.inner_roadway[i]).hnormalized();
    s.outer_normalized[i] = (camera_from_roadway * s.outer_roadway[i]).hnormalized();
    s.inner_pixel[i] = camera.ImgFromCam(s.inner_normalized[i]);
    s.outer_pixel[i] = camera.ImgFromCam(s.outer_normalized[i]);
  }
  return s;
}

double RobustLocation(std::vector<double> v, double width) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  std::size_t best_lo = 0, best_hi = 1, lo = 0;
  for (std::size_t hi = 0; hi < v.size(); ++hi) {
    while (v[hi] - v[lo] > width) ++lo;
    if (hi + 1 - lo > best_hi - best_lo) {
      best_lo = lo;
      best_hi = hi + 1;
    }
  }
  const std::size_t n = best_hi - best_lo;
  return n % 2 ? v[best_lo + n / 2] : 0.5 * (v[best_lo + n / 2 - 1] + v[best_lo + n / 2]);
}

RoadwayDimensions MeasureRoadway(const std::vector<Eigen::Vector3d>& pts, const std::vector<std::uint8_t>& regions) {
  std::vector<double> values[6];
  std::vector<double> wall_y;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const int r = regions[i];
    if (r == kRoof || r == kFloor) values[r].push_back(pts[i].z());
    if (r == kLeftRib || r == kRightRib) values[r].push_back(pts[i].x());
    if (r == kFace) values[r].push_back(pts[i].y());
  }
  for (int r = 1; r <= 5; ++r) {
    if (values[r].size() < 20) {
      throw Error(std::string("only ") + std::to_string(values[r].size()) + " points fall on the " +
                  SurfaceName(r) + ": cannot measure the roadway (is the scan from this pose?)");
    }
  }
  constexpr double kWindow_m = 0.10;
  RoadwayDimensions d;
  d.z_roof = RobustLocation(values[kRoof], kWindow_m);
  d.z_floor = RobustLocation(values[kFloor], kWindow_m);
  d.x_left = RobustLocation(values[kLeftRib], kWindow_m);
  d.x_right = RobustLocation(values[kRightRib], kWindow_m);
  d.y_face = RobustLocation(values[kFace], kWindow_m);
  // Only points on their wall plane: a duct hanging inside the box projects into a wall's region
  // nearer than the outer section.
  wall_y.clear();
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const int r = regions[i];
    const double off = r == kRoof ? pts[i].z() - d.z_roof : r == kFloor ? pts[i].z() - d.z_floor
                     : r == kLeftRib ? pts[i].x() - d.x_left : r == kRightRib ? pts[i].x() - d.x_right : 1e9;
    if (std::abs(off) < kWindow_m) wall_y.push_back(pts[i].y());
  }
  std::sort(wall_y.begin(), wall_y.end());
  d.y_near = wall_y[static_cast<std::size_t>(0.005 * static_cast<double>(wall_y.size() - 1))];
  return d;
}

nlohmann::json RunFuseSegment(const SegmentInputs& in, const std::filesystem::path& output_dir,
                              core::Progress& progress) {
  const geometry::Camera camera = ReadCamera(in.intrinsics);
  const geometry::Rigid3d camera_from_lidar = ReadRigid(in.extrinsics, "camera_from_lidar");
  const geometry::Rigid3d nav_from_lidar = ReadRigid(in.rig, "nav_from_lidar");
  const NavigationPose nav = ReadNavigation(in.navigation);
  const auto corners = ReadFaceCorners(in.corners);
  const cv::Mat image = io::ReadPhoto(in.image, io::PhotoChannels::kBgr);  // as calibrate saw it
  CheckImageSize(camera, image.cols, image.rows, in.image, in.intrinsics);
  const geometry::Rigid3d roadway_from_lidar = RoadwayFromNav(nav) * nav_from_lidar;
  const geometry::Rigid3d roadway_from_camera = roadway_from_lidar * camera_from_lidar.Inverse();
  const RoadwaySplit split = SplitRoadway(camera, roadway_from_camera, corners);

  io::PointCloud cloud = io::ReadPointCloud(in.cloud);
  if (cloud.empty()) throw Error(in.cloud.string() + ": the LiDAR file has no points");
  progress.Start("split cloud", 1);
  const auto n = static_cast<std::int64_t>(cloud.size());
  std::vector<std::uint8_t> region(cloud.size(), 0);
  std::vector<std::uint8_t> in_view(cloud.size(), 0);
  core::ParallelFor(0, (n + 4095) / 4096, [&](std::int64_t c) {
    for (std::int64_t i = c * 4096; i < std::min(n, (c + 1) * 4096); ++i) {
      const auto k = static_cast<std::size_t>(i);
      const Eigen::Vector3d x = camera_from_lidar * (cloud.origin + cloud.positions[k]);
      if (!(x.z() > 1e-6)) continue;
      const Eigen::Vector2d pixel = camera.ImgFromCam(x.hnormalized());
      if (pixel.x() >= 0 && pixel.y() >= 0 && pixel.x() < camera.width && pixel.y() < camera.height) in_view[k] = 1;
      region[k] = static_cast<std::uint8_t>(split.RegionOf(x.hnormalized()));
    }
  });
  progress.Finish();
  std::size_t in_view_count = 0;
  for (auto v : in_view) in_view_count += v;
  if (in_view_count == 0) {
    throw Error(in.cloud.string() + ": no LiDAR point lies in the camera's view (check " +
                in.extrinsics.string() + ")");
  }
  // The split cloud in the roadway frame.
  io::PointCloud out;
  out.coordinate_type = cloud.coordinate_type;
  std::vector<std::size_t> keep;
  for (std::size_t i = 0; i < cloud.size(); ++i) if (region[i] != kNoSurface) keep.push_back(i);
  out.positions.reserve(keep.size());
  std::vector<Eigen::Vector3d> kept_points;
  std::vector<std::uint8_t> kept_regions;
  for (const auto i : keep) {
    kept_points.push_back(roadway_from_lidar * (cloud.origin + cloud.positions[i]));
    kept_regions.push_back(region[i]);
  }
  out.positions = kept_points;
  if (cloud.has_colors()) for (const auto i : keep) out.colors.push_back(cloud.colors[i]);
  for (const auto& f : cloud.fields) {
    auto& g = out.AddField(f.name, f.type);
    g.values.clear();
    for (const auto i : keep) g.values.push_back(f.values[i]);
  }
  auto& surface = out.AddField("surface", io::ScalarType::kUInt8);
  auto& index = out.AddField("lidar_index", io::ScalarType::kUInt32);
  std::array<std::size_t, 6> counts{};
  for (std::size_t j = 0; j < keep.size(); ++j) {
    surface.values[j] = kept_regions[j];
    index.values[j] = static_cast<double>(keep[j]);
    ++counts[kept_regions[j]];
  }
  const RoadwayDimensions dims = MeasureRoadway(kept_points, kept_regions);

  // Region image and the split drawn on the photo.
  cv::Mat region_png(camera.height, camera.width, CV_8UC1, cv::Scalar(0));
  core::ParallelFor(0, camera.height, [&](std::int64_t y) {
    for (int x = 0; x < camera.width; ++x) {
      const auto nrm = camera.TryCamFromImg(Eigen::Vector2d(x + 0.5, static_cast<double>(y) + 0.5));
      if (nrm) region_png.at<std::uint8_t>(static_cast<int>(y), x) = static_cast<std::uint8_t>(split.RegionOf(*nrm));
    }
  });
  cv::Mat split_png = image.clone();
  cv::Mat tint = image.clone();
  for (int y = 0; y < camera.height; ++y) {
    for (int x = 0; x < camera.width; ++x) {
      const int r = region_png.at<std::uint8_t>(y, x);
      const cv::Scalar& c = kRegionColour[r];
      if (r != 0) tint.at<cv::Vec3b>(y, x) = cv::Vec3b(static_cast<uchar>(c[0]), static_cast<uchar>(c[1]), static_cast<uchar>(c[2]));
    }
  }
  cv::addWeighted(image, 0.65, tint, 0.35, 0.0, split_png);
  auto draw = [&](const Eigen::Vector2d& a, const Eigen::Vector2d& b, const cv::Scalar& colour) {
    std::vector<cv::Point> line;
    for (int s = 0; s <= 64; ++s) {
      const Eigen::Vector2d on_line = a + (b - a) * (s / 64.0);
      const Eigen::Vector2d px = camera.ImgFromCam(on_line) - Eigen::Vector2d(0.5, 0.5);
      line.emplace_back(static_cast<int>(std::lround(px.x())), static_cast<int>(std::lround(px.y())));
    }
    cv::polylines(split_png, line, false, colour, 2, cv::LINE_AA);
  };
  for (int i = 0; i < 4; ++i) {
    draw(split.inner_normalized[i], split.inner_normalized[(i + 1) % 4], {0, 255, 255});
    draw(split.outer_normalized[i], split.outer_normalized[(i + 1) % 4], {0, 0, 255});
    draw(split.inner_normalized[i], split.outer_normalized[i], {255, 255, 255});
  }

  nlohmann::json doc;
  doc["schema_version"] = 1;
  doc["image_size"] = {camera.width, camera.height};
  doc["roadway_from_camera"] = io::RigidJson(roadway_from_camera, "camera pose in the roadway (navigation x rig x calibration)");
  doc["roadway_from_lidar"] = io::RigidJson(roadway_from_lidar, "LiDAR pose in the roadway");
  doc["camera_from_lidar"] = io::RigidJson(camera_from_lidar, "extrinsic calibration used");
  const char* names[] = {"top_left", "top_right", "bottom_right", "bottom_left"};
  auto corner_json = [&](const std::array<Eigen::Vector3d, 4>& r, const std::array<Eigen::Vector2d, 4>& nrm,
                         const std::array<Eigen::Vector2d, 4>& px) {
    nlohmann::json list = nlohmann::json::array();
    for (int i = 0; i < 4; ++i) {
      list.push_back({{"name", names[i]},
                      {"roadway_m", {r[i].x(), r[i].y(), r[i].z()}},
                      {"normalized", {nrm[i].x(), nrm[i].y()}},
                      {"pixel", {px[i].x(), px[i].y()}}});
    }
    return list;
  };
  doc["pixel_convention"] = "COLMAP: the centre of the top-left pixel is (0.5, 0.5); normalized = X/Z, Y/Z";
  doc["inner_corners"] = corner_json(split.inner_roadway, split.inner_normalized, split.inner_pixel);
  doc["outer_corners"] = corner_json(split.outer_roadway, split.outer_normalized, split.outer_pixel);
  doc["outer_depth_m"] = split.outer_depth_m;
  doc["dimensions"] = {{"depth_d_m", dims.depth()}, {"width_w_m", dims.width()}, {"height_h_m", dims.height()}};
  doc["planes"] = {{"x_left_m", dims.x_left}, {"x_right_m", dims.x_right}, {"z_floor_m", dims.z_floor},
                   {"z_roof_m", dims.z_roof}, {"y_face_m", dims.y_face}, {"y_near_m", dims.y_near}};
  nlohmann::json count_json;
  for (int r = 0; r <= 5; ++r) count_json[SurfaceName(r)] = r == 0 ? cloud.size() - keep.size() : counts[r];
  doc["points"] = count_json;
  doc["points_in_view"] = in_view_count;

  core::AtomicDirectory dir(output_dir);
  io::WritePly(dir.path() / "segmented.ply", out);
  if (!cv::imwrite((dir.path() / "region.png").string(), region_png) ||
      !cv::imwrite((dir.path() / "split.png").string(), split_png)) {
    throw Error("cannot write the images into " + output_dir.string());
  }
  core::WriteFileAtomically(dir.path() / "segment.json", [&](std::ostream& o) { o << doc.dump(2) << '\n'; });
  dir.Commit();
  nlohmann::json results = doc;
  results.erase("schema_version");
  return results;
}

}  // namespace tk::fusion
