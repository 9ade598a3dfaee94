// The face of a FaceScene as the boundary of the rock solid: the zero set of FaceModel::Phi on a
// regular 3D grid, meshed by marching tetrahedra (docs/synth.md "face", "Face mesh"). Internal to
// tk_synth; face_scene.cpp adds the walls, fields and traces.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

#include "face_model.hpp"
#include "tk/core/progress.hpp"

namespace tk::synth::detail {

// The face grid: columns (a_min + i step, h_min + j step), i < na, j < nh; `column_active` (na *
// nh, row j first) marks the columns inside the (dilated) contour; only cubes whose four columns
// are active are meshed.
struct FaceGrid {
  double a_min = 0.0, h_min = 0.0, step = 0.0;
  int na = 0, nh = 0;
  std::vector<char> column_active;
};

struct FaceSurfaceMesh {
  std::vector<Eigen::Vector3d> positions;
  std::vector<Eigen::Vector3i> faces;  // oriented out of the rock (normal into the air)
  std::vector<int> face_set;           // 1..K on a joint plane, -1 elsewhere (kSetFaceOther)
  std::vector<double> curvature;       // per vertex, signed mean curvature (1/m)
  std::vector<float> vertex_open;      // 1 next to pulled-out blocks
  std::vector<std::array<std::int64_t, kMaxSets>> vertex_cell;  // block behind each vertex
  std::vector<std::int64_t> vertex_term;  // the FaceModel::Phi term that is zero at each vertex
};

// Collects the pulled-out blocks reachable from the fracture surface (the blocks the ray march
// of FaceModel::Surface passes from the grid columns) into `pulled_blocks` (sorted CellHash
// values), makes `model` use them (so it must not outlive the vector), and meshes the solid.
FaceSurfaceMesh MeshFaceSolid(FaceModel& model, const TunnelFrame& frame, const FaceGrid& grid,
                              std::vector<std::uint64_t>* pulled_blocks,
                              tk::core::Progress& progress);

}  // namespace tk::synth::detail
