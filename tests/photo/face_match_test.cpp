// `match` on `synth face` photographs (seeds/001 §2.2.2 capture): verified inliers checked
// against the truth cameras and mesh written by synth face. A keypoint's 3D point is found by
// casting its pixel ray onto the mesh; it is projected into the other view and compared with the
// matched keypoint.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>

#include "tk/io/colmap_database.hpp"
#include "tk/io/colmap_model.hpp"
#include "tk/io/ply.hpp"
#include "tk/testing/run_tool.hpp"
#include "tk/testing/temp_dir.hpp"

namespace {

using tk::testing::RunTool;
using tk::testing::TempDir;

constexpr double kTrueCorrespondencePx = 2.0;  // the bar
constexpr double kMinTrueShare = 0.95;
constexpr int kMinAdjacentInliers = 100;
constexpr int kCellPx = 8;

// Ray casting onto the mesh, accelerated by bucketing the faces by their projection into one view.
class MeshCaster {
 public:
  MeshCaster(const tk::io::TriangleMesh& mesh, const tk::geometry::Camera& camera,
             const tk::geometry::Rigid3d& cam_from_world)
      : mesh_(mesh), camera_(camera), cam_from_world_(cam_from_world) {
    cols_ = camera.width / kCellPx + 1;
    rows_ = camera.height / kCellPx + 1;
    cells_.resize(static_cast<std::size_t>(cols_ * rows_));
    std::vector<std::optional<Eigen::Vector2d>> px(mesh.vertices.size());
    for (std::size_t v = 0; v < px.size(); ++v) {
      px[v] = tk::geometry::ProjectPoint(camera, cam_from_world, World(static_cast<int>(v)));
    }
    for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
      const auto& tri = mesh.faces[f];
      double x0 = 1e9, y0 = 1e9, x1 = -1e9, y1 = -1e9;
      bool ok = true;
      for (int k = 0; k < 3; ++k) {
        const auto& p = px[static_cast<std::size_t>(tri[k])];
        if (!p) {
          ok = false;
          break;
        }
        x0 = std::min(x0, p->x());
        x1 = std::max(x1, p->x());
        y0 = std::min(y0, p->y());
        y1 = std::max(y1, p->y());
      }
      if (!ok || x1 < 0 || y1 < 0 || x0 > camera.width || y0 > camera.height) continue;
      for (int cy = std::max(0, int(y0) / kCellPx); cy <= std::min(rows_ - 1, int(y1) / kCellPx); ++cy) {
        for (int cx = std::max(0, int(x0) / kCellPx); cx <= std::min(cols_ - 1, int(x1) / kCellPx); ++cx) {
          cells_[static_cast<std::size_t>(cy * cols_ + cx)].push_back(static_cast<int>(f));
        }
      }
    }
  }

  // The first mesh point on the ray of a pixel (COLMAP convention), world frame.
  std::optional<Eigen::Vector3d> Cast(const Eigen::Vector2d& pixel) const {
    const int cx = static_cast<int>(pixel.x()) / kCellPx, cy = static_cast<int>(pixel.y()) / kCellPx;
    if (cx < 0 || cy < 0 || cx >= cols_ || cy >= rows_) return std::nullopt;
    const auto world_from_cam = cam_from_world_.Inverse();
    const Eigen::Vector3d o = world_from_cam.translation;
    const Eigen::Vector2d n = camera_.CamFromImg(pixel);
    const Eigen::Vector3d d = world_from_cam.rotation * Eigen::Vector3d(n.x(), n.y(), 1.0);
    double best = 1e300;
    for (int f : cells_[static_cast<std::size_t>(cy * cols_ + cx)]) {
      const auto& tri = mesh_.faces[static_cast<std::size_t>(f)];
      const Eigen::Vector3d a = World(tri[0]), e1 = World(tri[1]) - a, e2 = World(tri[2]) - a;
      const Eigen::Vector3d p = d.cross(e2);
      const double det = e1.dot(p);
      if (std::abs(det) < 1e-15) continue;
      const Eigen::Vector3d s = o - a;
      const double u = s.dot(p) / det;
      if (u < 0 || u > 1) continue;
      const Eigen::Vector3d q = s.cross(e1);
      const double v = d.dot(q) / det;
      if (v < 0 || u + v > 1) continue;
      const double t = e2.dot(q) / det;
      if (t > 0 && t < best) best = t;
    }
    if (best == 1e300) return std::nullopt;
    return o + best * d;
  }

