// Planar patches of a mesh: connected faces that lie in one plane within tolerances, grown by
// region growing over shared edges (as CloudCompare's qFacets and DSE segment a rock face into
// facets before clustering). structplanes clusters patches, not single triangles, by default: a
// joint surface is a large planar patch, while the rough fresh fracture and meshing staircases
// break into small ones that fall below `min_area_m2` and are labelled noise. Deterministic: seeds
// are taken in face order.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "tk/io/point_cloud.hpp"
#include "tk/rockmass/mesh_measures.hpp"

namespace tk::rockmass {

struct PlanarPatchOptions {
  double max_angle_deg = 5.0;    // a face joins when its normal is this close to the patch normal
  double max_distance_m = 0.01;  // ... and its centroid this close to the patch plane
  double min_area_m2 = 0.01;     // smaller patches are not structural planes
  // After growing, elements left outside every kept patch join the neighbouring patch they lie
  // on (within max_distance_m of its plane through their neighbour in it, whatever their normal),
  // ring by ring, this many rings (0 = none). A cloud's PCA normals tilt within a neighbourhood
  // radius of every edge, so its rims fail the angle test though their points lie on the plane.
  // The rims count in the patch's area (and so in its set's share and clustering weight); the
  // patch normal and its set's mean orientation come from the grown parts only
  // (grown_area_m2).
  int rim_rings = 0;
  bool Check(std::string* why) const;
};

struct PlanarPatch {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // area-weighted, unit (winding sign)
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  double area_m2 = 0;
  double grown_area_m2 = 0;  // of the grown part (area_m2 less the rims that joined)
  // The patch's departure from its plane that neighbours share: sqrt of the mean product of the
  // distances of the two ends of each edge inside the patch from the least-squares plane of the
  // ends (a mesh: its vertices over the edges of its faces; other elements: their centroids over
  // the neighbour graph), 0 when that mean is negative. Independent noise cancels out of it, a
  // curved or rough surface does not: on `synth face` at 2-5 mm of noise the joint patches have
  // at most 2.4 mm (95 % of their area under 1.3 mm), the fresh fracture's patches a median of
  // 2.8-4.9 mm.
  double relief_m = 0;
  std::vector<int> faces;
};

struct PlanarPatches {
  std::vector<int> face_patch;       // per face: index into patches, or -1 (in a small patch)
  std::vector<PlanarPatch> patches;  // only those of at least min_area_m2, in seed order
  double small_patch_area_m2 = 0;    // area left in patches below the minimum
};

PlanarPatches GrowPlanarPatches(const io::TriangleMesh& mesh, const MeshMeasures& measures,
                                const PlanarPatchOptions& options);
// Faces sharing an edge with each face.
std::vector<std::vector<int>> FaceNeighbours(const io::TriangleMesh& mesh);
// The same growth over any elements (the face_* fields of `measures`, one per element) and a given
// neighbour graph (a point cloud's, cloud_elements.hpp). With `unsigned_normals` an element joins
// when its normal or the opposite one is close to the patch normal (PCA normals of a plane seen
// edge-on may point either way).
PlanarPatches GrowPlanarPatches(const std::vector<std::vector<int>>& neighbours, const MeshMeasures& measures,
                                const PlanarPatchOptions& options, bool unsigned_normals);

}  // namespace tk::rockmass
