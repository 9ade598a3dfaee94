#include "tk/fusion/regiongrow.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <optional>
#include <numeric>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "tk/core/atomic_file.hpp"
#include "tk/core/error.hpp"
#include "tk/core/parallel.hpp"
#include "tk/fusion/rig.hpp"
#include "tk/geometry/point_index.hpp"
#include "tk/geometry/principal_axes.hpp"
#include "tk/io/photo_image.hpp"
#include "tk/io/ply.hpp"
#include "tk/io/point_cloud_io.hpp"
#include "tk/report/figures.hpp"

namespace tk::fusion {
namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;
constexpr double kAngleStep_deg = 0.05;
constexpr std::int64_t kChunk = 2048;

int OrientationBin(const Eigen::Vector3f& n, int bins) {
  int face = 0;
  if (std::abs(n.y()) > std::abs(n[face])) face = 1;
  if (std::abs(n.z()) > std::abs(n[face])) face = 2;
  const float s = n[face] < 0 ? -1.0f : 1.0f;
  const float m = std::abs(n[face]);
  const float a = s * n[(face + 1) % 3] / m;
  const float b = s * n[(face + 2) % 3] / m;
  auto cell = [&](float v) { return std::clamp(static_cast<int>((v + 1.0f) * 0.5f * bins), 0, bins - 1); };
  return (face * bins + cell(a)) * bins + cell(b);
}

double AngleDeg(const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
  return std::acos(std::min(1.0f, std::abs(a.dot(b)))) * kRadToDeg;
}

double PLogP(double c) { return c > 0 ? c * std::log2(c) : 0.0; }

}  // namespace

bool RegionGrowOptions::Check(std::string* why) const {
  auto fail = [&](const char* s) {
    if (why) *why = s;
    return false;
  };
  if (normal_neighbours < 3 || normal_neighbours > 500) return fail("normal neighbours must be in [3, 500]");
  if (grow_neighbours < 1 || grow_neighbours > 500) return fail("growing neighbours must be in [1, 500]");
  if (!(angle_deg >= 0.0 && angle_deg < 90.0)) return fail("angle threshold must be in [0, 90) deg (0 = entropy search)");
  if (!(min_angle_deg > 0.0 && max_angle_deg > min_angle_deg && max_angle_deg < 90.0)) {
    return fail("entropy search range must satisfy 0 < min < max < 90 deg");
  }
  if (orientation_bins < 1 || orientation_bins > 64) return fail("orientation bins must be in [1, 64]");
  if (!(max_seed_curvature > 0.0)) return fail("seed curvature limit must be positive");
  if (min_region_points < 1) return fail("minimum region size must be at least 1");
  if (!(entropy_bin_deg > 0.0 && entropy_bin_deg <= 90.0)) return fail("entropy bin must be in (0, 90] deg");
  if (!(feature_entropy >= 0.0)) return fail("feature entropy must not be negative");
  if (!(grid_m > 0.0)) return fail("grid step must be positive");
  if (plane_min_points < 3) return fail("plane size must be at least 3 points");
  if (!(plane_sigmas > 0.0) || !(plane_distance_m >= 0.0)) return fail("plane distance must be positive");
  return true;
}

