#include "tk/rockmass/triangle_normals.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>

#include "tk/core/error.hpp"
#include "tk/core/parallel.hpp"
#include "weighted_median.hpp"

namespace tk::rockmass {

double TriangleNormalNoiseDeg(const MeshMeasures& measures,
                              const std::vector<std::vector<int>>& neighbours) {
  const std::size_t nf = measures.face_normals.size();
  if (neighbours.size() != nf || measures.face_areas.size() != nf) {
    throw Error("triangle normal noise: one neighbour list and one measure per face needed");
  }
  std::vector<std::pair<double, double>> angle_area;
  for (std::size_t f = 0; f < nf; ++f) {
    if (!(measures.face_areas[f] > 0)) continue;
    const Eigen::Vector3d& n = measures.face_normals[f];
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (int g : neighbours[f]) {
      const Eigen::Vector3d& m = measures.face_normals[static_cast<std::size_t>(g)];
      sum += measures.face_areas[static_cast<std::size_t>(g)] *
             (m.dot(n) >= 0 ? m : Eigen::Vector3d(-m));
    }
    if (!(sum.norm() > 0)) continue;
    angle_area.emplace_back(
        std::acos(std::clamp(sum.normalized().dot(n), -1.0, 1.0)) * 180.0 / M_PI,
        measures.face_areas[f]);
  }
  return WeightedMedian(&angle_area);
}

double NormalSmoothingRadius(double noise_deg, double mean_face_area_m2, double target_deg) {
  if (!(noise_deg > 0) || !(mean_face_area_m2 > 0) || !(target_deg > 0)) return 0.0;
  const double faces = (noise_deg / target_deg) * (noise_deg / target_deg);
  return faces < 2.0 ? 0.0 : std::sqrt(faces * mean_face_area_m2 / M_PI);
}

std::vector<Eigen::Vector3d> SmoothedFaceNormals(const MeshMeasures& measures,
                                                 const std::vector<std::vector<int>>& neighbours,
                                                 double radius_m) {
  const std::size_t nf = measures.face_normals.size();
  if (neighbours.size() != nf || measures.face_areas.size() != nf) {
    throw Error("smoothed face normals: one neighbour list and one measure per face needed");
  }
  const double r2 = radius_m * radius_m;
  std::vector<Eigen::Vector3d> out(measures.face_normals);
  const std::int64_t blocks =
      std::min<std::int64_t>(4 * std::max(1, core::ThreadCount()), static_cast<std::int64_t>(nf));
  core::ParallelFor(0, blocks, [&](std::int64_t block) {
    const auto begin = static_cast<std::size_t>(block * static_cast<std::int64_t>(nf) / blocks);
    const auto end = static_cast<std::size_t>((block + 1) * static_cast<std::int64_t>(nf) / blocks);
    std::vector<int> seen(nf, -1), faces;  // seen: the face whose neighbourhood last held a face
    for (std::size_t f = begin; f < end; ++f) {
      if (!(measures.face_areas[f] > 0)) continue;
      const int mark = static_cast<int>(f);
      const Eigen::Vector3d& c = measures.face_centroids[f];
      const Eigen::Vector3d& n = measures.face_normals[f];
      // Breadth first over shared edges.
      faces.assign(1, mark);
      seen[f] = mark;
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      for (std::size_t k = 0; k < faces.size(); ++k) {
        const auto h = static_cast<std::size_t>(faces[k]);
        const Eigen::Vector3d& m = measures.face_normals[h];
        sum += measures.face_areas[h] * (m.dot(n) >= 0 ? m : Eigen::Vector3d(-m));
        for (int g : neighbours[h]) {
          if (seen[g] == mark || !(measures.face_areas[g] > 0) ||
              (measures.face_centroids[g] - c).squaredNorm() > r2) {
            continue;
          }
          seen[g] = mark;
          faces.push_back(g);
        }
      }
      if (sum.norm() > 0) out[f] = sum.normalized();
    }
  });
  return out;
}

}  // namespace tk::rockmass
