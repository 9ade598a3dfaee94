#include "tk/mvs/metrics.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "tk/core/error.hpp"
#include "tk/core/parallel.hpp"
#include "tk/core/random.hpp"
#include "tk/geometry/nearest_on_triangles.hpp"
#include "tk/geometry/point_index.hpp"

namespace tk::mvs {
namespace {

// Moller-Trumbore: the parameter t of the segment origin + t * dir where it crosses triangle abc,
// or -1 when it does not.
double SegmentHit(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, const Eigen::Vector3d& a,
                  const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d e1 = b - a, e2 = c - a;
  const Eigen::Vector3d p = dir.cross(e2);
  const double det = e1.dot(p);
  if (std::abs(det) < 1e-18) return -1.0;
  const double inv = 1.0 / det;
  const Eigen::Vector3d s = origin - a;
  const double u = s.dot(p) * inv;
  if (u < 0.0 || u > 1.0) return -1.0;
  const Eigen::Vector3d q = s.cross(e1);
  const double v = dir.dot(q) * inv;
  if (v < 0.0 || u + v > 1.0) return -1.0;
  return e2.dot(q) * inv;
}

}  // namespace

std::vector<int> CountViewsSeeing(const io::TriangleMesh& mesh, const std::vector<Eigen::Vector3d>& samples,
                                  const std::vector<SampleCamera>& cameras, double epsilon) {
  std::vector<int> views(samples.size(), 0);
  const auto& V = mesh.vertices.positions;
  constexpr int kBin = 8;
  constexpr double kNear = 1e-3;  // triangles are clipped to z >= kNear for binning
  for (const auto& cam : cameras) {
    const Eigen::Matrix3d R = cam.cam_from_world.rotation.toRotationMatrix();
    const Eigen::Vector3d t = cam.cam_from_world.translation;
    const Eigen::Vector3d center = geometry::CameraCenterInWorld(cam.cam_from_world);
    const double fx = cam.camera.FocalLengthX(), fy = cam.camera.FocalLengthY();
    const double cx = cam.camera.PrincipalPointX(), cy = cam.camera.PrincipalPointY();
    // The bin grid covers the pinhole image with a margin of half its size on every side, where
    // distortion can still bring a point into the image.
    const double mx = 0.5 * cam.camera.width, my = 0.5 * cam.camera.height;
    const int bw = (2 * cam.camera.width + kBin - 1) / kBin, bh = (2 * cam.camera.height + kBin - 1) / kBin;
    std::vector<std::vector<int>> bins(static_cast<std::size_t>(bw) * bh);
    for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
      Eigen::Vector3d P[3];
      for (int k = 0; k < 3; ++k) P[k] = R * V[static_cast<std::size_t>(mesh.faces[f][k])] + t;
      double u0 = 1e300, u1 = -1e300, v0 = 1e300, v1 = -1e300;
      int in_front = 0;
      const auto add = [&](const Eigen::Vector3d& X) {
        const double u = fx * X.x() / X.z() + cx + mx, v = fy * X.y() / X.z() + cy + my;
        u0 = std::min(u0, u);
        u1 = std::max(u1, u);
        v0 = std::min(v0, v);
        v1 = std::max(v1, v);
      };
      for (int k = 0; k < 3; ++k) {  // the part of the triangle in front of z = kNear
        const Eigen::Vector3d& A = P[k];
        const Eigen::Vector3d& B = P[(k + 1) % 3];
        if (A.z() >= kNear) {
          add(A);
          ++in_front;
        }
        if ((A.z() >= kNear) != (B.z() >= kNear)) add(A + (kNear - A.z()) / (B.z() - A.z()) * (B - A));
      }
      if (in_front == 0) continue;
      const int b0 = std::max(0, static_cast<int>(std::floor(u0 / kBin)));
      const int b1 = std::min(bw - 1, static_cast<int>(std::floor(u1 / kBin)));
      const int c0 = std::max(0, static_cast<int>(std::floor(v0 / kBin)));
      const int c1 = std::min(bh - 1, static_cast<int>(std::floor(v1 / kBin)));
      for (int by = c0; by <= c1; ++by) {
        for (int bx = b0; bx <= b1; ++bx) bins[static_cast<std::size_t>(by) * bw + bx].push_back(static_cast<int>(f));
      }
    }
    core::ParallelFor(0, static_cast<std::int64_t>(samples.size()), [&](std::int64_t ii) {
      const std::size_t i = static_cast<std::size_t>(ii);
      const Eigen::Vector3d X = R * samples[i] + t;
      if (X.z() < kNear) return;
      const Eigen::Vector2d img = cam.camera.ImgFromCam(Eigen::Vector2d(X.x() / X.z(), X.y() / X.z()));
      if (!(img.x() >= 0 && img.y() >= 0 && img.x() < cam.camera.width && img.y() < cam.camera.height)) return;
      const double u = fx * X.x() / X.z() + cx + mx, v = fy * X.y() / X.z() + cy + my;
      const int bx = static_cast<int>(std::floor(u / kBin)), by = static_cast<int>(std::floor(v / kBin));
      if (bx < 0 || by < 0 || bx >= bw || by >= bh) return;
      const Eigen::Vector3d dir = samples[i] - center;
      const double t_max = 1.0 - epsilon / dir.norm();
      for (int f : bins[static_cast<std::size_t>(by) * bw + bx]) {
        const auto& tri = mesh.faces[static_cast<std::size_t>(f)];
        const double hit = SegmentHit(center, dir, V[static_cast<std::size_t>(tri[0])],
                                      V[static_cast<std::size_t>(tri[1])], V[static_cast<std::size_t>(tri[2])]);
        if (hit > 0.0 && hit < t_max) return;
      }
      ++views[i];
    });
  }
  return views;
}

