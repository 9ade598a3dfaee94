// The profiles pipeline (profiles_run.hpp): two passes over the cloud, chunk by chunk. The file
// run streams the file; the in-memory run passes the whole cloud as one chunk, so both give the
// same results.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include "profiles_internal.hpp"
#include "tk/core/error.hpp"
#include "tk/core/parallel.hpp"
#include "tk/io/ply.hpp"
#include "tk/io/point_cloud_io.hpp"
#include "tk/tunnel/profiles_run.hpp"
#include "tk/tunnel/slab_projection.hpp"

namespace tk::tunnel {

namespace {

using detail::AlignmentLine;
using detail::Fmt;

constexpr std::size_t kChunkPoints = 1 << 20;
// Pass 1 keeps one point per voxel-size cell for the centreline (then the spacing subsampling
// runs on those); pass 2 one per cell of voxel / kSlabCellDivisions in each slab, which the
// section keeps (or subsamples at --section-voxel): nearly the full density. The cells bound the
// memory by the wall area, not the point count.
constexpr double kSlabCellDivisions = 2.0;
// Pass 2 collects each section's slab this much thicker on both sides, so the outlier removal of
// the slab points sees their neighbours beyond the slab faces.
constexpr double kSlabMargin_m = 0.1;

// Calls `fn` with every chunk of the cloud (PLY, LAS, uncompressed PCD and text stream; a
// compressed PCD or an ascii PLY comes whole).
void ForEachFileChunk(const std::filesystem::path& path, const std::function<void(const io::PointCloud&)>& fn) {
  io::ReadPointCloudChunks(path, kChunkPoints, fn);
}

std::uint64_t CellKey(const Eigen::Vector3d& p, double cell) {
  // 21 bits per axis about the local origin: +-52 km at 5 cm cells, +-26 km at 2.5 cm.
  const auto axis = [&](double v) {
    const auto i = static_cast<std::int64_t>(std::floor(v / cell)) + (std::int64_t{1} << 20);
    return static_cast<std::uint64_t>(std::clamp<std::int64_t>(i, 0, (std::int64_t{1} << 21) - 1));
  };
  return (axis(p.x()) << 42) | (axis(p.y()) << 21) | axis(p.z());
}

// An open-addressing hash table of cell keys with a 32-bit value each (linear probing, grows at
// half load): 12 bytes a slot, against ~64 for a std::unordered_map node.
class CellTable {
 public:
  // The value of `key`, inserting `value` when it is new; `*fresh` says which.
  std::uint32_t Insert(std::uint64_t key, std::uint32_t value, bool* fresh) {
    if (2 * (size_ + 1) > keys_.size()) Grow();
    std::size_t i = Slot(key);
    while (keys_[i] != kEmpty) {
      if (keys_[i] == key) {
        *fresh = false;
        return values_[i];
      }
      i = (i + 1) & (keys_.size() - 1);
    }
    keys_[i] = key;
    values_[i] = value;
    ++size_;
    *fresh = true;
    return value;
  }
  std::size_t size() const { return size_; }

 private:
  static constexpr std::uint64_t kEmpty = ~std::uint64_t{0};  // CellKey uses 63 bits
  std::size_t Slot(std::uint64_t key) const {
    key ^= key >> 33;
    key *= 0xff51afd7ed558ccdull;
    key ^= key >> 33;
    return static_cast<std::size_t>(key) & (keys_.size() - 1);
  }
  void Grow() {
    std::vector<std::uint64_t> keys = std::move(keys_);
    std::vector<std::uint32_t> values = std::move(values_);
    keys_.assign(std::max<std::size_t>(64, 2 * keys.size()), kEmpty);
    values_.assign(keys_.size(), 0);
    for (std::size_t j = 0; j < keys.size(); ++j) {
      if (keys[j] == kEmpty) continue;
      std::size_t i = Slot(keys[j]);
      while (keys_[i] != kEmpty) i = (i + 1) & (keys_.size() - 1);
      keys_[i] = keys[j];
      values_[i] = values[j];
    }
  }
  std::vector<std::uint64_t> keys_;
  std::vector<std::uint32_t> values_;
  std::size_t size_ = 0;
};

// The wall points of a chunk by the preprocessing filters (labels, crop), in local coordinates.
// Throws naming the file for NaN coordinates.
class ChunkFilter {
 public:
  ChunkFilter(const PreprocessOptions& o, std::string source) : o_(o), source_(std::move(source)) {}

