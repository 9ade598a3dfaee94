// The nearest point of a set of triangles to a query point: exact point-to-triangle distances
// over the triangles a kd-tree of their centres says can be nearest.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <vector>

namespace tk::geometry {

// Nearest point of triangle abc to p (Ericson, Real-Time Collision Detection, 2005, 5.1.5).
Eigen::Vector3d NearestOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                  const Eigen::Vector3d& b, const Eigen::Vector3d& c);

class NearestOnTriangles {
 public:
  // Copies the triangles (vertex indices into `vertices`); at least one is needed.
  NearestOnTriangles(const std::vector<Eigen::Vector3d>& vertices,
                     const std::vector<Eigen::Vector3i>& triangles);
  ~NearestOnTriangles();
  NearestOnTriangles(const NearestOnTriangles&) = delete;
  NearestOnTriangles& operator=(const NearestOnTriangles&) = delete;

  // The nearest point on any triangle; thread-safe.
  Eigen::Vector3d Nearest(const Eigen::Vector3d& point) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tk::geometry
