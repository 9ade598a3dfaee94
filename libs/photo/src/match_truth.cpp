#include "tk/photo/match_truth.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>

#include "tk/core/error.hpp"
#include "tk/geometry/camera.hpp"
#include "tk/io/colmap_database.hpp"
#include "tk/io/colmap_model.hpp"
#include "tk/io/ply.hpp"

namespace tk::photo {
namespace {

constexpr int kCellPx = 8;  // ray-casting grid: faces bucketed by their projection in the view

// First mesh point along a pixel's ray, for one view: the faces are bucketed into kCellPx cells
// of that view's image by the bounding box of their projection.
class MeshCaster {
 public:
  MeshCaster(const io::TriangleMesh& mesh, const geometry::Camera& camera,
             const geometry::Rigid3d& cam_from_world)
      : mesh_(mesh), camera_(camera), world_from_cam_(cam_from_world.Inverse()) {
    cols_ = camera.width / kCellPx + 1;
    rows_ = camera.height / kCellPx + 1;
    cells_.resize(static_cast<std::size_t>(cols_) * static_cast<std::size_t>(rows_));
    std::vector<std::optional<Eigen::Vector2d>> px(mesh.vertices.size());
    for (std::size_t v = 0; v < px.size(); ++v) {
      px[v] = geometry::ProjectPoint(camera, cam_from_world, World(v));
    }
    for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
      double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
      bool visible = true;
      for (int k = 0; k < 3; ++k) {
        const auto& p = px[static_cast<std::size_t>(mesh.faces[f][k])];
        if (!p) {
          visible = false;
          break;
        }
        x0 = std::min(x0, p->x());
        x1 = std::max(x1, p->x());
        y0 = std::min(y0, p->y());
        y1 = std::max(y1, p->y());
      }
      if (!visible || x1 < 0 || y1 < 0 || x0 > camera.width || y0 > camera.height) continue;
      const int cx0 = std::max(0, static_cast<int>(x0) / kCellPx);
      const int cx1 = std::min(cols_ - 1, static_cast<int>(x1) / kCellPx);
      const int cy0 = std::max(0, static_cast<int>(y0) / kCellPx);
      const int cy1 = std::min(rows_ - 1, static_cast<int>(y1) / kCellPx);
      for (int cy = cy0; cy <= cy1; ++cy) {
        for (int cx = cx0; cx <= cx1; ++cx) Cell(cx, cy).push_back(static_cast<int>(f));
      }
    }
  }

