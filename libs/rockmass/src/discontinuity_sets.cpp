#include "tk/rockmass/discontinuity_sets.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <functional>

#include "tk/core/error.hpp"
#include "tk/rockmass/triangle_normals.hpp"
#include "tk/rockmass/triangle_relief.hpp"

namespace tk::rockmass {

// The relief (planar_patches.hpp) of a smooth patch, in patch distances.
constexpr double kSmoothRelief = 0.2;
// Triangles: the radius of the neighbourhood whose relief a triangle carries (triangle_relief.hpp)
// and the relief of a smooth one, in patch distances (2 cm and 0.01 mm by default), chosen on the
// exact meshes of `synth face`'s default face and awkward scene: there a joint triangle has none
// (under 1 micrometre) unless its neighbourhood reaches across an edge onto another surface,
// while 95 % of the fresh fracture's area has over 0.016 mm (its roughness waves are 8 cm and
// longer: smooth at that radius, not flat). On a mesh coarser than the radius a neighbourhood is
// the triangle alone, whose relief is 0 (its say stays its area).
constexpr double kTriangleReliefRadius = 2.0;
constexpr double kSmoothTriangleRelief = 0.001;
// Triangles: the normal noise (triangle_normals.hpp) that averaging over a neighbourhood brings
// the triangles' normals down to before they are clustered, chosen on the noisy resampled meshes
// of the default face and the awkward scene (docs/structplanes.md "Noisy triangles"); an exact
// mesh shows 0.3 deg and keeps its normals.
constexpr double kSmoothedNormalNoiseDeg = 1.5;

namespace {

// The say of an element in where its set is taken to lie and how wide it is while the elements
// are labelled (sphere_clustering.hpp ClusterAxes centre_weights): 1 up to a relief of
// `smooth_m`, then falling as 1 / relief^2.
double SmoothWeight(double relief_m, double smooth_m) {
  return relief_m <= smooth_m ? 1.0 : (smooth_m / relief_m) * (smooth_m / relief_m);
}

// The triangles of a mesh as the triangles path clusters them: their normals, averaged over a
// neighbourhood where the mesh is noisy.
struct TriangleNormals {
  double noise_deg = 0, radius_m = 0;
  std::vector<Eigen::Vector3d> normals;  // empty: the faces' own
};

// The analysis on elements (faces of a mesh or points of a cloud: the face_* fields of
// `measures`); `grow` gives the planar patches, `triangle_reliefs` (when given) the relief of each
// element's neighbourhood and `triangle_normals` (when given) the normals for the triangles path.
StructPlanesResult AnalyseElements(std::size_t nf, const MeshMeasures& measures, const LevelFrame& frame,
                                   const StructPlaneOptions& options,
                                   const std::vector<unsigned char>* high_mask, core::Rng& rng,
                                   const std::function<PlanarPatches()>& grow,
                                   const std::function<std::vector<double>(double radius_m)>& triangle_reliefs,
                                   const std::function<TriangleNormals()>& triangle_normals) {
  std::string why;
  if (!options.Check(&why)) throw UsageError(why);
  if (!(measures.total_area > 0)) throw Error("the mesh has no face with a positive area");
  if (high_mask && high_mask->size() != nf) {
    throw Error("the high-curvature mask has " + std::to_string(high_mask->size()) +
                " faces, the mesh " + std::to_string(nf));
  }
  StructPlanesResult r;
  r.total_area_m2 = measures.total_area;

  const Eigen::Vector3d up_model = frame.enu_from_model.transpose() * Eigen::Vector3d::UnitZ();
  const FaceAxes axes = FaceAxesSeenFromTunnel(measures, up_model, options.out_direction_model);
  const Eigen::Vector3d out = axes.out;
  r.out_direction_model = out;

  // A plane's pole: its normal turned out of the rock, in east-north-up.
  const auto pole_of = [&](const Eigen::Vector3d& normal) -> Eigen::Vector3d {
    return frame.enu_from_model * (normal.dot(out) < 0 ? Eigen::Vector3d(-normal) : normal);
  };

  r.face_orientation.resize(nf);
  std::vector<Eigen::Vector3d> face_poles(nf, Eigen::Vector3d::Zero());
  for (std::size_t f = 0; f < nf; ++f) {
    face_poles[f] = pole_of(measures.face_normals[f]);
    if (face_poles[f].norm() > 0) r.face_orientation[f] = geometry::OrientationFromNormal(face_poles[f]);
  }
  std::vector<int> face_element(nf);
  std::vector<Eigen::Vector3d> poles;
  std::vector<double> weights;
  std::vector<std::size_t> element_patch_count;
  std::vector<double> grown_weights;  // patches: area without the rims (planar_patches.hpp)
  std::vector<double> centre_weights;  // area x SmoothWeight
  if (options.elements == PlaneElements::kPatches) {
    const PlanarPatches patches = grow();
    face_element = patches.face_patch;
    for (const auto& p : patches.patches) {
      poles.push_back(pole_of(p.normal));
      weights.push_back(p.area_m2);
      grown_weights.push_back(p.grown_area_m2);
      centre_weights.push_back(p.area_m2 * SmoothWeight(p.relief_m, kSmoothRelief * options.patches.max_distance_m));
    }
    r.patches = patches.patches.size();
    r.small_patch_area_share = patches.small_patch_area_m2 / measures.total_area;
  } else {
    for (std::size_t f = 0; f < nf; ++f) face_element[f] = static_cast<int>(f);
    poles = face_poles;
    if (triangle_normals) {
      // The clustered poles only: face_orientation stays each face's own.
      const TriangleNormals smoothed = triangle_normals();
      r.triangle_normal_noise_deg = smoothed.noise_deg;
      r.normal_smoothing_radius_m = smoothed.radius_m;
      for (std::size_t f = 0; f < smoothed.normals.size(); ++f) poles[f] = pole_of(smoothed.normals[f]);
    }
    weights = measures.face_areas;
    if (triangle_reliefs) {
      const double d = options.patches.max_distance_m;
      const std::vector<double> relief = triangle_reliefs(kTriangleReliefRadius * d);
      centre_weights.resize(nf);
      for (std::size_t f = 0; f < nf; ++f) {
        centre_weights[f] = measures.face_areas[f] * SmoothWeight(relief[f], kSmoothTriangleRelief * d);
      }
    }
  }
  const SphereClustering clustering = ClusterAxes(poles, weights, options.clustering, rng,
                                                  centre_weights.empty() ? nullptr : &centre_weights);
  r.face_set.assign(nf, -1);
  for (std::size_t f = 0; f < nf; ++f) {
    if (face_element[f] >= 0) r.face_set[f] = clustering.label[face_element[f]];
  }
  r.iterations = clustering.iterations;
  r.likelihood_rounds = clustering.likelihood_rounds;
  std::vector<std::size_t> set_patches(clustering.clusters.size(), 0);
  if (options.elements == PlaneElements::kPatches) {
    for (int label : clustering.label) {
      if (label >= 0) ++set_patches[label];
    }
  }

  const Eigen::Vector3d& right = axes.right;
  const Eigen::Vector3d& face_up = axes.up;
  double rmin = 1e300, rmax = -1e300, umin = 1e300, umax = -1e300;
  for (std::size_t f = 0; f < nf; ++f) {
    if (measures.face_areas[f] <= 0) continue;
    const double a = measures.face_centroids[f].dot(right), b = measures.face_centroids[f].dot(face_up);
    rmin = std::min(rmin, a), rmax = std::max(rmax, a);
    umin = std::min(umin, b), umax = std::max(umax, b);
  }
  const double rspan = std::max(rmax - rmin, 1e-12), uspan = std::max(umax - umin, 1e-12);

  r.sets.resize(clustering.clusters.size());
  double noise_area = 0;
  std::vector<double> overlap_area(r.sets.size(), 0.0);
  for (std::size_t f = 0; f < nf; ++f) {
    const double area = measures.face_areas[f];
    const int s = r.face_set[f];
    if (s < 0) {
      noise_area += area;
      continue;
    }
    auto& set = r.sets[s];
    set.area_m2 += area;
    ++set.facets;
    set.centroid_model += area * measures.face_centroids[f];
    const double x = (measures.face_centroids[f].dot(right) - rmin) / rspan;
    const double y = (measures.face_centroids[f].dot(face_up) - umin) / uspan;
    const int band = std::clamp(static_cast<int>((1.0 - y) * 4.0), 0, 3);
    const int column = std::clamp(static_cast<int>(x * 3.0), 0, 2);
    set.vertical_share[band] += area;
    set.horizontal_share[column] += area;
    if (high_mask && (*high_mask)[f]) overlap_area[s] += area;
  }
  r.noise_area_share = noise_area / measures.total_area;
  double clustered_weight = 0;
  for (double w : weights) clustered_weight += w > 0 ? w : 0.0;
  r.background_area_share = clustering.background_share * clustered_weight / measures.total_area;
  for (std::size_t s = 0; s < r.sets.size(); ++s) {
    auto& set = r.sets[s];
    const auto& c = clustering.clusters[s];
    set.id = static_cast<int>(s);
    set.patches = set_patches[s];
    Eigen::Vector3d mean_axis = c.mean_axis;
    if (options.elements == PlaneElements::kPatches && options.patches.rim_rings > 0) {
      // The rims joined by their position, not their normal: they weigh in the clustering and
      // the share, but the mean is the robust mean of the member patches by their grown areas.
      std::vector<Eigen::Vector3d> member_poles;
      std::vector<double> member_weights;
      for (std::size_t i = 0; i < poles.size(); ++i) {
        if (clustering.label[i] != static_cast<int>(s)) continue;
        member_poles.push_back(poles[i]);
        member_weights.push_back(grown_weights[i]);
      }
      mean_axis = RobustMeanAxis(member_poles, member_weights);
    }
    set.mean = geometry::OrientationFromNormal(mean_axis);
    set.fisher_k = c.fisher_k;
    const Eigen::Vector3d out_enu = (frame.enu_from_model * out).normalized();
    set.face_angle_deg = std::acos(std::min(1.0, std::abs(mean_axis.normalized().dot(out_enu)))) * 180.0 / M_PI;
    set.face_parallel = set.face_angle_deg < kFaceParallelDeg;
    set.cone63_deg = c.cone63_deg;
    set.rms_angle_deg = c.rms_angle_deg;
    set.area_share = set.area_m2 / measures.total_area;
    if (set.area_m2 > 0) {
      set.centroid_model /= set.area_m2;
      for (auto& v : set.vertical_share) v /= set.area_m2;
      for (auto& h : set.horizontal_share) h /= set.area_m2;
      if (high_mask) set.overlap_ratio = overlap_area[s] / set.area_m2;
    }
    set.centroid_right = (set.centroid_model.dot(right) - rmin) / rspan;
    set.centroid_up = (set.centroid_model.dot(face_up) - umin) / uspan;
    set.vertical_zone =
        kVerticalZones[std::clamp(static_cast<int>((1.0 - set.centroid_up) * 4.0), 0, 3)];
    set.horizontal_zone =
        kHorizontalZones[std::clamp(static_cast<int>(set.centroid_right * 3.0), 0, 2)];
  }
  return r;
}

}  // namespace

StructPlanesResult AnalyseDiscontinuities(const io::TriangleMesh& mesh,
                                          const MeshMeasures& measures, const LevelFrame& frame,
                                          const StructPlaneOptions& options,
                                          const std::vector<unsigned char>* high_mask,
                                          core::Rng& rng) {
  std::vector<std::vector<int>> neighbours;  // FaceNeighbours, for the triangles path
  const auto face_neighbours = [&]() -> const std::vector<std::vector<int>>& {
    if (neighbours.empty()) neighbours = FaceNeighbours(mesh);
    return neighbours;
  };
  return AnalyseElements(
      mesh.faces.size(), measures, frame, options, high_mask, rng,
      [&] { return GrowPlanarPatches(mesh, measures, options.patches); },
      [&](double radius_m) { return TriangleReliefs(mesh, measures, face_neighbours(), radius_m); },
      [&] {
        TriangleNormals t;
        t.noise_deg = TriangleNormalNoiseDeg(measures, face_neighbours());
        const std::size_t faces = mesh.faces.size() - measures.degenerate_faces;
        const double mean_area = faces > 0 ? measures.total_area / static_cast<double>(faces) : 0.0;
        t.radius_m = NormalSmoothingRadius(t.noise_deg, mean_area, kSmoothedNormalNoiseDeg);
        if (t.radius_m > 0) t.normals = SmoothedFaceNormals(measures, face_neighbours(), t.radius_m);
        return t;
      });
}

StructPlanesResult AnalyseDiscontinuities(const CloudElements& cloud, const LevelFrame& frame,
                                          const StructPlaneOptions& options,
                                          const std::vector<unsigned char>* high_mask,
                                          core::Rng& rng) {
  return AnalyseElements(cloud.measures.face_areas.size(), cloud.measures, frame, options, high_mask, rng,
                         [&] { return GrowPlanarPatches(cloud.neighbours, cloud.measures, options.patches, true); },
                         nullptr, nullptr);
}

std::array<unsigned char, 3> OrientationColour(const Orientation& o) {
  const double h = std::fmod(o.dip_direction_deg, 360.0) / 60.0;
  const double s = std::clamp(o.dip_deg / 90.0, 0.0, 1.0);
  const int sector = static_cast<int>(std::floor(h)) % 6;
  const double frac = h - std::floor(h);
  const double p = 1 - s, q = 1 - s * frac, t = 1 - s * (1 - frac);
  double rgb[3];
  switch (sector) {
    case 0: rgb[0] = 1, rgb[1] = t, rgb[2] = p; break;
    case 1: rgb[0] = q, rgb[1] = 1, rgb[2] = p; break;
    case 2: rgb[0] = p, rgb[1] = 1, rgb[2] = t; break;
    case 3: rgb[0] = p, rgb[1] = q, rgb[2] = 1; break;
    case 4: rgb[0] = t, rgb[1] = p, rgb[2] = 1; break;
    default: rgb[0] = 1, rgb[1] = p, rgb[2] = q; break;
  }
  return {static_cast<unsigned char>(std::lround(255 * rgb[0])),
          static_cast<unsigned char>(std::lround(255 * rgb[1])),
          static_cast<unsigned char>(std::lround(255 * rgb[2]))};
}

}  // namespace tk::rockmass
