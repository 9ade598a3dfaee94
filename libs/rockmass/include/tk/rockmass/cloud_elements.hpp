// A point cloud as surface elements, so that structplanes and curvature treat a cloud the way they
// treat a mesh: every point becomes one element with a normal (the plane of its neighbourhood:
// robustly, the plane of the majority of the neighbours through the point, or by PCA of all of
// them; oriented consistently), an area (the surface it stands for, from the local spacing) and its neighbours
// (a symmetric k-nearest-neighbour graph, on which planar patches grow as they grow over shared
// edges on a mesh). Area shares P_j and flatness-class shares then mean the same as on a mesh:
// parts of the surface, not point counts.
//
// Area of a point: the occupied surface 4 pi sqrt(l1 l2) of its 16 nearest points and itself (l1,
// l2 the in-plane eigenvalues of their covariance; exactly pi r^2 for a full disc of radius r,
// 1.06 times the area of a half disc at an edge) divided by their count. A fixed count keeps the
// estimate's small-sample bias the same at every density, so shares do not depend on it.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "tk/rockmass/mesh_measures.hpp"

namespace tk::rockmass {

enum class NormalOrientation {
  kAwayFromRock,  // along the out direction (given, else the mean of the unoriented normals
                  // flipped to agree with their majority): a face seen from the tunnel
  kViewpoint,     // towards a sensor position
  kMst,           // propagated over a minimum spanning tree of the neighbour graph (weights
                  // 1 - |n_i . n_j|) from the point farthest along the out direction
};
const char* NormalOrientationName(NormalOrientation o);
NormalOrientation NormalOrientationFromName(const std::string& name);  // throws tk::UsageError

enum class NormalEstimator {
  kPca,     // PCA of the whole neighbourhood: tilts within a radius of every edge
  kRobust,  // the plane of the majority of the neighbourhood through the point (local_plane.hpp)
};
const char* NormalEstimatorName(NormalEstimator e);
NormalEstimator NormalEstimatorFromName(const std::string& name);  // throws tk::UsageError

struct CloudElementOptions {
  // Normal neighbourhood: k nearest points when k > 0, else the points within radius_m; radius_m 0
  // takes kRobustRadiusSpacings (kRobust) or kDefaultRadiusSpacings (kPca) times the measured
  // point spacing.
  double radius_m = 0.0;
  int k = 0;
  NormalEstimator estimator = NormalEstimator::kRobust;
  int robust_trials = 64;  // kRobust: random triplets tried per point
  std::uint64_t seed = 1;  // kRobust: the triplets of point i come from Rng::ForStream(seed, i)
  NormalOrientation orientation = NormalOrientation::kAwayFromRock;
  Eigen::Vector3d viewpoint = Eigen::Vector3d::Zero();     // kViewpoint
  Eigen::Vector3d out_direction = Eigen::Vector3d::Zero(); // kAwayFromRock / kMst; zero: estimated
  int graph_k = 8;  // neighbours per point in the patch-growing graph

  bool Check(std::string* why) const;
};
// The default PCA radius in point spacings (~10 neighbours): on the scanned synth face (2-5 mm
// noise, 2.3 cm spacing) 3 spacings rounded the joint rims so much that the 80/340 set merged
// into the fresh fracture; 1.75 keeps it.
inline constexpr double kDefaultRadiusSpacings = 1.75;
// The default radius of the robust normals (~30 neighbours): they do not tilt at the rims, so a
// wider neighbourhood only lowers their noise; on the scanned synth face 2.5 spacings needed a
// patch angle of 16 deg, which pulled 80/340 towards the fracture on two of six scans.
inline constexpr double kRobustRadiusSpacings = 3.0;

struct CloudElements {
  // Per point, as per face of a mesh: face_normals (unit, oriented), face_areas (m^2),
  // face_centroids (the points), total_area. Vertex fields stay empty.
  MeshMeasures measures;
  std::vector<std::vector<int>> neighbours;  // symmetric graph (graph_k nearest, both ways)
  std::vector<double> surface_variation;     // l0 / (l0 + l1 + l2) of the neighbourhood
  std::vector<int> neighbourhood_size;       // points in each normal neighbourhood (self included)
  double spacing_m = 0;                      // median sqrt(pi d8^2 / 8), d8: 8th neighbour distance
  double radius_m = 0;                       // PCA radius used (0 with k)
  int k = 0;                                 // k used (0 with a radius)
  double noise_m = 0;                        // median sqrt(l0): residual of the local planes
  // Angular uncertainty of the normals, sqrt(l0 / N (1/l1 + 1/l2)) of each fitted plane: its
  // lower quartile with kPca (rims tilted by the edges fill the upper part), its 90th percentile
  // with kRobust (the noisiest plane surface, which a patch must still grow over).
  double normal_noise_deg = 0;
  std::size_t duplicates = 0;                // points at the position of an earlier point
  std::vector<std::string> warnings;
};

// Throws tk::Error naming `source` for fewer than 10 distinct points, NaN or infinite
// coordinates, and a cloud whose points all lie on a line. Duplicate points are kept but count
// for one (the first carries the area, the others get area 0) and are reported.
CloudElements ComputeCloudElements(const std::vector<Eigen::Vector3d>& points,
                                   const CloudElementOptions& options, const std::string& source);

// The patch angle to use when none is given: three times the angular noise of the elements'
// normals, at least 5 deg and at most 20 deg.
double DefaultPatchAngleDeg(double normal_noise_deg);

}  // namespace tk::rockmass