std::vector<Eigen::Vector3d> ObservableSamples(const std::vector<Eigen::Vector3d>& samples,
                                               const std::vector<int>& views, int min_views) {
  if (samples.size() != views.size()) throw Error("metrics: samples and view counts differ in number");
  std::vector<Eigen::Vector3d> out;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    if (views[i] >= min_views) out.push_back(samples[i]);
  }
  return out;
}

struct MeshDistance::Impl {
  explicit Impl(const io::TriangleMesh& mesh) : nearest(mesh.vertices.positions, mesh.faces) {}
  geometry::NearestOnTriangles nearest;
};

MeshDistance::MeshDistance(const io::TriangleMesh& mesh) {
  if (mesh.faces.empty()) throw Error("metrics: the true mesh has no faces");
  impl_ = std::make_unique<Impl>(mesh);
}

MeshDistance::~MeshDistance() = default;

double MeshDistance::Distance(const Eigen::Vector3d& point) const {
  return (point - impl_->nearest.Nearest(point)).norm();
}

std::vector<Eigen::Vector3d> SampleMeshSurface(const io::TriangleMesh& mesh, double per_m2,
                                               std::uint64_t seed, const std::string& field,
                                               double value) {
  const io::ScalarField* f = field.empty() ? nullptr : mesh.FindFaceField(field);
  if (!field.empty() && f == nullptr) throw Error("metrics: the true mesh has no face field '" + field + "'");
  std::vector<int> faces;
  std::vector<double> cumulative;
  double total = 0.0;
  const auto& V = mesh.vertices.positions;
  for (std::size_t i = 0; i < mesh.faces.size(); ++i) {
    if (f != nullptr && f->values[i] != value) continue;
    const auto& t = mesh.faces[i];
    const double area = 0.5 * (V[static_cast<std::size_t>(t[1])] - V[static_cast<std::size_t>(t[0])])
                                  .cross(V[static_cast<std::size_t>(t[2])] - V[static_cast<std::size_t>(t[0])])
                                  .norm();
    total += area;
    faces.push_back(static_cast<int>(i));
    cumulative.push_back(total);
  }
  std::vector<Eigen::Vector3d> out;
  if (faces.empty() || !(total > 0)) return out;
  const auto count = static_cast<std::size_t>(std::llround(total * per_m2));
  core::Rng rng(seed);
  out.reserve(count);
  for (std::size_t s = 0; s < count; ++s) {
    const double a = rng.Uniform() * total;
    const auto it = std::upper_bound(cumulative.begin(), cumulative.end(), a);
    const std::size_t k = std::min<std::size_t>(static_cast<std::size_t>(it - cumulative.begin()), faces.size() - 1);
    const auto& t = mesh.faces[static_cast<std::size_t>(faces[k])];
    const double r1 = std::sqrt(rng.Uniform()), r2 = rng.Uniform();
    out.push_back((1 - r1) * V[static_cast<std::size_t>(t[0])] + r1 * (1 - r2) * V[static_cast<std::size_t>(t[1])] +
                  r1 * r2 * V[static_cast<std::size_t>(t[2])]);
  }
  return out;
}

