// Per-face and per-vertex measures of a triangle mesh that the rock-mass indices share: face
// normals and areas, vertex areas, vertex normals, one-ring neighbours and boundary vertices.
// Units follow the mesh (metres). Degenerate faces (zero area) get a zero normal and area and are
// counted in `degenerate_faces`; they never produce NaN.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "tk/io/point_cloud.hpp"

namespace tk::rockmass {

struct MeshMeasures {
  std::vector<Eigen::Vector3d> face_normals;    // unit, by winding (counter-clockwise = outside)
  std::vector<double> face_areas;               // m^2
  std::vector<Eigen::Vector3d> face_centroids;  // local frame of the mesh
  std::vector<double> vertex_areas;             // one third of the adjacent face areas, m^2
  std::vector<Eigen::Vector3d> vertex_normals;  // area-weighted mean of adjacent face normals
  std::vector<std::vector<int>> vertex_faces;   // faces around each vertex
  std::vector<bool> boundary_vertices;          // on an edge used by one face only
  std::size_t degenerate_faces = 0;
  std::size_t nonmanifold_edges = 0;            // edges used by more than two faces
  std::size_t unreferenced_vertices = 0;
  double total_area = 0.0;
};

MeshMeasures ComputeMeshMeasures(const io::TriangleMesh& mesh);

// The face as an engineer stands in front of it, looking from the tunnel: `out` points from the
// rock towards the viewer, `right` = level up x out, `up` = out x right (level up made normal to
// out). All three are unit vectors in mesh coordinates.
struct FaceAxes {
  Eigen::Vector3d out, right, up;
};

// `out_hint` zero: the area-weighted mean face normal. Throws tk::Error when the mesh has no area
// to orient by. A horizontal face (floor, roof) gets an arbitrary but fixed `right`.
FaceAxes FaceAxesSeenFromTunnel(const MeshMeasures& measures, const Eigen::Vector3d& level_up,
                                const Eigen::Vector3d& out_hint = Eigen::Vector3d::Zero());

}  // namespace tk::rockmass
