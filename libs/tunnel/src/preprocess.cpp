#include "tk/tunnel/preprocess.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <unordered_map>

#include "tk/core/error.hpp"
#include "tk/core/parallel.hpp"
#include "tk/geometry/point_index.hpp"

namespace tk::tunnel {

bool PreprocessOptions::Check(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (sor_k < 0) return fail("--sor-k must be >= 0");
  if (!(sor_std_ratio > 0)) return fail("--sor-std-ratio must be > 0");
  if (!(voxel_m >= 0)) return fail("--voxel must be >= 0");
  if (!(section_voxel_m >= 0)) return fail("--section-voxel must be >= 0");
  if (crop_min.has_value() != crop_max.has_value()) return fail("--crop needs both corners");
  if (crop_min && ((*crop_max - *crop_min).array() <= 0).any()) {
    return fail("--crop: the maximum corner must exceed the minimum in x, y and z");
  }
  return true;
}

std::vector<Eigen::Vector3d> VoxelDownsample(const std::vector<Eigen::Vector3d>& points,
                                             double voxel_m) {
  if (voxel_m <= 0 || points.empty()) return points;
  Eigen::Vector3d lo = points[0];
  for (const auto& p : points) lo = lo.cwiseMin(p);
  // 21 bits per axis: 2^21 voxels of 5 cm = 105 km, far beyond a tunnel in local coordinates.
  auto key_of = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector3d q = (p - lo) / voxel_m;
    const auto ix = static_cast<std::uint64_t>(std::min(q.x(), 2097151.0));
    const auto iy = static_cast<std::uint64_t>(std::min(q.y(), 2097151.0));
    const auto iz = static_cast<std::uint64_t>(std::min(q.z(), 2097151.0));
    return (ix << 42) | (iy << 21) | iz;
  };
  std::vector<std::pair<std::uint64_t, std::uint32_t>> keys(points.size());
  core::ParallelFor(0, static_cast<std::int64_t>(points.size()), [&](std::int64_t i) {
    keys[i] = {key_of(points[i]), static_cast<std::uint32_t>(i)};
  });
  std::sort(keys.begin(), keys.end());
  std::vector<Eigen::Vector3d> out;
  for (std::size_t i = 0; i < keys.size();) {
    std::size_t j = i;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    while (j < keys.size() && keys[j].first == keys[i].first) sum += points[keys[j++].second];
    out.push_back(sum / static_cast<double>(j - i));
    i = j;
  }
  return out;
}

std::vector<Eigen::Vector3d> SpacingDownsample(const std::vector<Eigen::Vector3d>& points,
                                               double spacing_m) {
  if (spacing_m <= 0 || points.empty()) return points;
  Eigen::Vector3d lo = points[0];
  for (const auto& p : points) lo = lo.cwiseMin(p);
  auto cell_of = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector3d q = (p - lo) / spacing_m;
    return Eigen::Vector3i(static_cast<int>(q.x()), static_cast<int>(q.y()), static_cast<int>(q.z()));
  };
  auto key_of = [](const Eigen::Vector3i& c) {
    return (static_cast<std::uint64_t>(c.x() + 1) << 42) | (static_cast<std::uint64_t>(c.y() + 1) << 21) |
           static_cast<std::uint64_t>(c.z() + 1);
  };
  std::vector<std::pair<std::uint64_t, std::uint32_t>> keys(points.size());
  core::ParallelFor(0, static_cast<std::int64_t>(points.size()), [&](std::int64_t i) {
    // A fixed pseudo-random visiting order (splitmix64 of the index): greedy acceptance in grid
    // order would favour some directions.
    std::uint64_t z = static_cast<std::uint64_t>(i) + 0x9E3779B97F4A7C15ull;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    keys[i] = {z ^ (z >> 31), static_cast<std::uint32_t>(i)};
  });
  std::sort(keys.begin(), keys.end());
  std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> kept;
  kept.reserve(points.size() / 4 + 16);
  std::vector<Eigen::Vector3d> out;
  const double r2 = spacing_m * spacing_m;
  for (const auto& [order, i] : keys) {
    const Eigen::Vector3d& p = points[i];
    const Eigen::Vector3i c = cell_of(p);
    const std::uint64_t key = key_of(c);
    bool free = true;
    for (int dx = -1; dx <= 1 && free; ++dx) {
      for (int dy = -1; dy <= 1 && free; ++dy) {
        for (int dz = -1; dz <= 1 && free; ++dz) {
          const auto it = kept.find(key_of(c + Eigen::Vector3i(dx, dy, dz)));
          if (it == kept.end()) continue;
          for (std::uint32_t j : it->second) {
            if ((out[j] - p).squaredNorm() < r2) {
              free = false;
              break;
            }
          }
        }
      }
    }
    if (!free) continue;
    kept[key].push_back(static_cast<std::uint32_t>(out.size()));
    out.push_back(p);
  }
  return out;
}