  // `pixel` in COLMAP's convention; the hit in world coordinates.
  std::optional<Eigen::Vector3d> Cast(const Eigen::Vector2d& pixel) const {
    if (!(pixel.x() >= 0 && pixel.y() >= 0)) return std::nullopt;
    const int cx = static_cast<int>(pixel.x()) / kCellPx;
    const int cy = static_cast<int>(pixel.y()) / kCellPx;
    if (cx >= cols_ || cy >= rows_) return std::nullopt;
    const auto n = camera_.TryCamFromImg(pixel);
    if (!n) return std::nullopt;
    const Eigen::Vector3d o = world_from_cam_.translation;
    const Eigen::Vector3d d = world_from_cam_.rotation * Eigen::Vector3d(n->x(), n->y(), 1.0);
    double best = std::numeric_limits<double>::infinity();
    for (int f : cells_[static_cast<std::size_t>(cy) * static_cast<std::size_t>(cols_) +
                        static_cast<std::size_t>(cx)]) {
      // Moeller-Trumbore ray-triangle intersection.
      const auto& tri = mesh_.faces[static_cast<std::size_t>(f)];
      const Eigen::Vector3d a = World(static_cast<std::size_t>(tri[0]));
      const Eigen::Vector3d e1 = World(static_cast<std::size_t>(tri[1])) - a;
      const Eigen::Vector3d e2 = World(static_cast<std::size_t>(tri[2])) - a;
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
    if (!std::isfinite(best)) return std::nullopt;
    return o + best * d;
  }

 private:
  Eigen::Vector3d World(std::size_t v) const {
    return mesh_.vertices.origin + mesh_.vertices.positions[v];
  }
  std::vector<int>& Cell(int cx, int cy) {
    return cells_[static_cast<std::size_t>(cy) * static_cast<std::size_t>(cols_) +
                  static_cast<std::size_t>(cx)];
  }

  const io::TriangleMesh& mesh_;
  const geometry::Camera& camera_;
  geometry::Rigid3d world_from_cam_;
  int cols_ = 0, rows_ = 0;
  std::vector<std::vector<int>> cells_;
};

}  // namespace

TruthCheck CheckMatchesAgainstTruth(const std::filesystem::path& database,
                                    const std::filesystem::path& truth_dir, double tolerance_px) {
  if (!(tolerance_px > 0)) throw UsageError("the truth tolerance must be > 0 px");
  const auto truth = io::ReadColmapModel(truth_dir / "sparse");
  const auto mesh = io::ReadPlyMesh(truth_dir / "mesh.ply");
  std::map<std::string, const io::ColmapImage*> truth_by_name;
  for (const auto& [id, im] : truth.images) {
    truth_by_name[std::filesystem::path(im.name).filename().string()] = &im;
  }
  io::ColmapDatabase db(database, io::ColmapDatabaseMode::kReadOnly);
  std::map<std::uint32_t, const io::ColmapImage*> truth_of;
  std::map<std::uint32_t, std::string> names;
  for (const auto& im : db.ReadImages()) {
    const std::string file = std::filesystem::path(im.name).filename().string();
    const auto it = truth_by_name.find(file);
    if (it == truth_by_name.end()) {
      throw Error("'" + database.string() + "': image '" + im.name + "' has no truth in '" +
                  (truth_dir / "sparse").string() + "'");
    }
    truth_of[im.image_id] = it->second;
    names[im.image_id] = im.name;
  }
  std::map<std::uint32_t, std::unique_ptr<MeshCaster>> casters;
  std::map<std::uint32_t, std::vector<io::ColmapKeypoint>> keypoints;
  auto keypoints_of = [&](std::uint32_t id) -> const std::vector<io::ColmapKeypoint>& {
    auto it = keypoints.find(id);
    if (it == keypoints.end()) it = keypoints.emplace(id, db.ReadKeypoints(id)).first;
    return it->second;
  };
  TruthCheck out;
  out.tolerance_px = tolerance_px;
  for (const auto& [pair_id, g] : db.ReadAllTwoViewGeometries()) {
    if (g.inlier_matches.empty()) continue;
    const auto [id1, id2] = io::ColmapImageIdsFromPairId(pair_id);
    if (!truth_of.count(id1) || !truth_of.count(id2)) {
      throw Error("'" + database.string() + "': a two-view geometry names an unknown image");
    }
    const io::ColmapImage& t1 = *truth_of[id1];
    const io::ColmapImage& t2 = *truth_of[id2];
    const geometry::Camera& cam1 = truth.cameras.at(t1.camera_id);
    const geometry::Camera& cam2 = truth.cameras.at(t2.camera_id);
    auto& caster = casters[id1];
    if (!caster) caster = std::make_unique<MeshCaster>(mesh, cam1, t1.cam_from_world);
    const auto& kp1 = keypoints_of(id1);
    const auto& kp2 = keypoints_of(id2);
    TruthPairCheck pc;
    pc.name1 = names[id1];
    pc.name2 = names[id2];
    pc.inliers = static_cast<int>(g.inlier_matches.size());
    for (const auto& m : g.inlier_matches) {
      if (m.point2D_idx1 >= kp1.size() || m.point2D_idx2 >= kp2.size()) {
        throw Error("'" + database.string() + "': a match names a keypoint that does not exist");
      }
      const auto& a = kp1[m.point2D_idx1];
      const auto& b = kp2[m.point2D_idx2];
      const auto hit = caster->Cast(Eigen::Vector2d(a.x, a.y));
      if (!hit) continue;
      const auto q = geometry::ProjectPoint(cam2, t2.cam_from_world, *hit);
      if (!q) continue;
      ++pc.checked;
      pc.within += (*q - Eigen::Vector2d(b.x, b.y)).norm() <= tolerance_px;
    }
    out.inliers += pc.inliers;
    out.checked += pc.checked;
    out.within += pc.within;
    out.pairs.push_back(pc);
  }
  return out;
}

std::string TruthCheckJsonText(const TruthCheck& check) {
  nlohmann::json pairs = nlohmann::json::array();
  for (const auto& p : check.pairs) {
    pairs.push_back({{"image1", p.name1},
                     {"image2", p.name2},
                     {"inliers", p.inliers},
                     {"checked", p.checked},
                     {"within", p.within},
                     {"share", p.checked > 0 ? static_cast<double>(p.within) / p.checked : 0.0}});
  }
  nlohmann::json j = {{"tolerance_px", check.tolerance_px}, {"inliers", check.inliers},
                      {"checked", check.checked},           {"within", check.within},
                      {"share", check.Share()},             {"pairs", pairs}};
  return j.dump(1);
}

}  // namespace tk::photo
