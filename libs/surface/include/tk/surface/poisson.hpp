// Screened Poisson surface reconstruction of an oriented point cloud ([poisson],
// [screened-poisson]).
//
// The indicator function chi of the solid is written as a sum of degree-2 (tri-quadratic)
// B-splines over an adaptive octree of the bounding cube (scaled by `scale` about the cloud's
// centre): at every depth d the nodes are the cells within a few cells of a sample's cell, so
// the octree is complete down to its finest depth around the samples only. The finest depth is
// `depth` or less: the deepest depth at which a sample's normal is splatted (below), rounded up,
// so the tree stops where the samples are too sparse for `depth` (PoissonRecon's tree stops
// refining where no splatted normal reaches). chi minimises
//   int |grad chi - V|^2 + alpha * 2^d * (Area / N) * sum_s chi(p_s)^2            ([screened-poisson] eq. 3)
// where V is the normal field splatted from the samples at an adaptive depth chosen from the
// sampling density so that about `samples_per_node` samples fall in a node ([poisson] §4.3), and the
// screening term (weight `point_weight` = alpha, scaled by 2^d at depth d as in [screened-poisson] §4)
// pulls chi to zero at the samples. The system is solved coarse to fine (cascadic multigrid):
// at each depth a conjugate-gradient solve for the correction given all coarser depths.
// The surface is the level set chi = mean of chi over the samples, extracted by marching cubes on
// the cells of the finest depth that the surface crosses (followed from the samples' cells, so
// the surface away from the data is extracted at the finest depth too), each vertex at the exact
// crossing on its edge (chi is one quadratic there), with vertices shared by global edge ids: the mesh is closed and an oriented 2-manifold unless it meets the bounding
// cube. Each vertex carries `density`, the sampling-density estimate there in samples per unit
// area of the input (e.g. points per m^2): the samples splatted with quadratic B-splines at the
// kernel depth (depth - 2) and evaluated at the vertex, so it is independent of the depth and
// falls to 0 a few kernel cells away from the data. Trimming compares against it.
//
// Coordinates: the input's local frame; the mesh is in the same frame. Deterministic for any
// thread count (reductions in a fixed order). Throws tk::Error on unusable input (fewer than 4
// samples, a degenerate bounding box, non-finite values).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "tk/core/progress.hpp"
#include "tk/io/point_cloud.hpp"

namespace tk::surface {

enum class BoundaryType : std::uint8_t {
  kNeumann,    // d chi / dn = 0 on the cube (even-reflected basis): PoissonRecon's default
  kDirichlet,  // chi = 0 on the cube (odd-reflected basis)
  kFree,       // no condition: unreflected functions overlapping the cube, integrals over space
};
const char* BoundaryTypeName(BoundaryType type);
BoundaryType BoundaryTypeFromName(const std::string& name);  // throws tk::UsageError

struct PoissonOptions {
  int depth = 8;                  // finest octree depth, at most: the cube is split in 2^depth
                                  // cells, or fewer where the samples are too sparse (see above)
  double samples_per_node = 1.5;  // splat depth so that about this many samples fall in a node
  double point_weight = 4.0;      // alpha of the screening term (0 = unscreened Poisson)
  BoundaryType boundary = BoundaryType::kNeumann;
  double scale = 1.1;             // bounding cube side / largest extent of the cloud
  int max_iterations = 60;        // conjugate-gradient iterations per depth, at most
  double tolerance = 1e-3;        // stop a depth when |residual| <= tolerance * |rhs|

  bool Check(std::string* why) const;
};

struct PoissonLevelStats {
  int depth = 0;
  std::size_t nodes = 0;          // octree nodes (unknowns) at this depth
  std::size_t splats = 0;         // samples whose normal was splatted (partly) at this depth
  int iterations = 0;
  double initial_residual = 0;    // |rhs| of the correction at this depth
  double final_residual = 0;
};

struct MeshCheck {
  bool watertight = false;  // every edge in exactly two faces
  bool manifold = false;    // every edge in at most two faces, consistently oriented, and the
                            // faces around every vertex form one fan
  std::int64_t euler_characteristic = 0;  // V - E + F (2 for a sphere)
  std::size_t components = 0;
  std::size_t boundary_edges = 0;
  std::size_t nonmanifold_edges = 0;
};
MeshCheck CheckMesh(const io::TriangleMesh& mesh);

struct PoissonResult {
  io::TriangleMesh mesh;  // vertices with a `density` field (float)
  double iso_value = 0;
  double cube_side = 0;                   // in input units
  Eigen::Vector3d cube_min = Eigen::Vector3d::Zero();
  int depth = 0;                          // finest depth used: --depth or less (see above)
  double finest_cell = 0;                 // cube_side / 2^depth
  int kernel_depth = 0;
  double sample_density_median = 0;       // the density at the samples, median (per unit area)
  std::vector<PoissonLevelStats> levels;
  double seconds_setup = 0, seconds_solve = 0, seconds_extract = 0;
};

// points and unit normals (outward) in the same frame, the same length.
PoissonResult ReconstructPoisson(const std::vector<Eigen::Vector3d>& points,
                                 const std::vector<Eigen::Vector3f>& normals,
                                 const PoissonOptions& options, core::Progress* progress);

struct TrimOptions {
  double min_density = 0;       // faces with a vertex of density below this are removed
  double min_island_ratio = 0;  // then connected parts with less area than this share of the
                                // largest part are removed (0 keeps all)
};
struct TrimStats {
  std::size_t faces_removed_density = 0;
  std::size_t faces_removed_islands = 0;
  std::size_t components_kept = 0;
};
// Removes faces as described and the vertices no face uses any more; keeps the order of the rest.
TrimStats TrimMesh(const TrimOptions& options, io::TriangleMesh* mesh);

}  // namespace tk::surface