NormalField EstimateNormals(const std::vector<Eigen::Vector3d>& points, int kn, int kg) {
  NormalField f;
  const std::size_t n = points.size();
  f.k = kg;
  f.normals.assign(n, Eigen::Vector3f::UnitZ());
  f.curvature.assign(n, 0.0f);
  f.neighbours.assign(n * static_cast<std::size_t>(kg), -1);
  const geometry::PointIndex index(points);
  const int k = std::max(kn, kg + 1);
  const auto count = static_cast<std::int64_t>(n);
  core::ParallelFor(0, (count + kChunk - 1) / kChunk, [&](std::int64_t c) {
    std::vector<int> nb;
    std::vector<double> d2;
    for (std::int64_t i = c * kChunk; i < std::min(count, (c + 1) * kChunk); ++i) {
      const auto p = static_cast<std::size_t>(i);
      index.Nearest(points[p], k, &nb, &d2);
      const int m = std::min<int>(kn, static_cast<int>(nb.size()));
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      for (int j = 0; j < m; ++j) mean += points[static_cast<std::size_t>(nb[j])];
      mean /= std::max(1, m);
      Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
      for (int j = 0; j < m; ++j) {
        const Eigen::Vector3d q = points[static_cast<std::size_t>(nb[j])] - mean;
        cov += q * q.transpose();
      }
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
      es.computeDirect(cov);
      const Eigen::Vector3d ev = es.eigenvalues().cwiseMax(0.0);
      const double sum = ev.sum();
      f.normals[p] = es.eigenvectors().col(0).cast<float>().normalized();
      f.curvature[p] = sum > 0 ? static_cast<float>(ev[0] / sum) : 0.0f;
      int w = 0;
      for (std::size_t j = 0; j < nb.size() && w < kg; ++j) {
        if (static_cast<std::size_t>(nb[j]) == p) continue;
        f.neighbours[p * static_cast<std::size_t>(kg) + static_cast<std::size_t>(w++)] = nb[j];
      }
    }
  });
  return f;
}

EntropyCurve EntropyThreshold(const NormalField& f, const RegionGrowOptions& o) {
  const int bins = 3 * o.orientation_bins * o.orientation_bins;
  const int angles = static_cast<int>(std::ceil(90.0 / kAngleStep_deg)) + 1;
  const std::size_t n = f.normals.size();
  const auto count = static_cast<std::int64_t>(n);
  const std::int64_t chunks = (count + 65535) / 65536;
  std::vector<std::vector<std::uint32_t>> partial(static_cast<std::size_t>(chunks));
  core::ParallelFor(0, chunks, [&](std::int64_t c) {
    auto& h = partial[static_cast<std::size_t>(c)];
    h.assign(static_cast<std::size_t>(angles) * bins, 0);
    for (std::int64_t i = c * 65536; i < std::min(count, (c + 1) * 65536); ++i) {
      const auto p = static_cast<std::size_t>(i);
      const int o_bin = OrientationBin(f.normals[p], o.orientation_bins);
      for (int j = 0; j < f.k; ++j) {
        const int q = f.neighbours[p * static_cast<std::size_t>(f.k) + static_cast<std::size_t>(j)];
        if (q < 0) continue;
        const int a = std::min(angles - 1, static_cast<int>(AngleDeg(f.normals[p], f.normals[static_cast<std::size_t>(q)]) / kAngleStep_deg));
        ++h[static_cast<std::size_t>(a) * bins + static_cast<std::size_t>(o_bin)];
      }
    }
  });
  std::vector<double> hist(static_cast<std::size_t>(angles) * bins, 0.0);
  for (const auto& h : partial) for (std::size_t i = 0; i < h.size(); ++i) hist[i] += h[i];
  std::vector<double> c1(static_cast<std::size_t>(bins), 0.0), c2(static_cast<std::size_t>(bins), 0.0);
  for (int a = 0; a < angles; ++a) for (int b = 0; b < bins; ++b) c2[static_cast<std::size_t>(b)] += hist[static_cast<std::size_t>(a) * bins + b];
  double n1 = 0, n2 = std::accumulate(c2.begin(), c2.end(), 0.0);
  const double total = n2;
  double s1 = 0, s2 = 0;
  for (double c : c2) s2 += PLogP(c);
  EntropyCurve curve;
  curve.best_h = 1e300;
  for (int a = 0; a < angles; ++a) {
    for (int b = 0; b < bins; ++b) {
      const double c = hist[static_cast<std::size_t>(a) * bins + b];
      if (c == 0) continue;
      auto& x = c1[static_cast<std::size_t>(b)];
      auto& y = c2[static_cast<std::size_t>(b)];
      s1 += PLogP(x + c) - PLogP(x);
      s2 += PLogP(y - c) - PLogP(y);
      x += c;
      y -= c;
      n1 += c;
      n2 -= c;
    }
    const double tau = (a + 1) * kAngleStep_deg;  // pairs with angle < tau are in D1
    if (tau < o.min_angle_deg - 1e-9 || tau > o.max_angle_deg + 1e-9) continue;
    // n H(D) = n log2 n - sum c log2 c; H_total = (n1 H1 + n2 H2) / n.
    const double h = total > 0 ? (PLogP(n1) - s1 + PLogP(n2) - s2) / total : 0.0;
    curve.threshold_deg.push_back(tau);
    curve.h_total.push_back(h);
    if (h < curve.best_h) {
      curve.best_h = h;
      curve.best_deg = tau;
    }
  }
  return curve;
}

