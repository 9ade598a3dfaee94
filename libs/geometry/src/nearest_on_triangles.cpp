#include "tk/geometry/nearest_on_triangles.hpp"

#include <algorithm>

#include "tk/core/error.hpp"
#include "tk/geometry/point_index.hpp"

namespace tk::geometry {

Eigen::Vector3d NearestOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                  const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + (d1 / (d1 - d3)) * ab;
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + (d2 / (d2 - d6)) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  }
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

struct NearestOnTriangles::Impl {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Eigen::Vector3i> triangles;
  double max_radius = 0.0;  // of a triangle's vertices around its centre
  std::unique_ptr<PointIndex> index;

  Eigen::Vector3d On(const Eigen::Vector3d& p, int t) const {
    const Eigen::Vector3i& f = triangles[static_cast<std::size_t>(t)];
    return NearestOnTriangle(p, vertices[static_cast<std::size_t>(f[0])],
                             vertices[static_cast<std::size_t>(f[1])],
                             vertices[static_cast<std::size_t>(f[2])]);
  }
};

NearestOnTriangles::NearestOnTriangles(const std::vector<Eigen::Vector3d>& vertices,
                                       const std::vector<Eigen::Vector3i>& triangles)
    : impl_(std::make_unique<Impl>()) {
  if (triangles.empty()) throw Error("nearest point on triangles: there are no triangles");
  impl_->vertices = vertices;
  impl_->triangles = triangles;
  std::vector<Eigen::Vector3d> centres;
  centres.reserve(triangles.size());
  for (const Eigen::Vector3i& f : triangles) {
    const Eigen::Vector3d c = (vertices[static_cast<std::size_t>(f[0])] +
                               vertices[static_cast<std::size_t>(f[1])] +
                               vertices[static_cast<std::size_t>(f[2])]) /
                              3.0;
    centres.push_back(c);
    for (int k = 0; k < 3; ++k) {
      impl_->max_radius =
          std::max(impl_->max_radius, (vertices[static_cast<std::size_t>(f[k])] - c).norm());
    }
  }
  impl_->index = std::make_unique<PointIndex>(std::move(centres));
}

NearestOnTriangles::~NearestOnTriangles() = default;

Eigen::Vector3d NearestOnTriangles::Nearest(const Eigen::Vector3d& point) const {
  // The nearest of the triangles with the 4 nearest centres bounds the search: a triangle whose
  // centre is farther than that distance plus the largest radius cannot be nearer.
  std::vector<int> idx;
  std::vector<double> d2;
  impl_->index->Nearest(point, 4, &idx, &d2);
  Eigen::Vector3d best_point = point;
  double best = 1e300;
  auto consider = [&](int t) {
    const Eigen::Vector3d q = impl_->On(point, t);
    const double d = (point - q).norm();
    if (d < best) {
      best = d;
      best_point = q;
    }
  };
  for (int t : idx) consider(t);
  impl_->index->Radius(point, best + impl_->max_radius, &idx, PointIndex::Order::kAny);
  for (int t : idx) consider(t);
  return best_point;
}

}  // namespace tk::geometry
