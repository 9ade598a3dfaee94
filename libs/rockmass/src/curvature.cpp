#include "tk/rockmass/curvature.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <cmath>

#include "tk/core/error.hpp"
#include "tk/core/parallel.hpp"
#include "tk/geometry/point_index.hpp"
#include "tk/geometry/radius_grid.hpp"

namespace tk::rockmass {
namespace {

constexpr int kMinNeighbours = 4;        // a plane needs 3 points; one more to mean anything
constexpr int kBoundaryFillRings = 100;  // enough for any strip of boundary vertices

double Cotangent(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const double sin = a.cross(b).norm();
  return sin > 0 ? a.dot(b) / sin : 0.0;
}

// Mean-curvature normal and angle deficit per vertex over the mixed Voronoi area.
void DiscreteOperators(const io::TriangleMesh& mesh, const MeshMeasures& m,
                       std::vector<double>* mean, std::vector<double>* gaussian) {
  const auto& p = mesh.vertices.positions;
  const std::size_t nv = p.size();
  std::vector<Eigen::Vector3d> laplace(nv, Eigen::Vector3d::Zero());
  std::vector<double> mixed_area(nv, 0.0);
  std::vector<double> angle_sum(nv, 0.0);
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    if (m.face_areas[f] <= 0) continue;
    const auto& t = mesh.faces[f];
    double angle[3];
    double cot[3];
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d e1 = p[t[(k + 1) % 3]] - p[t[k]];
      const Eigen::Vector3d e2 = p[t[(k + 2) % 3]] - p[t[k]];
      angle[k] = std::atan2(e1.cross(e2).norm(), e1.dot(e2));
      cot[k] = Cotangent(e1, e2);
    }
    const bool obtuse = angle[0] > M_PI / 2 || angle[1] > M_PI / 2 || angle[2] > M_PI / 2;
    for (int k = 0; k < 3; ++k) {
      const int i = t[k], j = t[(k + 1) % 3];
      const double w = cot[(k + 2) % 3];  // angle opposite edge (i, j)
      laplace[i] += w * (p[i] - p[j]);
      laplace[j] += w * (p[j] - p[i]);
      angle_sum[i] += angle[k];
      if (!obtuse) {
        // Voronoi part of vertex k: (|e_kj|^2 cot(angle at o) + |e_ko|^2 cot(angle at j)) / 8.
        const int kj = (k + 1) % 3, ko = (k + 2) % 3;
        mixed_area[t[k]] += ((p[t[kj]] - p[t[k]]).squaredNorm() * cot[ko] +
                             (p[t[ko]] - p[t[k]]).squaredNorm() * cot[kj]) /
                            8.0;
      } else {
        mixed_area[t[k]] += m.face_areas[f] * (angle[k] > M_PI / 2 ? 0.5 : 0.25);
      }
    }
  }
  mean->assign(nv, 0.0);
  gaussian->assign(nv, 0.0);
  for (std::size_t v = 0; v < nv; ++v) {
    if (mixed_area[v] <= 0) continue;
    const Eigen::Vector3d k_normal = laplace[v] / (2.0 * mixed_area[v]);
    const double h = 0.5 * k_normal.norm();
    (*mean)[v] = k_normal.dot(m.vertex_normals[v]) >= 0 ? h : -h;
    (*gaussian)[v] = (2.0 * M_PI - angle_sum[v]) / mixed_area[v];
  }
}