  // Calls keep(local point) for each kept point. `origin` is set from the first kept point (whole
  // metres) unless it was given.
  template <typename F>
  void Run(const io::PointCloud& chunk, std::optional<Eigen::Vector3d>* origin, PreparedCloud* stats,
           F&& keep) {
    const io::ScalarField* labels = o_.use_labels ? chunk.FindField(o_.label_field) : nullptr;
    if (labels) stats->labels_used = true;
    for (std::size_t i = 0; i < chunk.size(); ++i) {
      const Eigen::Vector3d& p = chunk.positions[i];
      if (!p.allFinite()) {
        throw Error(source_ + ": point " + std::to_string(stats->input_points + i) +
                    " has a NaN or infinite coordinate");
      }
    }
    stats->input_points += chunk.size();
    for (std::size_t i = 0; i < chunk.size(); ++i) {
      if (labels && std::lround(labels->values[i]) != o_.wall_label) continue;
      ++stats->after_labels;
      const Eigen::Vector3d g = chunk.origin + chunk.positions[i];
      if (o_.crop_min && ((g.array() < crop_min().array()).any() || (g.array() > crop_max().array()).any())) {
        continue;
      }
      ++stats->after_crop;
      if (!origin->has_value()) *origin = Eigen::Vector3d(std::round(g.x()), std::round(g.y()), std::round(g.z()));
      keep((chunk.origin - **origin) + chunk.positions[i]);
    }
  }

 private:
  const Eigen::Vector3d& crop_min() const { return *o_.crop_min; }
  const Eigen::Vector3d& crop_max() const { return *o_.crop_max; }
  const PreprocessOptions& o_;
  std::string source_;
};

// Pass 1: one point (kSpacing) or the centroid (kVoxel) per voxel cell, then the outlier removal
// and the subsampling of Preprocess.
PreparedCloud ReducedCloud(const detail::ChunkSource& for_each_chunk, const std::string& source,
                           const PreprocessOptions& o, core::Progress& progress) {
  PreparedCloud out;
  std::optional<Eigen::Vector3d> origin;
  ChunkFilter filter(o, source);
  const double cell = o.voxel_m > 0 ? o.voxel_m : 0.0;
  CellTable cells;
  std::vector<Eigen::Vector3d> sums;  // kVoxel: sums per cell, with counts
  std::vector<std::uint32_t> counts;
  const bool centroids = o.downsample == PreprocessOptions::Downsample::kVoxel;
  progress.Start("pass 1: centreline cloud", 0);
  for_each_chunk([&](const io::PointCloud& chunk) {
    if (progress.Cancelled()) throw Error("cancelled");
    filter.Run(chunk, &origin, &out, [&](const Eigen::Vector3d& p) {
      if (cell <= 0) {
        out.points.push_back(p);
        return;
      }
      // kVoxel: exact voxel centroids; kSpacing: the first point of each cell.
      const std::uint64_t key = CellKey(p, cell);
      bool fresh = false;
      const std::uint32_t at = cells.Insert(key, static_cast<std::uint32_t>(sums.size()), &fresh);
      if (fresh) {
        sums.push_back(p);
        counts.push_back(1);
      } else if (centroids) {
        sums[at] += p;
        ++counts[at];
      }
    });
    progress.Advance(chunk.size());
  });
  progress.Finish();
  if (out.input_points == 0) throw Error(source + ": the cloud has no points");
  if (cell > 0) {
    cells = {};
    out.points.reserve(sums.size());
    for (std::size_t i = 0; i < sums.size(); ++i) out.points.push_back(sums[i] / counts[i]);
  }
  if (out.points.empty()) {
    throw Error(source + ": no points left after the label filter and crop (" +
                std::to_string(out.input_points) + " read)");
  }
  out.origin = *origin;
  const auto keep = StatisticalOutliers(out.points, o.sor_k, o.sor_std_ratio);
  std::vector<Eigen::Vector3d> kept;
  for (std::size_t i = 0; i < out.points.size(); ++i) {
    if (keep[i]) kept.push_back(out.points[i]);
  }
  out.after_sor = kept.size();
  out.points = centroids || o.voxel_m <= 0 ? std::move(kept) : SpacingDownsample(kept, o.voxel_m);
  out.after_voxel = out.points.size();
  return out;
}

// Pass 2: the points of every section slab (with margins), one per fine cell per section; then per
// section the outlier removal, the slab proper and the subsampling.
std::vector<ProjectedSlab> SectionPoints(const detail::ChunkSource& for_each_chunk,
                                         const std::string& source, const ProfilesOptions& options,
                                         const Centreline& line,
                                         const std::vector<SectionFrame>& frames,
                                         const Eigen::Vector3d& origin, std::size_t* input_points,
                                         core::Progress& progress) {
  const auto& o = options.preprocess;
  const double cell = o.voxel_m > 0 ? o.voxel_m / kSlabCellDivisions : 0.0;
  const double half_keep = 0.5 * options.fit.thickness_m + kSlabMargin_m;
  // Candidate sections of a point: those within this much chainage of its projection (on a bend
  // a point at h from the axis is (1 + kappa h) times farther from a plane than in chainage; the
  // extra metre covers kappa h down to -0.8).
  const double window = half_keep + 1.0;
  std::vector<double> s_of(frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i) s_of[i] = frames[i].s_m;
  std::vector<std::size_t> order(frames.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return s_of[a] < s_of[b]; });
  std::vector<double> sorted_s;
  for (std::size_t i : order) sorted_s.push_back(s_of[i]);