std::vector<bool> StatisticalOutliers(const std::vector<Eigen::Vector3d>& points, int k,
                                      double std_ratio) {
  std::vector<bool> keep(points.size(), true);
  if (k <= 0 || points.size() <= static_cast<std::size_t>(k) + 1) return keep;
  geometry::PointIndex index(points);
  std::vector<double> mean_d(points.size());
  core::ParallelFor(0, static_cast<std::int64_t>(points.size()), [&](std::int64_t i) {
    thread_local std::vector<int> idx;
    thread_local std::vector<double> d2;
    index.Nearest(points[i], k + 1, &idx, &d2);
    double s = 0;
    for (std::size_t j = 1; j < d2.size(); ++j) s += std::sqrt(d2[j]);
    mean_d[i] = d2.size() > 1 ? s / static_cast<double>(d2.size() - 1) : 0.0;
  });
  double mu = 0, m2 = 0;
  for (double d : mean_d) mu += d;
  mu /= static_cast<double>(mean_d.size());
  for (double d : mean_d) m2 += (d - mu) * (d - mu);
  const double sigma = std::sqrt(m2 / static_cast<double>(mean_d.size()));
  const double limit = mu + std_ratio * sigma;
  for (std::size_t i = 0; i < points.size(); ++i) keep[i] = mean_d[i] <= limit;
  return keep;
}

PreparedCloud Preprocess(const io::PointCloud& cloud, const PreprocessOptions& options,
                         const std::string& source, const std::optional<Eigen::Vector3d>& origin,
                         core::Progress& progress) {
  PreparedCloud out;
  out.input_points = cloud.size();
  if (cloud.empty()) throw Error(source + ": the cloud has no points");
  cloud.Validate(source);
  const io::ScalarField* labels =
      options.use_labels ? cloud.FindField(options.label_field) : nullptr;
  out.labels_used = labels != nullptr;
  progress.Start("preprocess", 3);
  std::vector<Eigen::Vector3d> pts;
  pts.reserve(cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (labels && std::lround(labels->values[i]) != options.wall_label) continue;
    pts.push_back(cloud.positions[i]);
  }
  out.after_labels = pts.size();
  if (options.crop_min) {
    const Eigen::Vector3d lo = *options.crop_min - cloud.origin;
    const Eigen::Vector3d hi = *options.crop_max - cloud.origin;
    pts.erase(std::remove_if(pts.begin(), pts.end(),
                             [&](const Eigen::Vector3d& p) {
                               return (p.array() < lo.array()).any() ||
                                      (p.array() > hi.array()).any();
                             }),
              pts.end());
  }
  out.after_crop = pts.size();
  if (pts.empty()) {
    throw Error(source + ": no points left after the label filter and crop (" +
                (labels ? "field '" + options.label_field + "' == " +
                              std::to_string(options.wall_label)
                        : std::string("no label field")) +
                ")");
  }
  progress.Advance();
  // Statistical outlier removal ([tunnel-pointnet] §2.3.1), then the voxel grid.
  if (options.sor_k > 0) {
    const auto keep = StatisticalOutliers(pts, options.sor_k, options.sor_std_ratio);
    std::size_t w = 0;
    for (std::size_t i = 0; i < pts.size(); ++i) {
      if (keep[i]) pts[w++] = pts[i];
    }
    pts.resize(w);
  }
  out.after_sor = pts.size();
  progress.Advance();
  pts = options.downsample == PreprocessOptions::Downsample::kVoxel
            ? VoxelDownsample(pts, options.voxel_m)
            : SpacingDownsample(pts, options.voxel_m);
  out.after_voxel = pts.size();
  // Local origin: the centroid (or the one given), applied exactly once.
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const auto& p : pts) centroid += p;
  centroid /= static_cast<double>(pts.size());
  const Eigen::Vector3d shift = origin ? Eigen::Vector3d(*origin - cloud.origin) : centroid;
  for (auto& p : pts) p -= shift;
  out.origin = cloud.origin + shift;
  out.points = std::move(pts);
  progress.Advance();
  progress.Finish();
  return out;
}

}  // namespace tk::tunnel
