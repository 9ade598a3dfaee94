// Centroid and principal axes of a set of 3D points (eigen-decomposition of the scatter matrix),
// the plane fit and local frame used wherever a set of points is treated as a plane.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace tk::geometry {

struct PrincipalAxes {
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  // Unit axes as columns, by increasing spread: col(0) is the best-fit plane's normal, col(2)
  // the direction of largest spread.
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();
};

// Of all `points` (at least one).
PrincipalAxes ComputePrincipalAxes(const std::vector<Eigen::Vector3d>& points);
// Of points[i] for i in `indices` (at least one), without copying them out.
PrincipalAxes ComputePrincipalAxes(const std::vector<Eigen::Vector3d>& points, const std::vector<int>& indices);

}  // namespace tk::geometry