double RegionEntropy(const std::vector<Eigen::Vector3f>& normals, double bin_deg) {
  if (normals.empty()) return 0.0;
  Eigen::Matrix3d s = Eigen::Matrix3d::Zero();
  for (const auto& n : normals) s += n.cast<double>() * n.cast<double>().transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
  es.computeDirect(s);
  const Eigen::Vector3f m = es.eigenvectors().col(2).cast<float>();
  const int bins = static_cast<int>(std::ceil(90.0 / bin_deg));
  std::vector<double> h(static_cast<std::size_t>(bins), 0.0);
  for (const auto& n : normals) h[static_cast<std::size_t>(std::min(bins - 1, static_cast<int>(AngleDeg(n, m) / bin_deg)))] += 1.0;
  double e = 0.0;
  for (double c : h) {
    if (c > 0) {
      const double p = c / static_cast<double>(normals.size());
      e -= p * std::log2(p);
    }
  }
  return e;
}

namespace {

// Labels `members` as the next region of `r` (id = its number of regions so far), records its size
// and normal entropy, and returns the entropy; the caller decides whether it is a feature.
double AppendRegion(const std::vector<int>& members, const NormalField& f, double entropy_bin_deg, Regions* r) {
  const int id = static_cast<int>(r->size.size());
  std::vector<Eigen::Vector3f> normals;
  normals.reserve(members.size());
  for (int m : members) {
    r->label[static_cast<std::size_t>(m)] = id;
    normals.push_back(f.normals[static_cast<std::size_t>(m)]);
  }
  r->size.push_back(static_cast<int>(members.size()));
  const double e = RegionEntropy(normals, entropy_bin_deg);
  r->entropy.push_back(e);
  return e;
}

}  // namespace

Regions GrowRegions(const NormalField& f, double angle_deg, const RegionGrowOptions& o) {
  const std::size_t n = f.normals.size();
  Regions r;
  r.label.assign(n, -1);
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return f.curvature[static_cast<std::size_t>(a)] < f.curvature[static_cast<std::size_t>(b)]; });
  const float cos_min = static_cast<float>(std::cos(angle_deg / kRadToDeg));
  std::vector<int> queue, members;
  std::vector<std::uint8_t> done(n, 0);
  for (const int s : order) {
    if (done[static_cast<std::size_t>(s)]) continue;
    members.assign(1, s);
    queue.assign(1, s);
    done[static_cast<std::size_t>(s)] = 1;
    while (!queue.empty()) {
      const int p = queue.back();
      queue.pop_back();
      const auto pu = static_cast<std::size_t>(p);
      for (int j = 0; j < f.k; ++j) {
        const int q = f.neighbours[pu * static_cast<std::size_t>(f.k) + static_cast<std::size_t>(j)];
        if (q < 0 || done[static_cast<std::size_t>(q)]) continue;
        if (std::abs(f.normals[pu].dot(f.normals[static_cast<std::size_t>(q)])) < cos_min) continue;
        done[static_cast<std::size_t>(q)] = 1;
        members.push_back(q);
        if (f.curvature[static_cast<std::size_t>(q)] <= o.max_seed_curvature) queue.push_back(q);
      }
    }
    if (static_cast<int>(members.size()) < o.min_region_points) {
      continue;  // stays unlabelled (done: it is not grown again from another seed)
    }
    const double e = AppendRegion(members, f, o.entropy_bin_deg, &r);
    r.feature.push_back(e >= o.feature_entropy ? 1 : 0);
  }
  return r;
}

