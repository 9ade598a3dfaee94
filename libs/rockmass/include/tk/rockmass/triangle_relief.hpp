// The relief of each triangle's neighbourhood: what PlanarPatch::relief_m (planar_patches.hpp) is
// for a patch, for the triangles that structplanes clusters one by one (--elements triangles).
#pragma once

#include <vector>

#include "tk/io/point_cloud.hpp"
#include "tk/rockmass/mesh_measures.hpp"

namespace tk::rockmass {

// Per face: the relief of the faces reached from it over shared edges whose centroids lie within
// `radius_m` of its own (the departure from their least-squares plane that the two vertices of
// each of their edges share; 0 for a face of zero area). `neighbours`: FaceNeighbours(mesh).
std::vector<double> TriangleReliefs(const io::TriangleMesh& mesh, const MeshMeasures& measures,
                                    const std::vector<std::vector<int>>& neighbours, double radius_m);

}  // namespace tk::rockmass
