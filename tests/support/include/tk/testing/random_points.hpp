// Uniform random points in the cube [-1, 1]^3, the same for a given seed (header-only: the tests
// that include it bring Eigen).
#pragma once

#include <Eigen/Core>
#include <random>
#include <vector>

namespace tk::testing {

inline std::vector<Eigen::Vector3d> RandomPointsInCube(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Eigen::Vector3d> p(static_cast<std::size_t>(n));
  for (auto& q : p) q = Eigen::Vector3d(u(rng), u(rng), u(rng));
  return p;
}

}  // namespace tk::testing