namespace {

bool IsFlat(const std::vector<Eigen::Vector3d>& pts, double distance) {
  const geometry::PrincipalAxes pca = geometry::ComputePrincipalAxes(pts);
  const Eigen::Vector3d& c = pca.centroid;
  const Eigen::Vector3d normal = pca.axes.col(0);
  std::vector<double> d(pts.size());
  for (std::size_t k = 0; k < pts.size(); ++k) d[k] = std::abs(normal.dot(pts[k] - c));
  const auto q = static_cast<std::ptrdiff_t>(0.9 * static_cast<double>(d.size() - 1));
  std::nth_element(d.begin(), d.begin() + q, d.end());
  return d[static_cast<std::size_t>(q)] <= distance;
}

}  // namespace

Regions MergeIntoPlanes(const std::vector<Eigen::Vector3d>& points, const NormalField& f, const Regions& grown,
                        const RegionGrowOptions& o) {
  const std::size_t n = points.size();
  Regions r;
  r.label.assign(n, -1);
  std::vector<std::vector<int>> members(grown.size.size());
  for (std::size_t i = 0; i < n; ++i) {
    if (grown.label[i] >= 0) members[static_cast<std::size_t>(grown.label[i])].push_back(static_cast<int>(i));
  }
  struct Plane {
    Eigen::Vector3d normal, centre;
    double max_distance;
  };
  std::vector<Plane> planes;
  std::vector<int> queue;
  for (std::size_t g = 0; g < members.size(); ++g) {
    const auto& m = members[g];
    if (static_cast<int>(m.size()) < o.plane_min_points || grown.entropy[g] >= o.feature_entropy) continue;
    const geometry::PrincipalAxes pca = geometry::ComputePrincipalAxes(points, m);
    const Eigen::Vector3d& c = pca.centroid;
    const Eigen::Vector3d normal = pca.axes.col(0);
    std::vector<double> d(m.size());
    for (std::size_t k = 0; k < m.size(); ++k) d[k] = std::abs(normal.dot(points[static_cast<std::size_t>(m[k])] - c));
    std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2), d.end());
    const double sigma = 1.4826 * d[d.size() / 2];
    const int id = static_cast<int>(planes.size());
    planes.push_back({normal, c, std::max(o.plane_sigmas * sigma, o.plane_distance_m)});
    for (int i : m) {
      r.label[static_cast<std::size_t>(i)] = id;
      queue.push_back(i);
    }
    r.size.push_back(static_cast<int>(m.size()));
    r.entropy.push_back(grown.entropy[g]);
    r.feature.push_back(0);
  }
  // Planes take the points on them, breadth first through the neighbour graph.
  for (std::size_t head = 0; head < queue.size(); ++head) {
    const int p = queue[head];
    const int id = r.label[static_cast<std::size_t>(p)];
    const Plane& pl = planes[static_cast<std::size_t>(id)];
    for (int j = 0; j < f.k; ++j) {
      const int q = f.neighbours[static_cast<std::size_t>(p) * static_cast<std::size_t>(f.k) + static_cast<std::size_t>(j)];
      if (q < 0 || r.label[static_cast<std::size_t>(q)] >= 0) continue;
      if (std::abs(pl.normal.dot(points[static_cast<std::size_t>(q)] - pl.centre)) > pl.max_distance) continue;
      r.label[static_cast<std::size_t>(q)] = id;
      ++r.size[static_cast<std::size_t>(id)];
      queue.push_back(q);
    }
  }
  // Objects: connected components of the rest (union-find over the neighbour graph).
  std::vector<int> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int x) {
    while (parent[static_cast<std::size_t>(x)] != x) {
      parent[static_cast<std::size_t>(x)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(x)])];
      x = parent[static_cast<std::size_t>(x)];
    }
    return x;
  };
  for (std::size_t p = 0; p < n; ++p) {
    if (r.label[p] >= 0) continue;
    for (int j = 0; j < f.k; ++j) {
      const int q = f.neighbours[p * static_cast<std::size_t>(f.k) + static_cast<std::size_t>(j)];
      if (q < 0 || r.label[static_cast<std::size_t>(q)] >= 0) continue;
      const int a = find(static_cast<int>(p)), b = find(q);
      if (a != b) parent[static_cast<std::size_t>(std::max(a, b))] = std::min(a, b);
    }
  }
  std::vector<std::vector<int>> components(n);
  for (std::size_t p = 0; p < n; ++p) {
    if (r.label[p] < 0) components[static_cast<std::size_t>(find(static_cast<int>(p)))].push_back(static_cast<int>(p));
  }
  for (const auto& c : components) {
    if (static_cast<int>(c.size()) < o.min_region_points) continue;
    const double e = AppendRegion(c, f, o.entropy_bin_deg, &r);
    // A flat object (90 % of its points within plane_distance_m of its PCA plane) is a piece of
    // wall cut off from its plane (by a duct's shadow, say) whose normals are noisy, not a feature.
    std::vector<Eigen::Vector3d> pts;
    pts.reserve(c.size());
    for (int p : c) pts.push_back(points[static_cast<std::size_t>(p)]);
    r.feature.push_back(e >= o.feature_entropy && !IsFlat(pts, o.plane_distance_m) ? 1 : 0);
  }
  return r;
}