double Completeness(const std::vector<Eigen::Vector3d>& points,
                    const std::vector<Eigen::Vector3d>& truth_samples, double tau) {
  if (truth_samples.empty() || points.empty()) return 0.0;
  const geometry::PointIndex index(points);
  std::vector<std::uint8_t> hit(truth_samples.size(), 0);
  core::ParallelFor(0, static_cast<std::int64_t>(truth_samples.size()), [&](std::int64_t i) {
    std::vector<int> idx;
    std::vector<double> d2;
    index.Nearest(truth_samples[static_cast<std::size_t>(i)], 1, &idx, &d2);
    hit[static_cast<std::size_t>(i)] = !d2.empty() && d2[0] <= tau * tau ? 1 : 0;
  });
  std::size_t covered = 0;
  for (auto h : hit) covered += h;
  return static_cast<double>(covered) / static_cast<double>(truth_samples.size());
}

CloudMetrics WithTruthSamples(const CloudMetrics& metrics, const std::vector<Eigen::Vector3d>& points,
                              const std::vector<Eigen::Vector3d>& truth_samples) {
  CloudMetrics m = metrics;
  m.truth_samples = truth_samples.size();
  m.completeness = Completeness(points, truth_samples, m.tau);
  const double pr = m.precision + m.completeness;
  m.fscore = pr > 0 ? 2 * m.precision * m.completeness / pr : 0.0;
  return m;
}

CloudMetrics EvaluateCloud(const std::vector<Eigen::Vector3d>& points, const MeshDistance& truth,
                           const std::vector<Eigen::Vector3d>& truth_samples, double tau) {
  CloudMetrics m;
  m.tau = tau;
  m.points = points.size();
  m.truth_samples = truth_samples.size();
  if (points.empty()) return m;
  std::vector<double> dist(points.size());
  core::ParallelFor(0, static_cast<std::int64_t>(points.size()),
                    [&](std::int64_t i) { dist[static_cast<std::size_t>(i)] = truth.Distance(points[static_cast<std::size_t>(i)]); });
  double sum = 0.0;
  std::size_t within = 0;
  for (double d : dist) {
    sum += d;
    within += d <= tau ? 1 : 0;
  }
  m.accuracy_mean = sum / static_cast<double>(dist.size());
  m.precision = static_cast<double>(within) / static_cast<double>(dist.size());
  std::vector<double> sorted = dist;
  const std::size_t mid = sorted.size() / 2;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(mid), sorted.end());
  m.accuracy_median = sorted[mid];
  if (sorted.size() % 2 == 0) {
    const double lower = *std::max_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(mid));
    m.accuracy_median = 0.5 * (m.accuracy_median + lower);
  }
  m.completeness = Completeness(points, truth_samples, tau);
  const double pr = m.precision + m.completeness;
  m.fscore = pr > 0 ? 2 * m.precision * m.completeness / pr : 0.0;
  return m;
}

}  // namespace tk::mvs
