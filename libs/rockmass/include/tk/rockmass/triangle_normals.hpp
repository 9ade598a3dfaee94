// Triangle normals for structplanes' triangles path (--elements triangles) on a noisy mesh: the
// normal noise the mesh shows and, where it is high, each triangle's normal averaged over a
// neighbourhood wide enough to bring it down (docs/structplanes.md "Noisy triangles").
#pragma once

#include <Eigen/Core>
#include <vector>

#include "tk/io/point_cloud.hpp"
#include "tk/rockmass/mesh_measures.hpp"

namespace tk::rockmass {

// The normal noise of a mesh [deg]: the area-weighted median angle between a face's normal and
// the area-weighted mean normal of the faces sharing an edge with it (faces of zero area left
// out; 0 when no face has a neighbour). `neighbours`: FaceNeighbours(mesh).
double TriangleNormalNoiseDeg(const MeshMeasures& measures,
                              const std::vector<std::vector<int>>& neighbours);

// The radius [m] of the neighbourhood over which averaging `noise_deg` triangles of
// `mean_face_area_m2` brings the noise down to `target_deg` (as 1 / sqrt of the faces averaged):
// 0 when fewer than two faces would be averaged.
double NormalSmoothingRadius(double noise_deg, double mean_face_area_m2, double target_deg);

// Per face: the area-weighted mean normal of the faces reached from it over shared edges whose
// centroids lie within `radius_m` of its own (each signed to agree with the face's own normal);
// a face of zero area keeps its normal.
std::vector<Eigen::Vector3d> SmoothedFaceNormals(const MeshMeasures& measures,
                                                 const std::vector<std::vector<int>>& neighbours,
                                                 double radius_m);

}  // namespace tk::rockmass