io::TriangleMesh InterpolateSurface(const std::vector<Eigen::Vector3d>& pts, double g) {
  io::TriangleMesh mesh;
  if (pts.size() < 10) return mesh;
  const geometry::PrincipalAxes pca = geometry::ComputePrincipalAxes(pts);
  const Eigen::Vector3d& c = pca.centroid;
  const Eigen::Vector3d ea = pca.axes.col(2), eb = pca.axes.col(1), ec = pca.axes.col(0);
  std::vector<Eigen::Vector3d> flat(pts.size());
  std::vector<double> depth(pts.size());
  Eigen::Vector2d lo(1e300, 1e300), hi(-1e300, -1e300);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const Eigen::Vector3d q = pts[i] - c;
    flat[i] = Eigen::Vector3d(q.dot(ea), q.dot(eb), 0.0);
    depth[i] = q.dot(ec);
    lo = lo.cwiseMin(flat[i].head<2>());
    hi = hi.cwiseMax(flat[i].head<2>());
  }
  const geometry::PointIndex index(flat);
  const int na = static_cast<int>(std::floor((hi.x() - lo.x()) / g)) + 1;
  const int nb = static_cast<int>(std::floor((hi.y() - lo.y()) / g)) + 1;
  if (static_cast<double>(na) * nb > 4e6) throw Error("feature surface grid over 4 million nodes: increase --grid");
  std::vector<int> node(static_cast<std::size_t>(na) * nb, -1);
  std::vector<int> ids;
  std::vector<double> d2;
  for (int ia = 0; ia < na; ++ia) {
    for (int ib = 0; ib < nb; ++ib) {
      const Eigen::Vector3d q(lo.x() + ia * g, lo.y() + ib * g, 0.0);
      index.Nearest(q, 8, &ids, &d2);
      if (ids.empty() || d2[0] > 2.25 * g * g) continue;
      double sw = 0, sz = 0;
      for (std::size_t j = 0; j < ids.size(); ++j) {
        const double w = 1.0 / (d2[j] + 1e-6 * g * g);
        sw += w;
        sz += w * depth[static_cast<std::size_t>(ids[j])];
      }
      node[static_cast<std::size_t>(ia) * nb + ib] = static_cast<int>(mesh.vertices.positions.size());
      mesh.vertices.positions.push_back(c + q.x() * ea + q.y() * eb + (sz / sw) * ec);
    }
  }
  for (int ia = 0; ia + 1 < na; ++ia) {
    for (int ib = 0; ib + 1 < nb; ++ib) {
      const int v00 = node[static_cast<std::size_t>(ia) * nb + ib], v10 = node[static_cast<std::size_t>(ia + 1) * nb + ib];
      const int v01 = node[static_cast<std::size_t>(ia) * nb + ib + 1], v11 = node[static_cast<std::size_t>(ia + 1) * nb + ib + 1];
      if (v00 < 0 || v10 < 0 || v01 < 0 || v11 < 0) continue;
      mesh.faces.emplace_back(v00, v10, v11);
      mesh.faces.emplace_back(v00, v11, v01);
    }
  }
  return mesh;
}

