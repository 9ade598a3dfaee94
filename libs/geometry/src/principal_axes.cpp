#include "tk/geometry/principal_axes.hpp"

#include <Eigen/Eigenvalues>

namespace tk::geometry {
namespace {

template <typename PointAt>
PrincipalAxes Compute(std::size_t count, PointAt point_at) {
  PrincipalAxes out;
  for (std::size_t k = 0; k < count; ++k) out.centroid += point_at(k);
  out.centroid /= static_cast<double>(count);
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (std::size_t k = 0; k < count; ++k) {
    const Eigen::Vector3d q = point_at(k) - out.centroid;
    scatter += q * q.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(scatter);
  out.axes = solver.eigenvectors();
  return out;
}

}  // namespace

PrincipalAxes ComputePrincipalAxes(const std::vector<Eigen::Vector3d>& points) {
  return Compute(points.size(), [&](std::size_t k) -> const Eigen::Vector3d& { return points[k]; });
}

PrincipalAxes ComputePrincipalAxes(const std::vector<Eigen::Vector3d>& points, const std::vector<int>& indices) {
  return Compute(indices.size(),
                 [&](std::size_t k) -> const Eigen::Vector3d& { return points[static_cast<std::size_t>(indices[k])]; });
}

}  // namespace tk::geometry
