#include "synthetic_scene.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <numeric>

#include "tk/core/random.hpp"
#include "tk/io/colmap_database.hpp"

namespace tk::testing {

SyntheticScene WriteSyntheticScene(const SyntheticSceneOptions& o,
                                   const std::filesystem::path& database,
                                   const std::filesystem::path& detections_csv,
                                   const std::filesystem::path& control_points_csv) {
  core::Rng rng(o.seed);
  core::Rng second_rng(o.seed + 1);
  SyntheticScene scene;
  scene.camera = geometry::Camera::Create(o.model, o.focal_px, o.width, o.height);
  if (o.model == geometry::CameraModel::kSimpleRadial || o.model == geometry::CameraModel::kRadial ||
      o.model == geometry::CameraModel::kOpenCV) {
    scene.camera.params[o.model == geometry::CameraModel::kOpenCV ? 4 : 3] = o.k1;
  }
  if (o.model == geometry::CameraModel::kRadial || o.model == geometry::CameraModel::kOpenCV) {
    scene.camera.params[o.model == geometry::CameraModel::kOpenCV ? 5 : 4] = o.k2;
  }
  const double face_y = o.face_distance_m;
  const auto relief = [&](double x, double z) {
    return 0.35 * std::sin(1.3 * x) * std::cos(0.9 * z) + 0.2 * std::sin(3.1 * x + 2.0 * z);
  };
  for (int i = 0; i < o.num_points; ++i) {
    const double x = rng.Uniform(-6.5, 6.5), z = rng.Uniform(-1.0, 7.0);
    scene.points.emplace_back(x, face_y + relief(x, z) + rng.Uniform(-0.1, 0.1), z);
  }
  const char* marker_ids[] = {"1", "2", "3", "4", "5", "6"};
  const double marker_xz[6][2] = {{-2.5, 0.8}, {2.5, 0.8}, {-2.0, 3.5}, {2.0, 3.5}, {0.0, 2.0}, {0.5, 5.0}};
  for (int m = 0; m < 6; ++m) {
    const double x = marker_xz[m][0], z = marker_xz[m][1];
    scene.markers[marker_ids[m]] = Eigen::Vector3d(x, face_y + relief(x, z), z);
  }
  // Looking along +y: camera x = world x, camera y = world -z, camera z = world y.
  Eigen::Matrix3d base;
  base << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  for (int s = 0; s < o.stations; ++s) {
    for (int j = 0; j < o.images_per_station; ++j) {
      const double x = (j - 0.5 * (o.images_per_station - 1)) * o.across_spacing_m;
      const Eigen::Vector3d center(x + rng.Uniform(-0.05, 0.05), -s * o.station_spacing_m,
                                   1.6 + rng.Uniform(-0.1, 0.1) + 0.3 * (s % 2));
      // Yaw towards the face centre, a little pitch up and random jitter.
      const double yaw = -std::atan2(x, face_y + s * o.station_spacing_m) + rng.Uniform(-0.03, 0.03);
      const double pitch = 0.12 + rng.Uniform(-0.03, 0.03);
      const Eigen::Matrix3d R =
          (Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitX()) *
           Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()))
              .toRotationMatrix() * base;
      scene.cams_from_world.emplace_back(Eigen::Quaterniond(R), -R * center);
      char name[32];
      std::snprintf(name, sizeof name, "s%02d_img%02d.png", s, j);
      scene.names.push_back(name);
    }
  }
  Eigen::AlignedBox3d box;
  for (const auto& p : scene.points) box.extend(p);
  for (const auto& c : scene.cams_from_world) box.extend(geometry::CameraCenterInWorld(c));
  scene.extent_m = box.diagonal().norm();

  io::ColmapDatabase db(database, io::ColmapDatabaseMode::kCreate);
  db.BeginTransaction();
  const std::uint32_t camera_id =
      o.database_simple_radial
          ? db.AddCamera(geometry::Camera::Create(geometry::CameraModel::kSimpleRadial, o.focal_px, o.width, o.height), true)
          : db.AddCamera(scene.camera, true);
  const std::size_t n = scene.names.size();
  // keypoint_of[i][p]: index of point p's keypoint in image i, or -1.
  std::vector<std::vector<int>> keypoint_of(n, std::vector<int>(scene.points.size(), -1));
  std::vector<std::vector<int>> second_of(n, std::vector<int>(scene.points.size(), -1));
  std::vector<std::uint32_t> ids(n);
  std::vector<std::size_t> num_keypoints(n);
  for (std::size_t i = 0; i < n; ++i) {
    io::ColmapDatabaseImage image;
    image.name = scene.names[i];
    image.camera_id = camera_id;
    ids[i] = db.AddImage(image);
    std::vector<std::pair<Eigen::Vector2d, int>> items;  // pixel, point (-1 clutter)
    for (std::size_t p = 0; p < scene.points.size(); ++p) {
      const auto px = geometry::ProjectPoint(scene.camera, scene.cams_from_world[i], scene.points[p]);
      if (!px) continue;
      const Eigen::Vector2d noisy = *px + Eigen::Vector2d(rng.Normal(0, o.noise_px), rng.Normal(0, o.noise_px));
      if (noisy.x() < 1 || noisy.y() < 1 || noisy.x() > o.width - 1 || noisy.y() > o.height - 1) continue;
      items.emplace_back(noisy, static_cast<int>(p));
    }
    for (int c = 0; c < o.clutter_keypoints; ++c) {
      items.emplace_back(Eigen::Vector2d(rng.Uniform(1, o.width - 1), rng.Uniform(1, o.height - 1)), -1);
    }
    for (std::size_t a = items.size(); a > 1; --a) std::swap(items[a - 1], items[rng.Index(a)]);
    std::vector<io::ColmapKeypoint> keypoints;
    for (std::size_t k = 0; k < items.size(); ++k) {
      keypoints.push_back(io::ColmapKeypoint::FromScaleOrientation(
          static_cast<float>(items[k].first.x()), static_cast<float>(items[k].first.y()), 2.0f, 0.0f));
      if (items[k].second >= 0) keypoint_of[i][static_cast<std::size_t>(items[k].second)] = static_cast<int>(k);
    }
    num_keypoints[i] = keypoints.size();
    std::vector<int>& point_of = scene.point_of_keypoint.emplace_back(keypoints.size(), -1);
    for (std::size_t k = 0; k < items.size(); ++k) point_of[k] = items[k].second;
    for (std::size_t p = 0; p < scene.points.size() && o.second_detection_ratio > 0; ++p) {
      const int k = keypoint_of[i][p];
      if (k < 0 || second_rng.Uniform(0, 1) >= o.second_detection_ratio) continue;
      const double angle = second_rng.Uniform(0, 2 * M_PI);
      const auto& first = keypoints[static_cast<std::size_t>(k)];
      second_of[i][p] = static_cast<int>(keypoints.size());
      scene.point_of_keypoint.back().push_back(static_cast<int>(p));
      keypoints.push_back(io::ColmapKeypoint::FromScaleOrientation(
          first.x + static_cast<float>(o.second_detection_px * std::cos(angle)),
          first.y + static_cast<float>(o.second_detection_px * std::sin(angle)), 2.0f, 0.0f));
    }
    db.WriteKeypoints(ids[i], keypoints);
  }
  for (std::size_t a = 0; a < n; ++a) {
    for (std::size_t b = a + 1; b < n; ++b) {
      std::vector<io::ColmapMatch> matches;
      const auto either = [&](std::size_t i, std::size_t p) {
        const int second = second_of[i][p];
        return second >= 0 && second_rng.Uniform(0, 1) < 0.5 ? second : keypoint_of[i][p];
      };
      for (std::size_t p = 0; p < scene.points.size(); ++p) {
        if (keypoint_of[a][p] >= 0 && keypoint_of[b][p] >= 0) {
          matches.push_back({static_cast<std::uint32_t>(either(a, p)),
                             static_cast<std::uint32_t>(either(b, p))});
        }
      }
      if (matches.size() < 15) continue;
      const std::size_t wrong = static_cast<std::size_t>(o.wrong_match_ratio * static_cast<double>(matches.size()));
      for (std::size_t w = 0; w < wrong; ++w) {
        matches.push_back({static_cast<std::uint32_t>(rng.Index(num_keypoints[a])),
                           static_cast<std::uint32_t>(rng.Index(num_keypoints[b]))});
      }
      db.WriteMatches(ids[a], ids[b], matches);
      io::ColmapTwoViewGeometry g;
      g.config = io::ColmapTwoViewConfig::kCalibrated;
      g.inlier_matches = matches;
      g.cam2_from_cam1 = scene.cams_from_world[b] * scene.cams_from_world[a].Inverse();
      db.WriteTwoViewGeometry(ids[a], ids[b], g);
    }
  }
  db.Commit();
  if (!detections_csv.empty()) {
    std::ofstream out(detections_csv);
    out << "image,id,x,y\n";
    out.precision(10);
    for (std::size_t i = 0; i < n; ++i) {
      for (const auto& [id, X] : scene.markers) {
        const auto px = geometry::ProjectPoint(scene.camera, scene.cams_from_world[i], X);
        if (!px || px->x() < 0 || px->y() < 0 || px->x() > o.width || px->y() > o.height) continue;
        out << scene.names[i] << ',' << id << ',' << px->x() + rng.Normal(0, o.marker_noise_px) << ','
            << px->y() + rng.Normal(0, o.marker_noise_px) << '\n';
      }
    }
  }
  if (!control_points_csv.empty()) {
    std::ofstream out(control_points_csv);
    out << "id,x,y,z\n";
    out.precision(12);
    for (const auto& [id, X] : scene.markers) out << id << ',' << X.x() << ',' << X.y() << ',' << X.z() << '\n';
  }
  return scene;
}

}  // namespace tk::testing