nlohmann::json RunRegionGrow(const RegionGrowInputs& in, const RegionGrowOptions& o,
                             const std::filesystem::path& output_dir, core::Progress& progress) {
  std::string why;
  if (!o.Check(&why)) throw UsageError(why);
  const bool with_photo = !in.image.empty() || !in.intrinsics.empty() || !in.segment.empty();
  if (with_photo && (in.image.empty() || in.intrinsics.empty() || in.segment.empty())) {
    throw UsageError("the projection needs --image, --camera and --segment together");
  }
  io::PointCloud cloud = io::ReadPointCloud(in.cloud);
  if (cloud.size() < static_cast<std::size_t>(o.normal_neighbours)) {
    throw Error(in.cloud.string() + ": " + std::to_string(cloud.size()) + " points, fewer than the " +
                std::to_string(o.normal_neighbours) + " neighbours the normals need");
  }
  geometry::Camera camera;
  geometry::Rigid3d camera_from_cloud;
  cv::Mat photo;
  if (with_photo) {
    camera = ReadCamera(in.intrinsics);
    photo = io::ReadPhoto(in.image, io::PhotoChannels::kBgr);  // as calibrate saw it
    CheckImageSize(camera, photo.cols, photo.rows, in.image, in.intrinsics);
    camera_from_cloud = ReadRigid(in.segment, "roadway_from_camera").Inverse();
  }
  std::vector<Eigen::Vector3d> points(cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) points[i] = cloud.origin + cloud.positions[i];
  progress.Start("normals", 1);
  const NormalField field = EstimateNormals(points, o.normal_neighbours, o.grow_neighbours);
  progress.Finish();
  EntropyCurve curve;
  double angle = o.angle_deg;
  if (angle <= 0.0) {
    progress.Start("entropy threshold", 1);
    curve = EntropyThreshold(field, o);
    progress.Finish();
    angle = curve.best_deg;
  }
  progress.Start("region growing", 1);
  Regions regions = GrowRegions(field, angle, o);
  const std::size_t grown_regions = regions.size.size();
  if (o.merge_planes) regions = MergeIntoPlanes(points, field, regions, o);
  progress.Finish();

  cloud.normals = field.normals;
  // Our fields replace any of the same name the input carried.
  cloud.fields.erase(std::remove_if(cloud.fields.begin(), cloud.fields.end(),
                                    [](const io::ScalarField& f) {
                                      return f.name == "region" || f.name == "feature" || f.name == "curvature";
                                    }),
                     cloud.fields.end());
  auto& region = cloud.AddField("region", io::ScalarType::kInt32);
  auto& feature = cloud.AddField("feature", io::ScalarType::kUInt8);
  auto& curvature = cloud.AddField("curvature", io::ScalarType::kFloat32);
  std::size_t feature_points = 0, unlabelled = 0;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const int r = regions.label[i];
    region.values[i] = r;
    feature.values[i] = r >= 0 ? regions.feature[static_cast<std::size_t>(r)] : 0;
    curvature.values[i] = field.curvature[i];
    feature_points += feature.values[i] > 0;
    unlabelled += r < 0;
  }
  // Feature surfaces.
  io::TriangleMesh surfaces;
  auto& object_field = surfaces.AddFaceField("object", io::ScalarType::kInt32);
  nlohmann::json objects = nlohmann::json::array();
  std::vector<std::vector<Eigen::Vector3d>> members(regions.size.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const int r = regions.label[i];
    if (r >= 0 && regions.feature[static_cast<std::size_t>(r)]) members[static_cast<std::size_t>(r)].push_back(points[i]);
  }
  for (std::size_t r = 0; r < members.size(); ++r) {
    if (!regions.feature[r]) continue;
    const io::TriangleMesh m = InterpolateSurface(members[r], o.grid_m);
    const int base = static_cast<int>(surfaces.vertices.positions.size());
    for (const auto& p : m.vertices.positions) surfaces.vertices.positions.push_back(p);
    for (const auto& f : m.faces) {
      surfaces.faces.push_back(f + Eigen::Vector3i::Constant(base));
      object_field.values.push_back(static_cast<double>(r));
    }
    objects.push_back({{"region", r}, {"points", members[r].size()}, {"entropy", regions.entropy[r]},
                       {"surface_vertices", m.vertices.positions.size()}, {"surface_triangles", m.faces.size()}});
  }
  cv::Mat projection;
  if (with_photo) {
    projection = photo.clone();
    surfaces.vertices.colors.assign(surfaces.vertices.positions.size(), io::Rgb8{200, 200, 200});
    std::vector<std::optional<cv::Point2d>> px(surfaces.vertices.positions.size());
    for (std::size_t v = 0; v < px.size(); ++v) {
      const auto p = geometry::ProjectPoint(camera, camera_from_cloud, surfaces.vertices.positions[v]);
      if (!p || p->x() < 0 || p->y() < 0 || p->x() >= camera.width || p->y() >= camera.height) continue;
      px[v] = cv::Point2d(p->x() - 0.5, p->y() - 0.5);
      const cv::Vec3b c = photo.at<cv::Vec3b>(static_cast<int>(p->y()), static_cast<int>(p->x()));
      surfaces.vertices.colors[v] = io::Rgb8{c[2], c[1], c[0]};
    }
    for (const auto& f : surfaces.faces) {
      for (int e = 0; e < 3; ++e) {
        const auto& a = px[static_cast<std::size_t>(f[e])];
        const auto& b = px[static_cast<std::size_t>(f[(e + 1) % 3])];
        if (a && b) cv::line(projection, *a, *b, cv::Scalar(40, 220, 40), 1, cv::LINE_AA);
      }
    }
  }
  core::AtomicDirectory dir(output_dir);
  io::WritePly(dir.path() / "regions.ply", cloud);
  io::WritePlyMesh(dir.path() / "features.ply", surfaces);
  if (!curve.h_total.empty()) {
    report::BarChart chart;
    chart.title = "Weighted total entropy of the normal-angle split (minimum at " +
                  std::to_string(curve.best_deg).substr(0, 5) + " deg)";
    chart.x_label = "angle threshold [deg]";
    chart.y_label = "H_total - min [bits]";
    chart.x_min = curve.threshold_deg.front() - kAngleStep_deg;
    chart.x_max = curve.threshold_deg.back();
    for (double h : curve.h_total) chart.values.push_back(h - curve.best_h);
    chart.markers.push_back(curve.best_deg);
    report::WriteBarChartPng(dir.path() / "entropy.png", chart);
  }
  if (with_photo && !cv::imwrite((dir.path() / "projection.png").string(), projection)) {
    throw Error("cannot write " + (output_dir / "projection.png").string());
  }
  dir.Commit();

  nlohmann::json results;
  results["points"] = cloud.size();
  results["angle_threshold_deg"] = angle;
  results["angle_from_entropy"] = o.angle_deg <= 0.0;
  if (!curve.h_total.empty()) results["entropy_min_bits"] = curve.best_h;
  results["regions"] = regions.size.size();
  results["grown_regions"] = grown_regions;
  results["merge_planes"] = o.merge_planes;
  results["unlabelled_points"] = unlabelled;
  results["feature_points"] = feature_points;
  results["feature_objects"] = objects;
  nlohmann::json largest = nlohmann::json::array();
  std::vector<int> idx(regions.size.size());
  std::iota(idx.begin(), idx.end(), 0);
  std::sort(idx.begin(), idx.end(), [&](int a, int b) { return regions.size[static_cast<std::size_t>(a)] > regions.size[static_cast<std::size_t>(b)]; });
  for (std::size_t i = 0; i < std::min<std::size_t>(idx.size(), 12); ++i) {
    const auto r = static_cast<std::size_t>(idx[i]);
    largest.push_back({{"region", r}, {"points", regions.size[r]}, {"entropy", regions.entropy[r]}, {"feature", regions.feature[r] != 0}});
  }
  results["largest_regions"] = largest;
  return results;
}

}  // namespace tk::fusion
