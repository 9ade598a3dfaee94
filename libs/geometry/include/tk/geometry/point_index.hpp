// A kd-tree over 3D points for radius and k-nearest searches (nanoflann inside, hidden here).
// The points are referenced, not copied: they must outlive the index and stay unchanged.
// Searches are const and thread-safe.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <vector>

namespace tk::geometry {

class PointIndex {
 public:
  explicit PointIndex(const std::vector<Eigen::Vector3d>& points);
  ~PointIndex();
  PointIndex(const PointIndex&) = delete;
  PointIndex& operator=(const PointIndex&) = delete;

  enum class Order { kByDistance, kAny };
  // Indices of the points within `radius` of `query` (the query point itself included when it is
  // one of the points), in increasing distance (or in no particular order with Order::kAny,
  // which skips the sort). Replaces the contents of `indices`.
  void Radius(const Eigen::Vector3d& query, double radius, std::vector<int>* indices,
              Order order = Order::kByDistance) const;
  // The k nearest points (fewer when there are fewer points), nearest first, with squared
  // distances.
  void Nearest(const Eigen::Vector3d& query, int k, std::vector<int>* indices,
               std::vector<double>* squared_distances) const;

  std::size_t size() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tk::geometry