  std::vector<CellTable> cells(frames.size());
  std::vector<std::vector<Eigen::Vector3d>> slabs(frames.size());
  std::optional<Eigen::Vector3d> fixed = origin;
  PreparedCloud stats;
  ChunkFilter filter(o, source);
  std::vector<Eigen::Vector3d> local;
  std::vector<double> chain;
  progress.Start("pass 2: section slabs", 0);
  for_each_chunk([&](const io::PointCloud& chunk) {
    if (progress.Cancelled()) throw Error("cancelled");
    local.clear();
    filter.Run(chunk, &fixed, &stats, [&](const Eigen::Vector3d& p) { local.push_back(p); });
    chain.resize(local.size());
    core::ParallelFor(0, static_cast<std::int64_t>(local.size()), [&](std::int64_t i) {
      chain[static_cast<std::size_t>(i)] = line.Project(local[static_cast<std::size_t>(i)]);
    });
    for (std::size_t i = 0; i < local.size(); ++i) {
      const Eigen::Vector3d& p = local[i];
      auto it = std::lower_bound(sorted_s.begin(), sorted_s.end(), chain[i] - window);
      for (; it != sorted_s.end() && *it <= chain[i] + window; ++it) {
        const std::size_t k = order[static_cast<std::size_t>(it - sorted_s.begin())];
        const SectionFrame& f = frames[k];
        const Eigen::Vector3d d = p - f.origin;
        if (std::abs(d.dot(f.normal)) >= half_keep || d.squaredNorm() >= options.fit.search_radius_m * options.fit.search_radius_m) {
          continue;
        }
        bool fresh = true;
        if (cell > 0) cells[k].Insert(CellKey(p, cell), 0u, &fresh);
        if (!fresh) continue;
        slabs[k].push_back(p);
      }
    }
    progress.Advance(chunk.size());
  });
  progress.Finish();
  cells = {};
  *input_points = stats.input_points;
  std::vector<ProjectedSlab> out(frames.size());
  const double half = 0.5 * options.fit.thickness_m;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const auto keep = StatisticalOutliers(slabs[k], o.sor_k, o.sor_std_ratio);
    std::vector<Eigen::Vector3d> kept;
    for (std::size_t i = 0; i < slabs[k].size(); ++i) {
      if (keep[i] && std::abs((slabs[k][i] - frames[k].origin).dot(frames[k].normal)) < half) {
        kept.push_back(slabs[k][i]);
      }
    }
    slabs[k] = {};
    if (o.section_voxel_m > 0) {
      kept = o.downsample == PreprocessOptions::Downsample::kVoxel
                 ? VoxelDownsample(kept, o.section_voxel_m)
                 : SpacingDownsample(kept, o.section_voxel_m);
    }
    out[k] = ProjectSlab(frames[k], kept, options.fit.along_axis);
  }
  return out;
}

}  // namespace

ProfilesResult detail::RunProfilesChunks(const ChunkSource& a, const std::string& source,
                                         const ChunkSource* b, const std::string& source_b,
                                         const ProfilesOptions& options, core::Progress& progress) {
  std::string why;
  if (!options.Check(&why)) throw UsageError(why);
  ProfilesResult result;
  result.cloud = ReducedCloud(a, source, options.preprocess, progress);
  std::optional<AlignmentLine> alignment;
  const std::vector<SectionFrame> frames =
      detail::LocateSections(source, options, &alignment, &result, progress);
  const Centreline& line = result.centreline.centreline;
  std::size_t read = 0;
  const auto slabs_a = SectionPoints(a, source, options, line, frames, result.cloud.origin, &read, progress);
  std::vector<ProjectedSlab> slabs_b;
  if (b) {
    slabs_b = SectionPoints(*b, source_b, options, line, frames, result.cloud.origin, &result.epoch_b_points,
                            progress);
    if (result.epoch_b_points == 0) throw Error(source_b + ": the cloud has no points");
  }
  const detail::SlabFunction slab_a = [&](std::size_t i) { return slabs_a[i]; };
  const detail::SlabFunction slab_b = [&](std::size_t i) { return slabs_b[i]; };
  detail::FitSections(frames, options, alignment ? &*alignment : nullptr, slab_a, b ? &slab_b : nullptr,
                      source, &result, progress);
  return result;
}

ProfilesResult RunProfilesFile(const std::filesystem::path& path, const ProfilesOptions& options,
                               const std::filesystem::path* path_b, core::Progress& progress) {
  const detail::ChunkSource a = [&](const std::function<void(const io::PointCloud&)>& fn) {
    ForEachFileChunk(path, fn);
  };
  const detail::ChunkSource b = [&](const std::function<void(const io::PointCloud&)>& fn) {
    ForEachFileChunk(*path_b, fn);
  };
  return detail::RunProfilesChunks(a, path.string(), path_b ? &b : nullptr,
                                   path_b ? path_b->string() : std::string(), options, progress);
}

}  // namespace tk::tunnel
