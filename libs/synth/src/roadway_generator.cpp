#include "tk/synth/roadway_generator.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <optional>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "tk/core/atomic_file.hpp"
#include "tk/core/error.hpp"
#include "tk/core/parallel.hpp"
#include "tk/core/random.hpp"
#include "tk/io/camera_yaml.hpp"
#include "tk/io/ply.hpp"
#include "tk/io/rigid_json.hpp"
#include "tk/synth/value_noise.hpp"

namespace tk::synth {
namespace {

constexpr double kPi = 3.14159265358979323846;
// Livox Avia prism rates (7294 and 4664 rpm) and the shots per generator stream.
constexpr double kPrism1_hz = 121.57;
constexpr double kPrism2_hz = 77.73;
constexpr std::int64_t kShotsPerStream = 8192;
constexpr std::uint64_t kTextureSeed = 0x7E57;

double Frac(double x) { return x - std::floor(x); }

double Noise(double x, double y, int octave) {
  return ValueNoise2(kTextureSeed, static_cast<std::uint64_t>(octave), x, y);
}

// Albedo (linear RGB) of a surface point.
Eigen::Vector3d Albedo(const RoadwayScene& scene, const RoadwayHit& hit) {
  const Eigen::Vector3d& p = hit.point;
  switch (hit.surface) {
    case 0: {  // roof: grey rock, bolt plates on a 1 m grid
      double g = 0.5 + 0.12 * Noise(p.x() / 0.9, p.y() / 0.9, 0) + 0.06 * Noise(p.x() / 0.12, p.y() / 0.12, 1);
      const double bx = std::abs(Frac(p.x() / 1.0 + 0.5) - 0.5);
      const double by = std::abs(Frac(p.y() / 1.0) - 0.5);
      if (bx < 0.08 && by < 0.08) g = bx < 0.02 && by < 0.02 ? 0.8 : 0.28;
      return {g, g, g * 1.04};
    }
    case 1: {  // floor: muddy, two ruts
      double g = 0.34 + 0.08 * Noise(p.x() / 0.5, p.y() / 0.5, 2) + 0.05 * Noise(p.x() / 0.07, p.y() / 0.07, 3);
      if (std::abs(std::abs(p.x()) - 1.2) < 0.2) g *= 0.7;
      return {g * 1.05, g * 0.95, g * 0.85};
    }
    case 2:
    case 3: {  // ribs: coal with shale bands, wire mesh
      const double z = p.z() - scene.floor_z();
      const double band = std::sin(z * 5.0 + 0.8 * Noise(p.y() / 2.0, z / 2.0, 4));
      double g = band > 0.6 ? 0.42 : 0.17;
      g += 0.05 * Noise(p.y() / 0.08, z / 0.08, 5);
      if (Frac(p.y() / 0.1) < 0.08 || Frac(z / 0.1) < 0.08) g = 0.62;
      return {g, g, g * 1.08};
    }
    case 4: {  // face: coal, cutting grooves of the roadheader head
      const double z = p.z() - scene.floor_z();
      double g = 0.14 + 0.06 * Noise(p.x() / 0.3, z / 0.3, 6) + 0.04 * Noise(p.x() / 0.05, z / 0.05, 7);
      const double groove = Frac(std::hypot(p.x() - 0.5, z - 1.0) / 0.22);
      if (groove < 0.08) g += 0.18;
      return {g, g, g * 1.1};
    }
    case 5: return {0.3, 0.3, 0.3};  // rear wall (never seen)
    default: {  // duct: yellow fabric, seams every 1 m, a spiral wire
      const auto& duct = scene.ducts()[static_cast<std::size_t>(hit.surface - 6)];
      const double angle = std::atan2(p.z() - duct.axis_xz.y(), p.x() - duct.axis_xz.x());
      Eigen::Vector3d c(0.85, 0.68, 0.14);
      c *= 0.9 + 0.1 * Noise(p.y() / 0.3, angle, 8);
      if (Frac(p.y() / 1.0) < 0.025) c *= 0.45;
      if (Frac(p.y() / 0.3 + angle / (2.0 * kPi)) < 0.05) c *= 0.7;
      return c;
    }
  }
}

// Lamp at the camera: ambient + Lambert with a gentle range falloff.
double Shading(const RoadwayHit& hit, const Eigen::Vector3d& dir) {
  const double cosine = std::abs(hit.normal.dot(dir));
  return 0.3 + 0.7 * cosine / (1.0 + (hit.t / 20.0) * (hit.t / 20.0));
}

std::uint8_t ToSrgb(double linear) {
  const double v = std::pow(std::clamp(linear, 0.0, 1.0), 1.0 / 2.2);
  return static_cast<std::uint8_t>(std::lround(255.0 * v));
}

using io::RigidJson;

nlohmann::json Vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

constexpr int kBoardSurface = 100;

// The first surface along the ray, the board (in the roadway frame) included when given.
std::optional<RoadwayHit> CastWithBoard(const RoadwayScene& scene,
                                        const geometry::Rigid3d* roadway_from_board,
                                        const RoadwayBoard* board, const Eigen::Vector3d& o,
                                        const Eigen::Vector3d& d) {
  auto hit = scene.Cast(o, d);
  if (board == nullptr) return hit;
  const Eigen::Vector3d n = roadway_from_board->rotation * Eigen::Vector3d::UnitZ();
  const double denom = n.dot(d);
  if (std::abs(denom) < 1e-12) return hit;
  const double t = n.dot(roadway_from_board->translation - o) / denom;
  if (!(t > 1e-9) || (hit && t >= hit->t)) return hit;
  const Eigen::Vector3d p = o + t * d;
  const Eigen::Vector3d in_board = roadway_from_board->Inverse() * p;
  if (std::abs(in_board.x()) > board->half_width() || std::abs(in_board.y()) > board->half_height()) {
    return hit;
  }
  RoadwayHit b;
  b.t = t;
  b.point = p;
  b.normal = denom < 0 ? n : Eigen::Vector3d(-n);
  b.region = RoadwayRegion::kNone;
  b.surface = kBoardSurface;
  return b;
}

// Black and white squares around the grid centre, white margin.
double BoardAlbedo(const RoadwayBoard& board, const Eigen::Vector3d& in_board) {
  const double gx = 0.5 * (board.cols + 1) * board.square_m;
  const double gy = 0.5 * (board.rows + 1) * board.square_m;
  if (std::abs(in_board.x()) > gx || std::abs(in_board.y()) > gy) return 0.9;
  const auto i = static_cast<long>(std::floor((in_board.x() + gx) / board.square_m));
  const auto j = static_cast<long>(std::floor((in_board.y() + gy) / board.square_m));
  return ((i + j) % 2 == 0) ? 0.04 : 0.9;
}

// `board_ss` samples per pixel axis inside the board's bounding box in the image (3 px margin),
// `ss` elsewhere.
cv::Mat RenderImage(const RoadwayScene& scene, const RoadwayBoard* board, int ss,
                    core::Progress* progress, int board_ss = 0) {
  const geometry::Camera& camera = scene.camera();
  Eigen::AlignedBox2d board_box;
  if (board && board_ss > 0) {
    for (const double sx : {-1.0, 1.0}) {
      for (const double sy : {-1.0, 1.0}) {
        const Eigen::Vector3d c = board->camera_from_board *
                                  Eigen::Vector3d(sx * board->half_width(), sy * board->half_height(), 0.0);
        if (c.z() > 0) board_box.extend(camera.ImgFromCam(c.hnormalized()));
      }
    }
    board_box.min() -= Eigen::Vector2d::Constant(3.0);
    board_box.max() += Eigen::Vector2d::Constant(3.0);
  }
  const geometry::Rigid3d roadway_from_camera = scene.roadway_from_camera();
  geometry::Rigid3d roadway_from_board;
  if (board) roadway_from_board = roadway_from_camera * board->camera_from_board;
  const geometry::Rigid3d board_from_roadway = roadway_from_board.Inverse();
  cv::Mat image(camera.height, camera.width, CV_8UC3);
  core::ParallelFor(0, camera.height, [&](std::int64_t y) {
    for (int x = 0; x < camera.width; ++x) {
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      const int n = !board_box.isEmpty() && board_box.contains(Eigen::Vector2d(x + 0.5, static_cast<double>(y) + 0.5))
                        ? board_ss
                        : ss;
      for (int j = 0; j < n; ++j) {
        for (int i = 0; i < n; ++i) {
          const Eigen::Vector2d pixel(x + (i + 0.5) / n, static_cast<double>(y) + (j + 0.5) / n);
          const auto normalized = camera.TryCamFromImg(pixel);
          if (!normalized) continue;
          const Eigen::Vector3d ray =
              roadway_from_camera.rotation * normalized->homogeneous().normalized();
          const auto hit = CastWithBoard(scene, board ? &roadway_from_board : nullptr, board,
                                         roadway_from_camera.translation, ray);
          if (!hit) continue;
          if (hit->surface == kBoardSurface) {
            sum += Eigen::Vector3d::Constant(BoardAlbedo(*board, board_from_roadway * hit->point)) *
                   Shading(*hit, ray);
          } else {
            sum += Albedo(scene, *hit) * Shading(*hit, ray);
          }
        }
      }
      sum /= n * n;
      image.at<cv::Vec3b>(static_cast<int>(y), x) =
          cv::Vec3b(ToSrgb(sum.z()), ToSrgb(sum.y()), ToSrgb(sum.x()));
    }
    if (progress) progress->Advance();
  });
  return image;
}

}  // namespace

RoadwayBoard RoadwayBoardView(const RoadwayOptions& options, int view) {
  struct Pose {
    double x, y, z, yaw_deg, pitch_deg;
  };
  static const Pose kPoses[8] = {
      {-0.5, 0.10, 3.6, 25.0, 10.0},  {0.5, -0.10, 4.0, -25.0, -12.0},
      {0.0, 0.30, 4.5, 8.0, 22.0},    {0.2, -0.30, 3.8, -10.0, -20.0},
      {-0.3, -0.20, 4.2, 18.0, -15.0}, {0.4, 0.25, 3.4, -15.0, 16.0},
      {-0.1, 0.0, 4.6, 22.0, 20.0},   {0.1, 0.05, 3.9, -20.0, 8.0}};
  const Pose& p = kPoses[static_cast<std::size_t>(view) % 8];
  RoadwayBoard board;
  board.cols = options.board_cols;
  board.rows = options.board_rows;
  board.square_m = options.board_square_m;
  board.margin_m = options.board_margin_m;
  const Eigen::Matrix3d r =
      (Eigen::AngleAxisd(p.yaw_deg * kPi / 180.0, Eigen::Vector3d::UnitY()) *
       Eigen::AngleAxisd(p.pitch_deg * kPi / 180.0, Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  board.camera_from_board = geometry::Rigid3d(Eigen::Quaterniond(r), Eigen::Vector3d(p.x, p.y, p.z));
  return board;
}

bool RoadwayOutputOptions::Check(std::string* why) const {
  if (image_format != "png" && image_format != "jpg") {
    if (why) *why = "image format must be png or jpg";
    return false;
  }
  if (supersample < 1 || supersample > 8) {
    if (why) *why = "supersample must be in [1, 8]";
    return false;
  }
  return true;
}

io::PointCloud ScanRoadwayLidar(const RoadwayScene& scene, std::uint64_t seed,
                                const RoadwayBoard* board, std::int64_t shots) {
  const RoadwayOptions& o = scene.options();
  const geometry::Rigid3d roadway_from_lidar = scene.roadway_from_lidar();
  const geometry::Rigid3d lidar_from_roadway = roadway_from_lidar.Inverse();
  geometry::Rigid3d roadway_from_board;
  if (board) roadway_from_board = scene.roadway_from_camera() * board->camera_from_board;
  const std::int64_t n = shots > 0 ? shots : static_cast<std::int64_t>(o.lidar_points);
  io::PointCloud cloud;
  cloud.positions.resize(static_cast<std::size_t>(n));
  auto& region = cloud.AddField("region", io::ScalarType::kUInt8);
  auto& intensity = cloud.AddField("intensity", io::ScalarType::kUInt8);
  auto& time = cloud.AddField("time", io::ScalarType::kFloat64);
  region.values.resize(static_cast<std::size_t>(n));
  intensity.values.resize(static_cast<std::size_t>(n));
  time.values.resize(static_cast<std::size_t>(n));
  const double half_h = 0.5 * o.fov_h_deg * kPi / 180.0;
  const double half_v = 0.5 * o.fov_v_deg * kPi / 180.0;
  const double sigma_angle = o.angular_noise_deg * kPi / 180.0;
  const std::int64_t streams = (n + kShotsPerStream - 1) / kShotsPerStream;
  core::ParallelFor(0, streams, [&](std::int64_t stream) {
    core::Rng rng = core::Rng::ForStream(seed, static_cast<std::uint64_t>(stream));
    const std::int64_t end = std::min(n, (stream + 1) * kShotsPerStream);
    for (std::int64_t i = stream * kShotsPerStream; i < end; ++i) {
      const double t = static_cast<double>(i) / o.lidar_rate_hz;
      const double a1 = 2.0 * kPi * kPrism1_hz * t;
      const double a2 = -2.0 * kPi * kPrism2_hz * t;
      const double px = 0.5 * (std::cos(a1) + std::cos(a2));
      const double py = 0.5 * (std::sin(a1) + std::sin(a2));
      const double azimuth = px * half_h + rng.Normal(0.0, sigma_angle);
      const double elevation = py * half_v + rng.Normal(0.0, sigma_angle);
      const Eigen::Vector3d dir_lidar(std::cos(elevation) * std::cos(azimuth),
                                      std::cos(elevation) * std::sin(azimuth),
                                      std::sin(elevation));
      const Eigen::Vector3d dir = roadway_from_lidar.rotation * dir_lidar;
      const auto hit = CastWithBoard(scene, board ? &roadway_from_board : nullptr, board,
                                     roadway_from_lidar.translation, dir);
      const double range_noise = rng.Normal(0.0, o.range_noise_m);
      const auto k = static_cast<std::size_t>(i);
      if (!hit) throw Error("synth roadway: a LiDAR ray left the closed roadway (internal error)");
      const Eigen::Vector3d p = roadway_from_lidar.translation + (hit->t + range_noise) * dir;
      cloud.positions[k] = lidar_from_roadway * p;
      region.values[k] = static_cast<double>(hit->region);
      const double reflectivity = hit->surface == kBoardSurface             ? 1.0
                                  : hit->region == RoadwayRegion::kFeature ? 0.8
                                                                            : 0.35;
      intensity.values[k] = std::round(
          std::clamp(255.0 * reflectivity * (0.3 + 0.7 * std::abs(hit->normal.dot(dir))) +
                         3.0 * rng.Normal(),
                     0.0, 255.0));
      time.values[k] = t;
    }
  });
  return cloud;
}

std::vector<std::uint8_t> RenderRoadwayRegions(const RoadwayScene& scene) {
  const geometry::Camera& camera = scene.camera();
  const geometry::Rigid3d roadway_from_camera = scene.roadway_from_camera();
  std::vector<std::uint8_t> ids(static_cast<std::size_t>(camera.width) * camera.height, 0);
  core::ParallelFor(0, camera.height, [&](std::int64_t y) {
    for (int x = 0; x < camera.width; ++x) {
      const auto normalized =
          camera.TryCamFromImg(Eigen::Vector2d(x + 0.5, static_cast<double>(y) + 0.5));
      if (!normalized) continue;
      const Eigen::Vector3d dir = roadway_from_camera.rotation * normalized->homogeneous().normalized();
      const auto hit = scene.Cast(roadway_from_camera.translation, dir);
      if (hit) ids[static_cast<std::size_t>(y) * camera.width + x] = static_cast<std::uint8_t>(hit->region);
    }
  });
  return ids;
}

RoadwaySummary RunSynthRoadway(const RoadwayOptions& options, const RoadwayOutputOptions& output,
                               std::uint64_t seed, const std::filesystem::path& output_dir,
                               core::Progress& progress) {
  std::string why;
  if (!output.Check(&why)) throw UsageError(why);
  const RoadwayScene scene(options);
  const double depth = scene.OuterDepth();
  core::AtomicDirectory dir(output_dir);
  RoadwaySummary summary;
  summary.depth_m = depth;

  // LiDAR.
  progress.Start("roadway lidar", 1);
  io::PointCloud cloud = ScanRoadwayLidar(scene, seed);
  progress.Finish();
  summary.points = cloud.size();
  for (const double r : cloud.FindField("region")->values) {
    ++summary.region_points[static_cast<std::size_t>(r)];
  }
  io::WritePly(dir.path() / "lidar.ply", cloud);
  io::PointCloud in_roadway = cloud;
  const geometry::Rigid3d roadway_from_lidar = scene.roadway_from_lidar();
  for (auto& p : in_roadway.positions) p = roadway_from_lidar * p;
  io::WritePly(dir.path() / "lidar_in_roadway.ply", in_roadway);

  // Camera image and region ids.
  const geometry::Camera& camera = scene.camera();
  const geometry::Rigid3d roadway_from_camera = scene.roadway_from_camera();
  progress.Start("roadway image rows", static_cast<std::uint64_t>(camera.height));
  const cv::Mat image = RenderImage(scene, nullptr, output.supersample, &progress);
  progress.Finish();
  const std::vector<std::uint8_t> ids = RenderRoadwayRegions(scene);
  const cv::Mat regions(camera.height, camera.width, CV_8UC1, const_cast<std::uint8_t*>(ids.data()));
  const std::string image_name = "image." + output.image_format;
  std::vector<int> params;
  if (output.image_format == "jpg") params = {cv::IMWRITE_JPEG_QUALITY, 92};
  if (!cv::imwrite((dir.path() / image_name).string(), image, params)) {
    throw Error("cannot write " + (output_dir / image_name).string());
  }
  if (!cv::imwrite((dir.path() / "region.png").string(), regions)) {
    throw Error("cannot write " + (output_dir / "region.png").string());
  }

  // Truth.
  io::WriteCameraYaml(dir.path() / "camera.yml", io::IntrinsicsFromCamera(camera));
  const geometry::Rigid3d lidar_from_camera = scene.camera_from_lidar().Inverse();
  const geometry::Rigid3d nav_from_camera = scene.nav_from_lidar() * lidar_from_camera;
  nlohmann::json extrinsics;
  extrinsics["convention"] =
      "b_from_a maps a point in frame a to frame b: p_b = R p_a + t (tk/geometry/rigid3.hpp); "
      "frames: roadway Or (X right, Y to the face, Z up), nav Ot (roadheader pose unit), lidar "
      "(X forward, Y left, Z up), camera (x right, y down, z forward)";
  extrinsics["camera_from_lidar"] =
      RigidJson(scene.camera_from_lidar(), "projects LiDAR points into the camera frame");
  extrinsics["lidar_from_camera"] =
      RigidJson(lidar_from_camera, "[roadway-twin] eq. 4: X_L = R X_C + T");
  extrinsics["nav_from_lidar"] = RigidJson(scene.nav_from_lidar(), "LiDAR mount on the roadheader");
  extrinsics["nav_from_camera"] =
      RigidJson(nav_from_camera, "[roadway-twin] eq. 1-2: camera to pose measurement unit (Oc -> Ot)");
  extrinsics["roadway_from_nav"] =
      RigidJson(scene.roadway_from_nav(), "navigation pose (Ot -> Or), from navigation.json");
  extrinsics["roadway_from_lidar"] = RigidJson(roadway_from_lidar, "LiDAR pose in the roadway");
  extrinsics["roadway_from_camera"] = RigidJson(roadway_from_camera, "camera pose in the roadway");
  core::WriteFileAtomically(dir.path() / "extrinsics.json",
                            [&](std::ostream& out) { out << extrinsics.dump(2) << '\n'; });

  // The reported pose: truth plus the navigation system's noise, from its own stream.
  core::Rng nav_rng = core::Rng::ForStream(seed, 0x4E415649ULL);
  const Eigen::Vector3d nav_position =
      scene.roadway_from_nav().translation +
      options.nav_position_noise_m *
          Eigen::Vector3d(nav_rng.Normal(), nav_rng.Normal(), nav_rng.Normal());
  nlohmann::json navigation;
  navigation["position_m"] = Vec(nav_position);
  navigation["yaw_deg"] = options.yaw_deg + options.nav_yaw_noise_deg * nav_rng.Normal();
  navigation["pitch_deg"] = options.pitch_deg + options.nav_tilt_noise_deg * nav_rng.Normal();
  navigation["roll_deg"] = options.roll_deg + options.nav_tilt_noise_deg * nav_rng.Normal();
  navigation["convention"] =
      "roadway_from_nav = [Rz(yaw) Rx(pitch) Ry(roll) | position]; yaw about Z (positive turns "
      "towards -X), pitch about X (nose up), roll about Y";
  navigation["noise_sigma"] = {{"yaw_deg", options.nav_yaw_noise_deg},
                               {"pitch_roll_deg", options.nav_tilt_noise_deg},
                               {"position_m", options.nav_position_noise_m}};
  nlohmann::json rig;
  rig["nav_from_lidar"] = RigidJson(scene.nav_from_lidar(), "LiDAR mount on the roadheader");
  core::WriteFileAtomically(dir.path() / "rig.json",
                            [&](std::ostream& out) { out << rig.dump(2) << '\n'; });

  // Calibration views: the board in front of the rig, seen by the camera and the LiDAR.
  if (options.board_views > 0) {
    std::filesystem::create_directories(dir.path() / "calib");
    nlohmann::json boards;
    boards["inner_corners"] = {options.board_cols, options.board_rows};
    boards["square_m"] = options.board_square_m;
    boards["margin_m"] = options.board_margin_m;
    boards["lidar_scan_s"] = options.board_scan_s;
    boards["frame"] =
        "board: origin at the centre of the inner-corner grid, x along columns, y along rows, z "
        "the normal away from the camera";
    boards["views"] = nlohmann::json::array();
    progress.Start("roadway calibration views", static_cast<std::uint64_t>(options.board_views));
    for (int v = 0; v < options.board_views; ++v) {
      const RoadwayBoard board = RoadwayBoardView(options, v);
      char name[32];
      std::snprintf(name, sizeof name, "view_%02d", v);
      // At least 4 x 4 samples per pixel on the board: with 2 x 2 the aliasing at 10 px squares
      // moves the detected corners outwards by ~0.03 px on average, a 0.1 % scale (4 mm at 4 m)
      // in PnP. The rest of the view at 2 x 2.
      const int ss = std::max(2, output.supersample);
      const cv::Mat view = RenderImage(scene, &board, ss, nullptr, std::max(4, ss));
      const std::string png = std::string("calib/") + name + ".png";
      if (!cv::imwrite((dir.path() / png).string(), view)) {
        throw Error("cannot write " + (output_dir / png).string());
      }
      io::WritePly(dir.path() / "calib" / (std::string(name) + ".ply"),
                   ScanRoadwayLidar(scene, seed + 1000003ULL * static_cast<std::uint64_t>(v + 1), &board,
                                    static_cast<std::int64_t>(std::lround(options.board_scan_s * options.lidar_rate_hz))));
      nlohmann::json entry;
      entry["image"] = png;
      entry["lidar"] = std::string("calib/") + name + ".ply";
      entry["camera_from_board"] = RigidJson(board.camera_from_board, "board pose (truth)");
      boards["views"].push_back(entry);
      progress.Advance();
    }
    progress.Finish();
    core::WriteFileAtomically(dir.path() / "calib" / "board.json",
                              [&](std::ostream& out) { out << boards.dump(2) << '\n'; });
  }
  core::WriteFileAtomically(dir.path() / "navigation.json",
                            [&](std::ostream& out) { out << navigation.dump(2) << '\n'; });

  const geometry::Rigid3d camera_from_roadway = roadway_from_camera.Inverse();
  auto corner_list = [&](const std::vector<Eigen::Vector3d>& corners) {
    nlohmann::json list = nlohmann::json::array();
    const char* names[] = {"top_left", "top_right", "bottom_right", "bottom_left"};
    for (std::size_t i = 0; i < corners.size(); ++i) {
      const Eigen::Vector3d in_camera = camera_from_roadway * corners[i];
      const auto pixel = geometry::ProjectPoint(camera, camera_from_roadway, corners[i]);
      nlohmann::json c;
      c["name"] = names[i];
      c["roadway_m"] = Vec(corners[i]);
      c["camera_m"] = Vec(in_camera);
      c["pixel"] = pixel ? nlohmann::json{pixel->x(), pixel->y()} : nlohmann::json(nullptr);
      list.push_back(c);
    }
    return list;
  };
  nlohmann::json corners;
  corners["pixel_convention"] = "COLMAP: the centre of the top-left pixel is (0.5, 0.5)";
  corners["inner"] = corner_list(scene.InnerCorners());
  corners["outer"] = corner_list(scene.CornersAt(options.face_y_m - depth));
  corners["depth_d_m"] = depth;
  corners["width_w_m"] = options.width_m;
  corners["height_h_m"] = options.height_m;
  core::WriteFileAtomically(dir.path() / "corners.json",
                            [&](std::ostream& out) { out << corners.dump(2) << '\n'; });

  nlohmann::json doc;
  doc["scene"] = "roadway";
  doc["schema_version"] = 1;
  doc["seed"] = seed;
  doc["dimensions"] = {{"depth_d_m", depth}, {"width_w_m", options.width_m},
                       {"height_h_m", options.height_m}};
  doc["roadway"] = {{"roof_z_m", scene.roof_z()}, {"floor_z_m", scene.floor_z()},
                    {"face_y_m", options.face_y_m}, {"rear_y_m", options.rear_y_m},
                    {"x_m", {-scene.half_width(), scene.half_width()}}};
  nlohmann::json ducts = nlohmann::json::array();
  for (const auto& duct : scene.ducts()) {
    ducts.push_back({{"axis_xz_m", {duct.axis_xz.x(), duct.axis_xz.y()}},
                     {"radius_m", duct.radius},
                     {"y_m", {duct.y0, duct.y1}}});
  }
  doc["ducts"] = ducts;
  nlohmann::json region_ids = nlohmann::json::object();
  nlohmann::json counts = nlohmann::json::object();
  for (int r = 0; r < 7; ++r) {
    region_ids[std::to_string(r)] = RoadwayRegionName(static_cast<RoadwayRegion>(r));
    counts[RoadwayRegionName(static_cast<RoadwayRegion>(r))] = summary.region_points[r];
  }
  doc["regions"] = region_ids;
  doc["counts"] = counts;
  doc["points"] = summary.points;
  doc["lidar"] = {{"model", "Livox Avia-like rosette (two counter-rotating prisms)"},
                  {"fov_deg", {options.fov_h_deg, options.fov_v_deg}},
                  {"rate_hz", options.lidar_rate_hz},
                  {"prism_hz", {kPrism1_hz, -kPrism2_hz}},
                  {"range_noise_m", options.range_noise_m},
                  {"angular_noise_deg", options.angular_noise_deg}};
  doc["files"] = {{"lidar", "lidar.ply"}, {"lidar_in_roadway", "lidar_in_roadway.ply"},
                  {"image", image_name}, {"regions", "region.png"}, {"intrinsics", "camera.yml"},
                  {"extrinsics", "extrinsics.json"}, {"navigation", "navigation.json"},
                  {"corners", "corners.json"}, {"rig", "rig.json"}};
  core::WriteFileAtomically(dir.path() / "scene.json",
                            [&](std::ostream& out) { out << doc.dump(2) << '\n'; });
  dir.Commit();
  return summary;
}

}  // namespace tk::synth
