// `regiongrow`: planes and feature objects (ducts, pipes) of a roadway cloud ([roadway-twin]
// §2.3-2.4).
//
// Normals and curvature (§2.3.1): PCA of each point's k nearest neighbours (k = 50 by default),
// the normal the eigenvector of the smallest eigenvalue, the curvature its share
// lambda0 / (lambda0 + lambda1 + lambda2) (surface variation, as PCL's NormalEstimation).
//
// The angle threshold (§2.3.1, eq. 7): every point pair (i, j) with j among i's `grow_neighbours`
// nearest has the angle theta_ij between their (unoriented) normals. A candidate threshold tau
// splits the pairs into D1 (theta <= tau) and D2 (theta > tau); H(D) is the Shannon entropy (bits)
// of the normal orientations of the pairs in D (orientation of n_i on a sign-invariant cube-map
// grid of `orientation_bins` x `orientation_bins` cells per face), and
//   H_total(tau) = w1 H(D1) + w2 H(D2),   w_k = |D_k| / (|D1| + |D2|).
// H_total is the conditional entropy of the orientation given the side of tau: it is lowest for
// the tau that best separates the pairs inside planes (few orientations) from those on curved
// objects and edges (orientations everywhere). Candidates are the angles on a 0.05 deg grid from
// `min_angle_deg` to `max_angle_deg`; the minimiser is the growing threshold phi.
//
// Growing (§2.3.2): seeds in increasing curvature; a neighbour j of the current point i joins when
// theta_ij <= phi and becomes a seed in turn when its curvature is at most `max_seed_curvature`
// (PCL's RegionGrowing semantics; the paper's growing is the same with no curvature limit).
// Regions smaller than `min_region_points` are left unlabelled (-1).
//
// Plane merging (on by default; not in the paper): at the LiDAR's 2 cm range noise the k = 50
// normals of a near wall scatter by several degrees, so growing at the entropy threshold breaks
// it into a large region and many small noisy ones, whose normal spread reaches the feature
// entropy, and a duct into strips of nearly one normal each, which do not. After growing, every
// point that lies on a large flat region's plane (within 3 robust sigmas, reached through
// neighbours) joins it, and what is left is grouped into connected objects; the entropy rule is
// applied to those objects. MergeIntoPlanes below.
//
// Region entropy and feature objects: the entropy (bits) of the histogram of the angles between
// each point's normal and the region's principal normal direction (bins of `entropy_bin_deg`);
// a plane's normals all fall in the first bin (H ~ 0), a duct's sweep across (H > 1). Regions
// with H >= `feature_entropy` (0.3, the paper's value) are feature objects.
//
// Surfaces (§2.4): each feature object's points in its PCA frame (a along the largest spread, b
// across, c the depth), c = F(a, b) interpolated on a regular grid of `grid_m` by inverse-distance
// weighting of the 8 nearest points; nodes farther than 1.5 grid steps from every point are
// dropped, each grid cell with four nodes gives two triangles.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "tk/core/progress.hpp"
#include "tk/io/point_cloud.hpp"

namespace tk::fusion {

struct RegionGrowOptions {
  int normal_neighbours = 50;
  int grow_neighbours = 30;
  double angle_deg = 0.0;            // > 0: use this threshold instead of the entropy search
  double min_angle_deg = 0.5;        // entropy search range
  double max_angle_deg = 30.0;
  int orientation_bins = 8;          // per cube-map face
  double max_seed_curvature = 1.0;   // 1 = no limit
  int min_region_points = 50;
  double entropy_bin_deg = 10.0;
  double feature_entropy = 0.3;
  double grid_m = 0.1;
  // Plane merging (after growing): regions of at least `plane_min_points` points with entropy
  // below `feature_entropy` are planes; points within `plane_sigmas` robust sigmas of a plane,
  // reached through neighbours, join it; the rest form objects by connectivity.
  bool merge_planes = true;
  int plane_min_points = 500;
  double plane_sigmas = 3.0;
  double plane_distance_m = 0.05;  // ... or within this distance (2.5 x a 2 cm range noise)
  bool Check(std::string* why) const;
};

struct NormalField {
  std::vector<Eigen::Vector3f> normals;
  std::vector<float> curvature;
  std::vector<int> neighbours;  // k per point (k = max of the two neighbour counts), nearest first
  int k = 0;
};
// Multi-threaded (tk::core::ParallelFor over points).
NormalField EstimateNormals(const std::vector<Eigen::Vector3d>& points, int normal_neighbours, int grow_neighbours);

struct EntropyCurve {
  std::vector<double> threshold_deg;
  std::vector<double> h_total;
  double best_deg = 0.0;
  double best_h = 0.0;
};
EntropyCurve EntropyThreshold(const NormalField& field, const RegionGrowOptions& options);

struct Regions {
  std::vector<int> label;        // per point, -1 unlabelled
  std::vector<int> size;         // per region
  std::vector<double> entropy;   // per region
  std::vector<std::uint8_t> feature;  // per region
};
Regions GrowRegions(const NormalField& field, double angle_deg, const RegionGrowOptions& options);
// Plane merging: the planes among `grown` (see RegionGrowOptions) keep their points and take every
// point within max(plane_sigmas x their robust sigma, plane_distance_m) reached from them through
// the neighbour graph (the robust sigma: 1.4826 x the median distance of their own points to their
// PCA plane; the distance floor because the noise across a wall grows where the rays meet it
// steeply, near the scanner, and the median comes from the far, grazing part); the remaining points form
// objects, the connected components of the neighbour graph among them (at least
// min_region_points), each with its entropy and the feature rule, except that a flat object (90 %
// of its points within plane_distance_m of its PCA plane: a piece of wall cut off from its plane
// by a duct's shadow, whose noisy normals reach the feature entropy) is not a feature. Planes come first in the labels.
Regions MergeIntoPlanes(const std::vector<Eigen::Vector3d>& points, const NormalField& field,
                        const Regions& grown, const RegionGrowOptions& options);
double RegionEntropy(const std::vector<Eigen::Vector3f>& normals, double bin_deg);

// The interpolated surface of one object's points (empty when it has under 10 points).
io::TriangleMesh InterpolateSurface(const std::vector<Eigen::Vector3d>& points, double grid_m);

struct RegionGrowInputs {
  std::filesystem::path cloud;
  // Optional, for the projection of the surfaces onto the photo (all three or none): the
  // photo, its intrinsics and `fuse segment`'s segment.json (the camera pose in the cloud's
  // roadway frame).
  std::filesystem::path image, intrinsics, segment;
};

// Writes regions.ply (input + `region` int, `feature` uchar, `curvature` float, normals),
// entropy.png (H_total against the threshold, the minimum marked), features.ply (the feature
// surfaces as one mesh, face field `object`, vertex colours from the photo when given) and,
// with the photo, projection.png (the surfaces' grid drawn on it).
nlohmann::json RunRegionGrow(const RegionGrowInputs& in, const RegionGrowOptions& options,
                             const std::filesystem::path& output_dir, core::Progress& progress);

}  // namespace tk::fusion
