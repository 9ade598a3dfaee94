// Analytic meshes for the rock-mass tests: shapes whose curvature and areas are known.
#pragma once

#include "tk/io/point_cloud.hpp"

namespace tk::rockmass::testing {

// Icosphere of radius r, outward normals, subdivided `levels` times (20 * 4^levels faces).
io::TriangleMesh Icosphere(double radius, int levels);
// Open cylinder around z of radius r and height h, outward normals.
io::TriangleMesh Cylinder(double radius, double height, int around, int along);
// Grid of n x n squares (two triangles each) of side `size` in the plane z = 0, normals +z.
io::TriangleMesh PlaneGrid(double size, int n);

}  // namespace tk::rockmass::testing
