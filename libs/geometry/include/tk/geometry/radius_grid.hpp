// Every point's neighbours within one fixed radius, for when every point of a cloud is asked at
// the same radius (surface variation, normals over a radius). The points are bucketed in cubic
// cells of half the radius and sorted cell by cell; a point's candidates are the points of the
// 5 x 5 x 5 cells about its own, contiguous runs of the sorted order, so the candidates of a cell
// are read once for all its points and from consecutive memory. On a surface that is about 2
// candidate distances per neighbour found, against a kd-tree walk per point (docs/curvature.md
// has the measured effect on surface variation).
//
// Work in the grid's sorted order: sorted_points()[k] is the point `original_index(k)`; a visit
// gets k and its neighbours as sorted positions, so per-point data the caller permutes once into
// the sorted order is read with the same locality.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <vector>

namespace tk::geometry {

class RadiusGrid {
 public:
  // tk::Error when the radius is not positive or a point is not finite, or the cloud spans more
  // than about 2^21 cells of half the radius along an axis (use PointIndex then).
  RadiusGrid(const std::vector<Eigen::Vector3d>& points, double radius);

  double radius() const { return radius_; }
  std::size_t size() const { return sorted_.size(); }
  const std::vector<Eigen::Vector3d>& sorted_points() const { return sorted_; }
  int original_index(std::size_t k) const { return order_[k]; }
  const std::vector<int>& order() const { return order_; }

  // Calls visit(k, neighbours) for every sorted position k, with the sorted positions of the
  // points within the radius of point k (k itself included), on core::ThreadCount() threads.
  // `visit` must be thread-safe; the neighbours and their order depend on the points only, never
  // on the thread count.
  void ForEach(const std::function<void(std::size_t, const std::vector<int>&)>& visit) const;

  // The whole-cloud check of whether RadiusGrid can index these points at this radius.
  static bool Fits(const std::vector<Eigen::Vector3d>& points, double radius);

 private:
  struct Cell {
    std::uint64_t key;
    int begin, end;  // sorted positions
  };
  std::uint64_t KeyOf(const Eigen::Vector3d& p) const;
  const Cell* Find(std::uint64_t key) const;

  double radius_ = 0, cell_ = 0;
  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> sorted_;
  std::vector<int> order_;
  std::vector<Cell> cells_;  // by key
};

}  // namespace tk::geometry
