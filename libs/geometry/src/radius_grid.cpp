#include "tk/geometry/radius_grid.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>

#include "tk/core/error.hpp"
#include "tk/core/parallel.hpp"

namespace tk::geometry {
namespace {

constexpr int kAxisBits = 21;
constexpr int kReach = 2;  // cells of half the radius: 2 cells either side cover the radius
// The widest span along an axis, in cells: a cell index, offset by kReach and looked up kReach
// either side, stays inside kAxisBits with a spare cell at each end.
constexpr double kMaxSpanCells = (std::int64_t{1} << kAxisBits) - 4 * kReach;

std::uint64_t Pack(std::int64_t x, std::int64_t y, std::int64_t z) {
  return (static_cast<std::uint64_t>(x) << (2 * kAxisBits)) | (static_cast<std::uint64_t>(y) << kAxisBits) |
         static_cast<std::uint64_t>(z);
}

struct Box {
  Eigen::Vector3d lo, hi;
};

// The points' bounding box; nothing when a point is not finite.
std::optional<Box> Bounds(const std::vector<Eigen::Vector3d>& points) {
  Box b{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  if (!points.empty()) b.lo = b.hi = points[0];
  for (const auto& p : points) {
    if (!p.allFinite()) return std::nullopt;
    b.lo = b.lo.cwiseMin(p);
    b.hi = b.hi.cwiseMax(p);
  }
  return b;
}

bool PositiveRadius(double radius) { return radius > 0 && std::isfinite(radius); }

bool SpanFits(const Box& b, double radius) { return ((b.hi - b.lo) / (radius / 2)).maxCoeff() < kMaxSpanCells; }

}  // namespace

bool RadiusGrid::Fits(const std::vector<Eigen::Vector3d>& points, double radius) {
  if (!PositiveRadius(radius)) return false;
  const std::optional<Box> box = Bounds(points);
  return box && SpanFits(*box, radius);
}

RadiusGrid::RadiusGrid(const std::vector<Eigen::Vector3d>& points, double radius)
    : radius_(radius), cell_(radius / 2) {
  if (!PositiveRadius(radius)) throw Error("radius grid: the radius must be positive");
  const std::optional<Box> box = Bounds(points);
  if (!box || !SpanFits(*box, radius)) {
    throw Error("radius grid: a point is not finite, or the cloud spans more than 2^21 cells of " +
                std::to_string(cell_) + " along an axis");
  }
  origin_ = box->lo;
  std::vector<std::pair<std::uint64_t, int>> keyed(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) keyed[i] = {KeyOf(points[i]), static_cast<int>(i)};
  std::sort(keyed.begin(), keyed.end());  // by cell, then by index: a fixed order
  sorted_.resize(points.size());
  order_.resize(points.size());
  for (std::size_t k = 0; k < keyed.size(); ++k) {
    order_[k] = keyed[k].second;
    sorted_[k] = points[static_cast<std::size_t>(keyed[k].second)];
    if (cells_.empty() || cells_.back().key != keyed[k].first) {
      cells_.push_back({keyed[k].first, static_cast<int>(k), static_cast<int>(k)});
    }
    cells_.back().end = static_cast<int>(k) + 1;
  }
}

std::uint64_t RadiusGrid::KeyOf(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d c = (p - origin_) / cell_;
  return Pack(static_cast<std::int64_t>(c.x()) + kReach, static_cast<std::int64_t>(c.y()) + kReach,
              static_cast<std::int64_t>(c.z()) + kReach);
}

void RadiusGrid::ForEach(const std::function<void(std::size_t, const std::vector<int>&)>& visit) const {
  const double r2 = radius_ * radius_;
  const std::uint64_t mask = (std::uint64_t{1} << kAxisBits) - 1;
  core::ParallelFor(0, static_cast<std::int64_t>(cells_.size()), [&](std::int64_t c) {
    const Cell& cell = cells_[static_cast<std::size_t>(c)];
    const auto x = static_cast<std::int64_t>(cell.key >> (2 * kAxisBits));
    const auto y = static_cast<std::int64_t>((cell.key >> kAxisBits) & mask);
    const auto z = static_cast<std::int64_t>(cell.key & mask);
    // The (x, y) columns about the cell: the points of cells z-2 .. z+2 of a column are one run
    // of the sorted order, since those keys are consecutive.
    struct Run {
      int begin, end;
      double x_lo, x_hi, y_lo, y_hi;  // the column's extent
    };
    thread_local std::vector<Run> runs;
    runs.clear();
    for (std::int64_t dx = -kReach; dx <= kReach; ++dx) {
      for (std::int64_t dy = -kReach; dy <= kReach; ++dy) {
        const std::uint64_t first = Pack(x + dx, y + dy, z - kReach), last = Pack(x + dx, y + dy, z + kReach);
        const auto lo = std::lower_bound(cells_.begin(), cells_.end(), first,
                                         [](const Cell& a, std::uint64_t key) { return a.key < key; });
        auto hi = lo;
        while (hi != cells_.end() && hi->key <= last) ++hi;
        if (lo == hi) continue;
        const double cx = origin_.x() + static_cast<double>(x + dx - kReach) * cell_;
        const double cy = origin_.y() + static_cast<double>(y + dy - kReach) * cell_;
        runs.push_back({lo->begin, (hi - 1)->end, cx, cx + cell_, cy, cy + cell_});
      }
    }
    std::size_t candidates = 0;
    for (const Run& run : runs) candidates += static_cast<std::size_t>(run.end - run.begin);
    thread_local std::vector<int> buffer, neighbours;
    if (buffer.size() < candidates) buffer.resize(candidates);
    for (int k = cell.begin; k < cell.end; ++k) {
      const Eigen::Vector3d& q = sorted_[static_cast<std::size_t>(k)];
      std::size_t n = 0;
      for (const Run& run : runs) {
        // Skip a column wholly farther than the radius in the plane.
        const double ex = std::max({run.x_lo - q.x(), 0.0, q.x() - run.x_hi});
        const double ey = std::max({run.y_lo - q.y(), 0.0, q.y() - run.y_hi});
        if (ex * ex + ey * ey > r2) continue;
        // Branch-free: about a third of the candidates are kept, an unpredictable branch.
        for (int j = run.begin; j < run.end; ++j) {
          const Eigen::Vector3d& other = sorted_[static_cast<std::size_t>(j)];
          const double dx = other.x() - q.x(), dy = other.y() - q.y(), dz = other.z() - q.z();
          buffer[n] = j;
          n += (dx * dx + dy * dy + dz * dz <= r2) ? 1 : 0;
        }
      }
      neighbours.assign(buffer.begin(), buffer.begin() + static_cast<std::ptrdiff_t>(n));
      visit(static_cast<std::size_t>(k), neighbours);
    }
  });
}

}  // namespace tk::geometry