 private:
  Eigen::Vector3d World(int v) const {
    return mesh_.vertices.origin + mesh_.vertices.positions[static_cast<std::size_t>(v)];
  }
  const tk::io::TriangleMesh& mesh_;
  const tk::geometry::Camera& camera_;
  tk::geometry::Rigid3d cam_from_world_;
  int cols_ = 0, rows_ = 0;
  std::vector<std::vector<int>> cells_;
};

TEST(MatchOnSynthFace, InliersAreTrueCorrespondences) {
  TempDir dir;
  auto res = RunTool("synth", {"--seed", "5", "-q", "face", "-o", (dir / "face").string(),
                               "--stations", "1", "--width-px", "640"});
  ASSERT_EQ(res.exit_code, 0) << res.err;
  res = RunTool("match", {(dir / "face" / "images").string(), "-o", (dir / "db.db").string(),
                          "--sequential", "2", "--report", (dir / "r.json").string(), "-q"});
  ASSERT_EQ(res.exit_code, 0) << res.err;
  const auto truth = tk::io::ReadColmapModel(dir / "face" / "sparse");
  const auto mesh = tk::io::ReadPlyMesh(dir / "face" / "mesh.ply");
  tk::io::ColmapDatabase db(dir / "db.db", tk::io::ColmapDatabaseMode::kReadOnly);
  std::map<std::string, const tk::io::ColmapImage*> truth_by_name;
  for (const auto& [id, im] : truth.images) {
    truth_by_name[std::filesystem::path(im.name).filename().string()] = &im;
  }
  const auto images = db.ReadImages();
  ASSERT_EQ(images.size(), truth.images.size());
  std::map<std::uint32_t, std::string> names;
  for (const auto& im : images) names[im.image_id] = im.name;
  for (const auto& [pair_id, g] : db.ReadAllTwoViewGeometries()) {
    const auto [id1, id2] = tk::io::ColmapImageIdsFromPairId(pair_id);
    ASSERT_TRUE(truth_by_name.count(names[id1])) << names[id1];
    const auto& t1 = *truth_by_name[names[id1]];
    const auto& t2 = *truth_by_name[names[id2]];
    const auto& camera = truth.cameras.at(t1.camera_id);
    const MeshCaster caster(mesh, camera, t1.cam_from_world);
    const auto kp1 = db.ReadKeypoints(id1), kp2 = db.ReadKeypoints(id2);
    int good = 0, cast = 0;
    for (const auto& m : g.inlier_matches) {
      const auto& a = kp1[m.point2D_idx1];
      const auto& b = kp2[m.point2D_idx2];
      const auto hit = caster.Cast({a.x, a.y});
      if (!hit) continue;
      ++cast;
      const auto q = tk::geometry::ProjectPoint(camera, t2.cam_from_world, *hit);
      good += q && (*q - Eigen::Vector2d(b.x, b.y)).norm() <= kTrueCorrespondencePx;
    }
    const int n = static_cast<int>(g.inlier_matches.size());
    std::printf("%s - %s: %d inliers, %d cast, %.1f %% within %.0f px of the truth\n",
                names[id1].c_str(), names[id2].c_str(), n, cast, cast ? 100.0 * good / cast : 0.0,
                kTrueCorrespondencePx);
    if (id2 == id1 + 1) {
      EXPECT_GE(n, kMinAdjacentInliers) << names[id1] << " " << names[id2];
    }
    if (cast > 0) {
      EXPECT_GE(static_cast<double>(good) / cast, kMinTrueShare) << names[id1];
    }
  }
}

}  // namespace
