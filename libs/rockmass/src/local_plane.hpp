// The plane of a point's neighbourhood, for the normals of cloud elements (cloud_elements.cpp):
// by PCA of all the neighbours, or robustly, by the plane that fits the majority of them and
// passes through the point, so that a point near an edge gets the normal of its own side.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "tk/core/random.hpp"

namespace tk::rockmass {

struct LocalPlane {
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();       // unit, unsigned; zero: no plane
  Eigen::Vector3d eigenvalues = Eigen::Vector3d::Zero();  // of the fitted points' covariance, increasing
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();       // the fitted points' mean
  int fitted = 0;                                         // points the plane was fitted to
};

// PCA of points[idx]: the normal is the eigenvector of the smallest eigenvalue. No plane (zero
// normal) for fewer than 3 points or points on a line.
LocalPlane PcaPlane(const Eigen::Vector3d* points, const std::vector<int>& idx);

// The one-sided plane of the neighbourhood points[idx] of `query` (one of them). Candidate planes
// (the PCA plane and planes through `trials` random triplets, as in [ransac]) are scored by the
// median squared residual of the neighbours ([lmeds]), so the plane of the majority of the
// neighbours wins: at an edge the side the point lies on, as the vote of [hough-normals] picks
// it. A candidate must pass within 2.5 robust standard deviations of the query point. The winner
// is refitted by PCA to its inliers (residual within 2.5 robust standard deviations), twice, so on
// a plane the normal is about as precise as PCA's. Where PCA of all the neighbours tilts towards
// the other side of an edge, this keeps the point's own side. Within about one point spacing of
// the edge the sides hold as many neighbours each and either may win. Falls back to `pca` for
// fewer than 8 neighbours or when no candidate qualifies. `pca` is PcaPlane(points, idx), which the
// caller has already computed.
LocalPlane RobustPlane(const Eigen::Vector3d* points, const std::vector<int>& idx, const Eigen::Vector3d& query,
                       const LocalPlane& pca, int trials, core::Rng& rng);

}  // namespace tk::rockmass