// Replaces the values of boundary vertices by the mean of their already-known neighbours.
std::size_t FillBoundary(const io::TriangleMesh& mesh, const MeshMeasures& m,
                         std::vector<double>* values) {
  std::vector<bool> known(values->size());
  std::size_t unknown = 0;
  for (std::size_t v = 0; v < values->size(); ++v) {
    known[v] = !m.boundary_vertices[v] && !m.vertex_faces[v].empty();
    if (!known[v] && !m.vertex_faces[v].empty()) ++unknown;
  }
  const std::size_t filled_total = unknown;
  for (int ring = 0; ring < kBoundaryFillRings && unknown > 0; ++ring) {
    std::vector<std::pair<int, double>> updates;
    for (std::size_t v = 0; v < values->size(); ++v) {
      if (known[v] || m.vertex_faces[v].empty()) continue;
      double sum = 0;
      int count = 0;
      for (int f : m.vertex_faces[v]) {
        for (int k = 0; k < 3; ++k) {
          const int u = mesh.faces[f][k];
          if (u != static_cast<int>(v) && known[u]) {
            sum += (*values)[u];
            ++count;
          }
        }
      }
      if (count > 0) updates.emplace_back(static_cast<int>(v), sum / count);
    }
    if (updates.empty()) break;  // a component with no interior vertex keeps its own values
    for (const auto& [v, value] : updates) {
      (*values)[v] = value;
      known[v] = true;
      --unknown;
    }
  }
  return filled_total - unknown;
}

// Surface variation of one neighbourhood (indices into `points` / `weights`) about `query`,
// and the surface it stands for; false when too few neighbours carry weight.
bool NeighbourhoodVariation(const std::vector<Eigen::Vector3d>& points, const std::vector<double>& weights,
                            const Eigen::Vector3d& query, const std::vector<int>& neighbours, double* variation,
                            double* area) {
  // One pass of weighted sums about the query point (local coordinates keep the sum-of-squares
  // form free of cancellation at UTM-size or far-from-origin positions).
  // Plain scalar sums: Eigen's rankUpdate is a call a neighbour, most of the time of the whole run.
  double weight_sum = 0, sx = 0, sy = 0, sz = 0, sxx = 0, sxy = 0, sxz = 0, syy = 0, syz = 0, szz = 0;
  int used = 0;
  for (int j : neighbours) {
    const double w = weights[static_cast<std::size_t>(j)];
    if (w <= 0) continue;
    const Eigen::Vector3d& p = points[static_cast<std::size_t>(j)];
    const double dx = p.x() - query.x(), dy = p.y() - query.y(), dz = p.z() - query.z();
    const double wx = w * dx, wy = w * dy, wz = w * dz;
    weight_sum += w;
    sx += wx;
    sy += wy;
    sz += wz;
    sxx += wx * dx;
    sxy += wx * dy;
    sxz += wx * dz;
    syy += wy * dy;
    syz += wy * dz;
    szz += wz * dz;
    ++used;
  }
  if (used < kMinNeighbours || weight_sum <= 0) return false;
  const Eigen::Vector3d mean = Eigen::Vector3d(sx, sy, sz) / weight_sum;
  Eigen::Matrix3d cov;
  cov << sxx, sxy, sxz, sxy, syy, syz, sxz, syz, szz;
  cov = cov / weight_sum - mean * mean.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver;
  solver.computeDirect(cov, Eigen::EigenvaluesOnly);
  const Eigen::Vector3d lambda = solver.eigenvalues().cwiseMax(0.0);  // ascending
  const double total = lambda.sum();
  *variation = total > 0 ? lambda[0] / total : 0.0;
  // The surface the point stands for: the occupied area of its neighbourhood, 4 pi
  // sqrt(l1 l2) (pi r^2 for a full disc), shared by its points.
  *area = 4.0 * M_PI * std::sqrt(lambda[1] * lambda[2]) / used;
  return true;
}

