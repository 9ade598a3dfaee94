// The relief of a set of elements (planar_patches.hpp PlanarPatch::relief_m): the departure from
// their least-squares plane that the two ends of each pair share.
#pragma once

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

namespace tk::rockmass {

// The relief over the pairs (a, b) of `pairs` of positions `at`, about the least-squares plane of
// `nodes`, the distinct positions they join (a patch normal, a mean of noisy element normals, can
// be tilted by a fraction of a degree, which would read as relief across a large patch).
template <typename Position>
double ReliefOf(const std::vector<std::pair<int, int>>& pairs, const std::vector<int>& nodes, const Position& at) {
  if (pairs.empty()) return 0.0;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (int v : nodes) centroid += at(v);
  centroid /= static_cast<double>(nodes.size());
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (int v : nodes) scatter += (at(v) - centroid) * (at(v) - centroid).transpose();
  const Eigen::Vector3d normal = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(scatter).eigenvectors().col(0);
  double sum = 0;
  for (const auto& [a, b] : pairs) sum += (at(a) - centroid).dot(normal) * (at(b) - centroid).dot(normal);
  return std::sqrt(std::max(0.0, sum / static_cast<double>(pairs.size())));
}

// The same, finding the nodes (`nodes` is scratch).
template <typename Position>
double Relief(const std::vector<std::pair<int, int>>& pairs, const Position& at, std::vector<int>* nodes) {
  nodes->clear();
  for (const auto& [a, b] : pairs) nodes->push_back(a), nodes->push_back(b);
  std::sort(nodes->begin(), nodes->end());
  nodes->erase(std::unique(nodes->begin(), nodes->end()), nodes->end());
  return ReliefOf(pairs, *nodes, at);
}

}  // namespace tk::rockmass
