// A CPU z-buffer rasterizer for triangle meshes whose vertices are already projected (through a
// camera model with its lens distortion) to pixels.
//
// Pixel convention: tunnelkit's (COLMAP's): pixel (i, j) covers [i, i+1] x [j, j+1] and is sampled
// at its centre (i + 0.5, j + 0.5). Each triangle is a straight-edged triangle between its
// projected vertices, so a mesh vertex lands exactly on the pixel position the camera model
// gives for it; inside a triangle the barycentric weights are perspective-corrected with the
// vertex depths. For meshes whose triangles span a few pixels the difference between this and
// the exact (curved) image of a triangle under distortion is far below a pixel.
//
// Determinism: triangles are binned into bands of rows, bands are rasterized in parallel
// (tk::core::ParallelFor) and within a band triangles are visited in index order; a pixel keeps
// the nearest depth, ties going to the lower triangle index. The result does not depend on the
// thread count.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace tk::synth {

struct ProjectedVertex {
  double x = 0.0, y = 0.0;  // pixel (COLMAP convention)
  double depth = 0.0;       // camera z (> 0 in front of the camera)
  bool valid = false;       // false: behind the camera or outside the lens' valid field
};

struct VisibilityBuffer {
  int width = 0, height = 0;
  std::vector<std::int32_t> triangle;  // per pixel, row-major; -1 = nothing drawn
  std::vector<float> w1, w2;           // perspective-correct weights of vertices 1 and 2
  std::vector<float> depth;            // camera z

  std::size_t Index(int x, int y) const { return static_cast<std::size_t>(y) * width + x; }
};

// Triangles with an invalid vertex are skipped (callers make the valid field wide enough that
// such triangles lie outside the image).
VisibilityBuffer Rasterize(const std::vector<ProjectedVertex>& vertices,
                           const std::vector<Eigen::Vector3i>& triangles, int width, int height);

}  // namespace tk::synth
