// Discontinuity (joint) sets of a face mesh, [face-blasting] §3.2.1 eq. 3-4: every facet is a small
// structural-plane element; facet poles in the level frame are clustered on the sphere
// (sphere_clustering.hpp) and each set is described by its Fisher mean orientation, spread, area
// proportion P_j = A_j / A (eq. 3), where on the face it concentrates, and its overlap ratio with
// the high-curvature region O_j = area(C_j n H) / area(C_j) (eq. 4; the standard form, since the
// paper's formula was lost in extraction).
//
// By default faces are first grouped into planar patches and the patches are clustered (weighted
// by area); faces in patches below the minimum size are noise. Facet normals are oriented out of
// the rock: towards `out_direction_model` when given, else
// towards the area-weighted mean normal of the mesh (the face looks at the tunnel).
// Face zones: seen from the tunnel, the face is cut into four equal horizontal bands (upper,
// middle_upper, middle, lower) and three vertical ones (left, centre, right) over the extent of
// the facet centroids.
#pragma once

#include <Eigen/Core>
#include <array>
#include <limits>
#include <string>
#include <vector>

#include "tk/core/random.hpp"
#include "tk/io/point_cloud.hpp"
#include "tk/rockmass/cloud_elements.hpp"
#include "tk/rockmass/mesh_measures.hpp"
#include "tk/rockmass/planar_patches.hpp"
#include "tk/geometry/orientation.hpp"
#include "tk/rockmass/sphere_clustering.hpp"

namespace tk::rockmass {

using geometry::LevelFrame;
using geometry::Orientation;

// What is clustered: planar patches (default; see planar_patches.hpp) or every triangle on its
// own (the paper's "each triangular element is a microstructural plane unit").
enum class PlaneElements { kPatches, kTriangles };

struct StructPlaneOptions {
  PlaneElements elements = PlaneElements::kPatches;
  PlanarPatchOptions patches;
  SphereClusterOptions clustering;
  Eigen::Vector3d out_direction_model = Eigen::Vector3d::Zero();  // zero: the mean normal
  bool Check(std::string* why) const { return clustering.Check(why) && patches.Check(why); }
};

inline constexpr std::array<const char*, 4> kVerticalZones = {"upper", "middle_upper", "middle",
                                                              "lower"};
inline constexpr std::array<const char*, 3> kHorizontalZones = {"left", "centre", "right"};

struct DiscontinuitySet {
  int id = 0;
  Orientation mean;             // of the pole (upward normal) in the level frame
  double fisher_k = 0, cone63_deg = 0, rms_angle_deg = 0;
  double area_m2 = 0;
  double area_share = 0;        // eq. 3, of the whole mesh area
  std::size_t facets = 0;
  std::size_t patches = 0;      // planar patches in the set (0 when clustering triangles)
  Eigen::Vector3d centroid_model = Eigen::Vector3d::Zero();  // area-weighted, mesh coordinates
  double centroid_right = 0, centroid_up = 0;  // 0..1 across the face, seen from the tunnel
  std::array<double, 4> vertical_share{};      // share of the set's area per band
  std::array<double, 3> horizontal_share{};
  std::string vertical_zone, horizontal_zone;  // the band holding the centroid
  double overlap_ratio = std::numeric_limits<double>::quiet_NaN();  // eq. 4, NaN without a mask
  // Angle between the set's pole and the out direction of the face (the face normal): a set
  // within kFaceParallelDeg of it is parallel to the excavation face, most likely the fresh
  // fracture surface of the last blast rather than a joint set.
  double face_angle_deg = 90.0;
  bool face_parallel = false;
};
inline constexpr double kFaceParallelDeg = 15.0;

struct StructPlanesResult {
  std::vector<int> face_set;                // set id per face, -1 for noise / degenerate
  std::vector<Orientation> face_orientation;
  std::vector<DiscontinuitySet> sets;       // by decreasing area
  double total_area_m2 = 0;
  double noise_area_share = 0;
  // Of noise_area_share, the area within the noise angle of a set that the clustering's uniform
  // background took (sphere_clustering.hpp SphereClustering::background_share).
  double background_area_share = 0;
  std::size_t patches = 0;                  // planar patches clustered (0 for triangles)
  double small_patch_area_share = 0;        // area in patches below the minimum size
  Eigen::Vector3d out_direction_model = Eigen::Vector3d::Zero();
  int iterations = 0;
  int likelihood_rounds = 0;  // sphere_clustering.hpp SphereClustering::likelihood_rounds
  // Triangles of a mesh: the normal noise measured (triangle_normals.hpp) and the radius of the
  // neighbourhood their normals were averaged over before clustering (0: their own normals).
  double triangle_normal_noise_deg = 0;
  double normal_smoothing_radius_m = 0;
};

// `high_mask`: per-face 1 for the high-curvature region (from `curvature`), or null.
// Throws tk::Error for a mesh without faces of positive area.
StructPlanesResult AnalyseDiscontinuities(const io::TriangleMesh& mesh,
                                          const MeshMeasures& measures, const LevelFrame& frame,
                                          const StructPlaneOptions& options,
                                          const std::vector<unsigned char>* high_mask,
                                          core::Rng& rng);

// The same on a point cloud's elements (cloud_elements.hpp): every point is a facet with its PCA
// normal and its area; patches grow on the neighbour graph. `high_mask`: per point.
StructPlanesResult AnalyseDiscontinuities(const CloudElements& cloud, const LevelFrame& frame,
                                          const StructPlaneOptions& options,
                                          const std::vector<unsigned char>* high_mask,
                                          core::Rng& rng);

// Figure 10 colouring: hue = dip direction, saturation = dip / 90, value = 1.
std::array<unsigned char, 3> OrientationColour(const Orientation& orientation);

}  // namespace tk::rockmass
