// Pieces of the profiles run shared by the in-memory and the streamed pipelines. Private to
// tk_tunnel.
#pragma once

#include <algorithm>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "tk/core/error.hpp"
#include "tk/tunnel/profiles_run.hpp"

namespace tk::tunnel::detail {

std::string Fmt(double v, int digits = 4);

// The design alignment in local coordinates with its chainage per vertex.
class AlignmentLine {
 public:
  AlignmentLine(const ProfilesOptions& o, const Eigen::Vector3d& origin) {
    for (const auto& g : o.design_alignment) points_.push_back(g - origin);
    if (!o.design_alignment_chainages.empty()) {
      if (o.design_alignment_chainages.size() != points_.size()) {
        throw UsageError("design alignment: " + std::to_string(points_.size()) + " points but " +
                         std::to_string(o.design_alignment_chainages.size()) + " chainages");
      }
      chainages_ = o.design_alignment_chainages;
    } else {
      chainages_.push_back(o.sections.start_chainage_m);
      for (std::size_t i = 1; i < points_.size(); ++i) {
        chainages_.push_back(chainages_.back() + (points_[i] - points_[i - 1]).norm());
      }
    }
  }

  // The intersection of the alignment with the section plane nearest to the section origin (the
  // end segments extended up to `reach_m`): its point and chainage. False when there is none.
  bool Intersect(const SectionFrame& f, double reach_m, Eigen::Vector3d* point, double* chainage) const {
    double best = reach_m;
    bool found = false;
    const std::size_t n = points_.size();
    for (std::size_t i = 0; i + 1 < n; ++i) {
      const double d0 = (points_[i] - f.origin).dot(f.normal);
      const double d1 = (points_[i + 1] - f.origin).dot(f.normal);
      if (d0 == d1) continue;
      const double t = d0 / (d0 - d1);
      const bool inside = t >= 0.0 && t <= 1.0;
      const bool extends = (i == 0 && t < 0.0) || (i + 2 == n && t > 1.0);
      if (!inside && !extends) continue;
      const Eigen::Vector3d q = points_[i] + t * (points_[i + 1] - points_[i]);
      const double dist = (q - f.origin).norm();
      if (dist < best) {
        best = dist;
        found = true;
        *point = q;
        *chainage = chainages_[i] + t * (chainages_[i + 1] - chainages_[i]);
      }
    }
    return found;
  }

  // The alignment point at a chainage (the end segments extended).
  Eigen::Vector3d PointAt(double c) const {
    const auto it = std::upper_bound(chainages_.begin(), chainages_.end(), c);
    std::size_t i = static_cast<std::size_t>(std::max<std::ptrdiff_t>(0, it - chainages_.begin() - 1));
    i = std::min(i, chainages_.size() - 2);
    const double t = (c - chainages_[i]) / (chainages_[i + 1] - chainages_[i]);
    return points_[i] + t * (points_[i + 1] - points_[i]);
  }
  // The unit tangent at a chainage: the segment directions, interpolated between the segment
  // midpoints (continuous along the polyline).
  Eigen::Vector3d TangentAt(double c) const {
    const std::size_t n = points_.size();
    auto dir = [&](std::size_t i) { return Eigen::Vector3d((points_[i + 1] - points_[i]).normalized()); };
    auto mid = [&](std::size_t i) { return 0.5 * (chainages_[i] + chainages_[i + 1]); };
    if (n == 2 || c <= mid(0)) return dir(0);
    if (c >= mid(n - 2)) return dir(n - 2);
    std::size_t i = 0;
    while (i + 2 < n && mid(i + 1) < c) ++i;
    const double f = (c - mid(i)) / (mid(i + 1) - mid(i));
    return ((1 - f) * dir(i) + f * dir(i + 1)).normalized();
  }
  double front() const { return chainages_.front(); }
  double back() const { return chainages_.back(); }

 private:
  std::vector<Eigen::Vector3d> points_;
  std::vector<double> chainages_;
};

// Section frames on the fitted centreline. With chainage_from_alignment, list chainages are taken
// on the design alignment (the plane through the alignment point at that chainage, normal to the
// alignment there, with its origin where the fitted centreline crosses it) and every frame's
// chainage_m is the alignment's.
std::vector<SectionFrame> PlaceFrames(const Centreline& line, const ProfilesOptions& options,
                                      const AlignmentLine* alignment, std::vector<std::string>* warnings);

// With options.axis_from_profiles: replaces result->centreline by the profile-centre axis fitted
// on `points` (oriented like the alignment when there is one; kept as it is when fewer than 3
// profiles fit). Without: orients it like the alignment.
void RefineAxis(const std::vector<Eigen::Vector3d>& points, const ProfilesOptions& options,
                const AlignmentLine* alignment, ProfilesResult* result, core::Progress& progress);

// The steps both pipelines take on the preprocessed cloud in result->cloud: refuses a cloud of
// fewer than 100 points, fits the centreline (errors name `source`), builds the design alignment
// when the options give one, refines the axis (RefineAxis) and places the section frames.
std::vector<SectionFrame> LocateSections(const std::string& source, const ProfilesOptions& options,
                                         std::optional<AlignmentLine>* alignment,
                                         ProfilesResult* result, core::Progress& progress);

// Section points (section coordinates, sorted, with their distances from the plane) of frame i
// for epoch A, and for epoch B (nullopt when there is no second epoch).
using SlabFunction = std::function<ProjectedSlab(std::size_t)>;

// Fits every section, compares it with the design and the second epoch, and fills
// result->sections, warnings and skipped_sections. Throws naming `source` when nothing fits.
void FitSections(const std::vector<SectionFrame>& frames, const ProfilesOptions& options,
                 const AlignmentLine* alignment, const SlabFunction& slab_a, const SlabFunction* slab_b,
                 const std::string& source, ProfilesResult* result, core::Progress& progress);

// Calls its argument with every chunk of one cloud, in the cloud's point order (a file read
// chunk by chunk, or a cloud in memory as one chunk). Called once per pass.
using ChunkSource = std::function<void(const std::function<void(const io::PointCloud&)>&)>;

// The whole run on chunk sources (the second epoch optional): pass 1 reduces the cloud to cell
// representatives for the centreline, pass 2 collects every section's slab. Both public entry
// points run this, so a file and the same cloud in memory give the same results.
ProfilesResult RunProfilesChunks(const ChunkSource& a, const std::string& source, const ChunkSource* b,
                                 const std::string& source_b, const ProfilesOptions& options,
                                 core::Progress& progress);

}  // namespace tk::tunnel::detail