// Every point at the same radius: on the radius grid (points and weights in its sorted order),
// or, for a cloud too wide for the grid at this radius, one kd-tree query a point.
std::vector<double> SurfaceVariation(const io::TriangleMesh& mesh, const MeshMeasures& m,
                                     double radius, std::size_t* sparse, std::vector<double>* areas,
                                     core::Progress& progress) {
  const auto& p = mesh.vertices.positions;
  std::vector<double> out(p.size(), 0.0);
  if (areas) areas->assign(p.size(), 0.0);
  std::vector<char> is_sparse(p.size(), 0);
  progress.Start("surface variation", p.size());
  const auto record = [&](std::size_t v, bool ok, double variation, double area) {
    if (!ok) {
      is_sparse[v] = 1;
      return;
    }
    out[v] = variation;
    if (areas) (*areas)[v] = area;
  };
  if (geometry::RadiusGrid::Fits(p, radius)) {
    const geometry::RadiusGrid grid(p, radius);
    std::vector<double> weights(p.size());
    for (std::size_t k = 0; k < p.size(); ++k) weights[k] = m.vertex_areas[static_cast<std::size_t>(grid.original_index(k))];
    grid.ForEach([&](std::size_t k, const std::vector<int>& neighbours) {
      double variation = 0, area = 0;
      const bool ok = NeighbourhoodVariation(grid.sorted_points(), weights, grid.sorted_points()[k], neighbours,
                                             &variation, &area);
      record(static_cast<std::size_t>(grid.original_index(k)), ok, variation, area);
      progress.Advance();
    });
  } else {
    const geometry::PointIndex index(p);
    core::ParallelFor(0, static_cast<std::int64_t>(p.size()), [&](std::int64_t v) {
      thread_local std::vector<int> neighbours;
      index.Radius(p[v], radius, &neighbours, geometry::PointIndex::Order::kAny);
      double variation = 0, area = 0;
      const bool ok = NeighbourhoodVariation(p, m.vertex_areas, p[v], neighbours, &variation, &area);
      record(static_cast<std::size_t>(v), ok, variation, area);
      progress.Advance();
    });
  }
  progress.Finish();
  for (char s : is_sparse) *sparse += s;
  return out;
}

}  // namespace

const char* CurvatureMeasureName(CurvatureMeasure measure) {
  switch (measure) {
    case CurvatureMeasure::kSurfaceVariation: return "surface_variation";
    case CurvatureMeasure::kMean: return "mean";
    case CurvatureMeasure::kGaussian: return "gaussian";
    case CurvatureMeasure::kMaxPrincipal: return "max_principal";
  }
  return "?";
}

CurvatureMeasure CurvatureMeasureFromName(const std::string& name) {
  for (auto m : {CurvatureMeasure::kSurfaceVariation, CurvatureMeasure::kMean,
                 CurvatureMeasure::kGaussian, CurvatureMeasure::kMaxPrincipal}) {
    if (name == CurvatureMeasureName(m)) return m;
  }
  throw UsageError("unknown curvature measure '" + name +
                   "' (use surface_variation, mean, gaussian or max_principal)");
}

bool CurvatureOptions::Check(std::string* why) const {
  if (measure == CurvatureMeasure::kSurfaceVariation && !(radius_m > 0)) {
    *why = "--radius must be > 0 m for surface_variation";
    return false;
  }
  return true;
}

CurvatureField ComputeCurvature(const io::TriangleMesh& mesh, const MeshMeasures& measures,
                                const CurvatureOptions& options, core::Progress& progress) {
  std::string why;
  if (!options.Check(&why)) throw UsageError(why);
  CurvatureField field;
  field.measure = options.measure;
  if (options.measure == CurvatureMeasure::kSurfaceVariation) {
    field.vertex = SurfaceVariation(mesh, measures, options.radius_m, &field.sparse_neighbourhoods,
                                    mesh.faces.empty() ? &field.point_area : nullptr, progress);
  } else {
    std::vector<double> mean, gaussian;
    DiscreteOperators(mesh, measures, &mean, &gaussian);
    field.boundary_vertices_filled = FillBoundary(mesh, measures, &mean);
    FillBoundary(mesh, measures, &gaussian);
    if (options.measure == CurvatureMeasure::kMean) {
      field.vertex = std::move(mean);
    } else if (options.measure == CurvatureMeasure::kGaussian) {
      field.vertex = std::move(gaussian);
    } else {
      field.vertex.resize(mean.size());
      for (std::size_t v = 0; v < mean.size(); ++v) {
        const double disc = std::sqrt(std::max(0.0, mean[v] * mean[v] - gaussian[v]));
        field.vertex[v] = std::max(std::abs(mean[v] + disc), std::abs(mean[v] - disc));
      }
    }
  }
  field.face.resize(mesh.faces.size());
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    const auto& t = mesh.faces[f];
    field.face[f] = (field.vertex[t[0]] + field.vertex[t[1]] + field.vertex[t[2]]) / 3.0;
  }
  return field;
}

}  // namespace tk::rockmass
