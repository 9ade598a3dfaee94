// structplanes' analysis on the true mesh of `synth face`: joint sets of known orientation and
// area share (docs/synth.md "face"), on the exact mesh and on a noisy copy.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <cmath>
#include <functional>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <tuple>

#include "tk/core/error.hpp"
#include "tk/core/random.hpp"
#include "tk/rockmass/cloud_elements.hpp"
#include "tk/rockmass/discontinuity_sets.hpp"
#include "tk/rockmass/mesh_selection.hpp"
#include "tk/synth/face_scene.hpp"

namespace tk::rockmass {
namespace {

constexpr double kOrientationToleranceDeg = 3.0;  // the bar
constexpr double kShareTolerance = 0.02;          // 2 percentage points (the bar)
// A found set within this angle of a true set is a piece of it: a set found whole has one.
constexpr double kSameSetDeg = 15.0;
constexpr double kResampleCellM = 0.03;  // 1.5 mesh steps

double AxialAngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::min(1.0, std::abs(a.normalized().dot(b.normalized())))) * 180 / M_PI;
}

struct Scene {
  synth::FaceScene scene;
  io::TriangleMesh face;  // region 0 only
};

Scene MakeScene(const synth::FaceSceneOptions& options) {
  Scene out;
  out.scene = synth::BuildFaceScene(options);
  out.face = SelectFaces(out.scene.mesh, "region", synth::kRegionFace, "synth face");
  return out;
}

const Scene& DefaultScene() {
  static const Scene s = MakeScene(synth::FaceSceneOptions{});
  return s;
}

// A sub-horizontal set and one straddling dip direction 0/360.
const Scene& AwkwardScene() {
  static const Scene s = [] {
    synth::FaceSceneOptions o;
    o.joint_sets = {{10.0, 200.0, 0.45}, {55.0, 358.0, 0.5}, {70.0, 100.0, 0.6}};
    o.seed = 3;
    return MakeScene(o);
  }();
  return s;
}

// The mesh resampled by vertex clustering on a grid of `cell_m` (the marching-tetrahedra slivers
// merge into triangles of about a cell) with 2 mm of vertex noise: a stand-in for a mesh from
// photogrammetry.
// `labels`: per output face the `set_id` of the input face it came from (the first one).
io::TriangleMesh NoisyResampled(const io::TriangleMesh& mesh, double cell_m, std::vector<int>* labels = nullptr) {
  const io::ScalarField* set_id = mesh.FindFaceField("set_id");
  std::map<std::array<std::int64_t, 3>, int> cluster_of_cell;
  std::vector<int> cluster(mesh.vertices.positions.size());
  std::vector<Eigen::Vector3d> sum;
  std::vector<int> count;
  for (std::size_t v = 0; v < mesh.vertices.positions.size(); ++v) {
    const Eigen::Vector3d& p = mesh.vertices.positions[v];
    const std::array<std::int64_t, 3> key = {static_cast<std::int64_t>(std::floor(p.x() / cell_m)),
                                             static_cast<std::int64_t>(std::floor(p.y() / cell_m)),
                                             static_cast<std::int64_t>(std::floor(p.z() / cell_m))};
    auto [it, inserted] = cluster_of_cell.emplace(key, static_cast<int>(sum.size()));
    if (inserted) {
      sum.push_back(Eigen::Vector3d::Zero());
      count.push_back(0);
    }
    cluster[v] = it->second;
    sum[it->second] += p;
    ++count[it->second];
  }
  io::TriangleMesh out;
  core::Rng rng(7);
  for (std::size_t c = 0; c < sum.size(); ++c) {
    out.vertices.positions.push_back(sum[c] / count[c] +
                                     0.002 * Eigen::Vector3d(rng.Normal(), rng.Normal(), rng.Normal()));
  }
  std::set<std::array<int, 3>> seen;
  for (std::size_t fi = 0; fi < mesh.faces.size(); ++fi) {
    const auto& f = mesh.faces[fi];
    const Eigen::Vector3i t(cluster[f[0]], cluster[f[1]], cluster[f[2]]);
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) continue;
    std::array<int, 3> key = {t[0], t[1], t[2]};
    std::sort(key.begin(), key.end());
    if (seen.insert(key).second) {
      out.faces.push_back(t);
      if (labels) labels->push_back(static_cast<int>(set_id->values[fi]));
    }
  }
  return out;
}

std::string Describe(const StructPlanesResult& result) {
  std::ostringstream out;
  for (const auto& s : result.sets) {
    out << " [" << s.mean.dip_deg << "/" << s.mean.dip_direction_deg << " share " << s.area_share
        << "]";
  }
  return out.str();
}

void ExpectTrueSetsFound(const io::TriangleMesh& face, const std::vector<synth::JointSetTruth>& truth,
                         PlaneElements elements, double patch_angle_deg, bool check_shares = true) {
  StructPlaneOptions options;
  options.elements = elements;
  options.patches.max_angle_deg = patch_angle_deg;
  core::Rng rng(1);
  const auto measures = ComputeMeshMeasures(face);
  auto frame = geometry::ModelFrame();  // synth writes x east, y north, z up
  frame.georeferenced = true;
  const auto result = AnalyseDiscontinuities(face, measures, frame, options, nullptr, rng);
  const std::string found = Describe(result);
  std::ostringstream true_sets;
  for (const auto& t : truth) {
    true_sets << " [" << t.spec.dip_deg << "/" << t.spec.dip_direction_deg << " share "
              << t.area_share << "]";
  }
  // --gtest_output=xml shows the numbers (docs/structplanes.md quotes them).
  ::testing::Test::RecordProperty("true_sets", true_sets.str());
  ::testing::Test::RecordProperty("found_sets", found);
  for (const auto& t : truth) {
    const std::string name = std::to_string(t.spec.dip_deg) + "/" +
                             std::to_string(t.spec.dip_direction_deg) + " share " +
                             std::to_string(t.area_share) + "; found" + found;
    const DiscontinuitySet* best = nullptr;
    double best_angle = 180;
    int pieces = 0;
    for (const auto& s : result.sets) {
      const double a = AxialAngleDeg(geometry::NormalFromOrientation(s.mean), t.normal);
      pieces += a < kSameSetDeg;
      if (a < best_angle) best_angle = a, best = &s;
    }
    ASSERT_NE(best, nullptr);
    EXPECT_LT(best_angle, kOrientationToleranceDeg) << "true set " << name;
    if (check_shares) {
      EXPECT_NEAR(best->area_share, t.area_share, kShareTolerance) << "true set " << name;
    }
    EXPECT_EQ(pieces, 1) << "true set " << name;
  }
}

TEST(SynthFaceSets, ExactMeshPatches) {
  const auto& s = DefaultScene();
  ExpectTrueSetsFound(s.face, s.scene.sets, PlaneElements::kPatches, 5.0);
}

TEST(SynthFaceSets, ExactMeshTriangles) {
  const auto& s = DefaultScene();
  ExpectTrueSetsFound(s.face, s.scene.sets, PlaneElements::kTriangles, 5.0, false);
}

// Measured 11.47 / 13.76 / 7.77 % (truth 10.41 / 12.29 / 7.10 %; 11.54 / 13.67 / 7.83 % before a
// triangle's say fell with its neighbourhood's relief): the chamfers along the creases lie between
// a set and its neighbours. Before the robust set centre (sphere_clustering.cpp RobustCentre), on
// the face before pull-outs stopped leaving walls, the 80/340 set took 8.97 % (truth 6.71 %),
// fracture triangles tilted towards it.
TEST(SynthFaceSets, ExactMeshTrianglesShares) {
  const auto& s = DefaultScene();
  ExpectTrueSetsFound(s.face, s.scene.sets, PlaneElements::kTriangles, 5.0, true);
}

TEST(SynthFaceSets, NoisyMeshPatches) {
  // 2 mm of vertex noise on 3 cm triangles tilts them by ~5 deg: patches need a wider angle.
  const auto& s = DefaultScene();
  ExpectTrueSetsFound(NoisyResampled(s.face, kResampleCellM), s.scene.sets,
                      PlaneElements::kPatches, 15.0, false);
}

// Measured 9.59 / 10.83 / 6.55 % (truth 10.28 / 11.63 / 6.71 %). Before the robust set centre the
// 80/340 set took 8.94 % and lay 2.5 deg off (79.40/342.44): two fracture patches 9 deg from it.
TEST(SynthFaceSets, NoisyMeshPatchesShares) {
  const auto& s = DefaultScene();
  ExpectTrueSetsFound(NoisyResampled(s.face, kResampleCellM), s.scene.sets,
                      PlaneElements::kPatches, 15.0, true);
}

// The default sets on a face of another seed, where the fresh fracture holds large patches
// 5 deg from the 80/340 set (83-85/347): a scene no default was chosen on.
const Scene& SecondSeedScene() {
  static const Scene s = [] {
    synth::FaceSceneOptions o;
    o.seed = 2;
    return MakeScene(o);
  }();
  return s;
}

TEST(SynthFaceSets, ExactMeshPatchesOfAFaceOfAnotherSeed) {
  const auto& s = SecondSeedScene();
  ExpectTrueSetsFound(s.face, s.scene.sets, PlaneElements::kPatches, 5.0);
}

// The share bar is met since a patch's say in its set's centre falls with its relief
// (discontinuity_sets.cpp SmoothWeight): measured 20.0 / 6.4 / 7.0 % (truth 20.3 / 7.0 / 7.2 %),
// 80/340 at 79.71/339.86. Before, the 80/340 set took four fracture patches 6.6-9.3 deg from it
// (83-85/347, 6.5 % of the area, reliefs of 2.8-5.4 mm against 1.3 mm at most for the joint
// patches), 13.5 % at 80.95/342.54.
TEST(SynthFaceSets, NoisyMeshPatchesOfAFaceOfAnotherSeed) {
  const auto& s = SecondSeedScene();
  ExpectTrueSetsFound(NoisyResampled(s.face, kResampleCellM), s.scene.sets, PlaneElements::kPatches, 15.0);
}

// The triangles of the face of another seed (SecondSeedScene), which the triangle relief's
// constants were not chosen on: every true set within 3 deg, its share within 2 points of the
// truth. Measured 60.00/180.00 22.46 %, 70.00/30.00 8.44 %, 80.01/340.00 8.55 % (truth 20.90 /
// 7.27 / 7.63 %). Before a triangle's say in its set's centre and spread fell with the relief of
// its neighbourhood (discontinuity_sets.cpp kSmoothTriangleRelief), ISODATA ran all 100
// iterations and 70/030 was left as noise, while 80/340 held 7.8 points of non-joint area
// (80.53/340.95, 15.43 %).
TEST(SynthFaceSets, ExactMeshTrianglesOfAFaceOfAnotherSeed) {
  const auto& s = SecondSeedScene();
  ExpectTrueSetsFound(s.face, s.scene.sets, PlaneElements::kTriangles, 5.0, true);
}

TEST(SynthFaceSets, SubHorizontalAndNorthDippingSetsAreFoundWhole) {
  const auto& s = AwkwardScene();
  ExpectTrueSetsFound(s.face, s.scene.sets, PlaneElements::kPatches, 5.0);
}

TEST(SynthFaceSets, SubHorizontalAndNorthDippingSetsAreFoundWholeOnTheNoisyMesh) {
  const auto& s = AwkwardScene();
  ExpectTrueSetsFound(NoisyResampled(s.face, kResampleCellM), s.scene.sets,
                      PlaneElements::kPatches, 15.0);
}

// The triangles of the noisy resampled meshes (3 cm triangles, 2 mm of vertex noise: a joint set's
// own triangles spread 16-18 deg, over the 15 deg split spread). ISODATA splits such a set and the
// halves' descendants are merged back; a cluster whose split was undone is not split again
// (sphere_clustering.cpp SplitHistory). Before, split and merge alternated until the 100-iteration
// cap on the default and seed-2 faces; then 8, 10 and 2 iterations (default, seed 2, awkward).
// With the normals averaged over 4.2-4.4 cm (triangle_normals.hpp) it took 2, 23 and 3, and the
// face of seed 7 ran to the cap again: a broad cluster split, one half split again, both quarters
// were discarded under the minimum share and the other half split anew, in a cycle of four
// iterations. Now that the undo also looks one generation up (a split whose halves are all
// discarded): 2, 4, 3 and 9 (seed 9, which also hit the cap: 5), the sets unchanged. The
// likelihood relabelling after them ends when no label changes: 10, 17, 3 and 7 rounds (it ran a
// fixed 3 before, while on the face of seed 2 hundreds of labels a round still changed).
TEST(SynthFaceSets, NoisyMeshTrianglesIsodataConverges) {
  synth::FaceSceneOptions seventh;
  seventh.seed = 7;
  const Scene seventh_scene = MakeScene(seventh);
  for (const Scene* s : {&DefaultScene(), &SecondSeedScene(), &AwkwardScene(), &seventh_scene}) {
    const auto noisy = NoisyResampled(s->face, kResampleCellM);
    StructPlaneOptions options;
    options.elements = PlaneElements::kTriangles;
    core::Rng rng(1);
    auto frame = geometry::ModelFrame();
    frame.georeferenced = true;
    const auto r = AnalyseDiscontinuities(noisy, ComputeMeshMeasures(noisy), frame, options, nullptr, rng);
    EXPECT_LT(r.iterations, options.clustering.max_iterations) << Describe(r);
    EXPECT_LT(r.likelihood_rounds, kMaxLikelihoodRounds) << Describe(r);
  }
}

// The bars on those triangles, met on all three faces. Measured (truth in brackets): default
// 60.09/179.92 10.07 % [10.41], 70.02/29.95 12.49 % [12.29], 79.98/339.94 6.69 % [7.10]; awkward
// 10.04/200.24 13.73 % [13.46], 55.05/357.96 13.69 % [12.48] (+1.22, the closest to the bar),
// 70.12/100.05 8.41 % [8.55]; seed 2 60.07/180.00 20.22 % [20.90], 70.16/29.77 7.40 % [7.27],
// 80.16/340.15 8.18 % [7.63], each whole. The triangles' normals are averaged over a neighbourhood
// sized from the measured normal noise (discontinuity_sets.cpp kSmoothedNormalNoiseDeg, chosen on
// the default and awkward faces), and the likelihood relabelling runs until no label changes
// (sphere_clustering.hpp kMaxLikelihoodRounds), dropping a cluster that it leaves under the
// minimum share. Before, after a fixed 3 rounds, seed 2's 80/340 lay at 80.77/341.23 (1.44 deg)
// with 11.75 % (+4.12 points, 4.73 of fracture and crease triangles: its fracture holds surfaces
// 5-7 deg from the set, which the first rounds' spread, widened by them, let in), the default
// face's at 7.29 %; the awkward scene was the same. Before the averaging (each triangle's own
// normal): default 80/340 78.37/340.94 (1.87 deg) 11.53 % (+4.43), seed 2 79.30/340.31 13.04 %
// (+5.41), awkward 70/100 in two pieces (69.04/101.29 7.75 % and 79.90/90.51 2.03 %).
TEST(SynthFaceSets, NoisyMeshTrianglesFindTheTrueSets) {
  for (const Scene* s : {&DefaultScene(), &SecondSeedScene(), &AwkwardScene()}) {
    ExpectTrueSetsFound(NoisyResampled(s->face, kResampleCellM), s->scene.sets, PlaneElements::kTriangles, 15.0);
  }
}

// ---------------------------------------------------------------- the face as a point cloud

constexpr double kCloudShareTolerance = 0.02;       // 2 points of the truth
constexpr double kCloudVsMeshDeg = 1.0;             // the mesh path's sets within 1 deg ...
constexpr double kCloudVsMeshShare = 0.01;          // ... and 1 point
constexpr double kReportedSetShare = 0.02;          // sets compared between the two paths

// The face mesh sampled as a scanner delivers it (with `set_of_point`, each point's `set_id`, that
// of the triangle it was sampled from): about 2 cm spacing at the near side thinning to
// 3.4 cm at the far side (2.9x fewer points a square metre), Gaussian noise of 2 mm growing to
// 5 mm across the face, three round holes, an occluded strip without points, and a far corner
// with a quarter of the density at 5 mm.
std::vector<Eigen::Vector3d> ScannedCloud(const io::TriangleMesh& face, std::uint64_t seed,
                                          double* sampled_area_m2, std::vector<int>* set_of_point = nullptr,
                                          std::vector<int>* face_of_point = nullptr) {
  *sampled_area_m2 = 0;
  const io::ScalarField* set_id = face.FindFaceField("set_id");
  const auto& v = face.vertices.positions;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : v) mean += p;
  mean /= static_cast<double>(v.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : v) cov += (p - mean) * (p - mean).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
  const Eigen::Vector3d e_u = es.eigenvectors().col(2), e_v = es.eigenvectors().col(1);
  double umin = 1e300, umax = -1e300, vmin = 1e300, vmax = -1e300;
  for (const auto& p : v) {
    umin = std::min(umin, (p - mean).dot(e_u)), umax = std::max(umax, (p - mean).dot(e_u));
    vmin = std::min(vmin, (p - mean).dot(e_v)), vmax = std::max(vmax, (p - mean).dot(e_v));
  }
  const std::array<Eigen::Vector2d, 3> holes = {Eigen::Vector2d(0.2, 0.3), Eigen::Vector2d(0.55, 0.7),
                                                Eigen::Vector2d(0.8, 0.25)};
  core::Rng rng(seed);
  std::vector<Eigen::Vector3d> out;
  for (std::size_t fi = 0; fi < face.faces.size(); ++fi) {
    const auto& f = face.faces[fi];
    const Eigen::Vector3d a = v[f[0]], b = v[f[1]], c = v[f[2]];
    const double area = 0.5 * (b - a).cross(c - a).norm();
    const Eigen::Vector3d g = (a + b + c) / 3.0 - mean;
    const double u = (g.dot(e_u) - umin) / (umax - umin), w = (g.dot(e_v) - vmin) / (vmax - vmin);
    if (u > 0.40 && u < 0.45) continue;  // occluded strip
    bool in_hole = false;
    for (const auto& h : holes) in_hole |= (Eigen::Vector2d(u, w) - h).norm() < 0.05;
    if (in_hole) continue;
    double density = (0.35 + 0.65 * (1.0 - u)) / (0.02 * 0.02);
    double noise = 0.002 + 0.003 * u;
    if (u > 0.75 && w > 0.75) density *= 0.25, noise = 0.005;  // far corner
    *sampled_area_m2 += area;
    const double expected = area * density;
    int count = static_cast<int>(std::floor(expected));
    if (rng.Uniform(0.0, 1.0) < expected - count) ++count;
    for (int i = 0; i < count; ++i) {
      double r1 = rng.Uniform(0.0, 1.0), r2 = rng.Uniform(0.0, 1.0);
      if (r1 + r2 > 1) r1 = 1 - r1, r2 = 1 - r2;
      out.push_back(a + r1 * (b - a) + r2 * (c - a) +
                    noise * Eigen::Vector3d(rng.Normal(), rng.Normal(), rng.Normal()));
      if (set_of_point) set_of_point->push_back(static_cast<int>(set_id->values[fi]));
      if (face_of_point) face_of_point->push_back(static_cast<int>(fi));
    }
  }
  return out;
}

StructPlanesResult AnalyseCloud(const std::vector<Eigen::Vector3d>& cloud, CloudElements* elements,
                                const CloudElementOptions& cloud_options = {}, double* elements_s = nullptr,
                                const bool* background = nullptr) {
  const auto start = std::chrono::steady_clock::now();
  *elements = ComputeCloudElements(cloud, cloud_options, "scan");
  if (elements_s) *elements_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  StructPlaneOptions options;
  options.patches.max_angle_deg = DefaultPatchAngleDeg(elements->normal_noise_deg);
  if (background) options.clustering.uniform_background = *background;
  core::Rng rng(1);
  auto frame = geometry::ModelFrame();
  frame.georeferenced = true;
  return AnalyseDiscontinuities(*elements, frame, options, nullptr, rng);
}

// One scan of `face` (ScannedCloud with noise seed `seed`) through the cloud path, with the
// triangle each point was sampled from.
struct Scan {
  CloudElements elements;
  std::vector<int> face_of_point;
  StructPlanesResult result;
};

Scan ScanAndAnalyse(const io::TriangleMesh& face, std::uint64_t seed) {
  Scan scan;
  double sampled_area = 0;
  scan.result = AnalyseCloud(ScannedCloud(face, seed, &sampled_area, nullptr, &scan.face_of_point), &scan.elements);
  return scan;
}

// The scanned cloud and both paths' results, computed once for the tests below.
struct CloudAndMesh {
  std::size_t points = 0;
  CloudElements elements;
  StructPlanesResult cloud, mesh;
};
const CloudAndMesh& ScannedFace() {
  static const CloudAndMesh r = [] {
    CloudAndMesh out;
    const auto& s = DefaultScene();
    double sampled_area = 0;
    const auto cloud = ScannedCloud(s.face, 5, &sampled_area);
    out.points = cloud.size();
    out.cloud = AnalyseCloud(cloud, &out.elements);
    StructPlaneOptions options;
    core::Rng rng(1);
    auto frame = geometry::ModelFrame();
    frame.georeferenced = true;
    out.mesh = AnalyseDiscontinuities(s.face, ComputeMeshMeasures(s.face), frame, options, nullptr, rng);
    return out;
  }();
  return r;
}

// The best match of a pole among `sets` (angle, set).
const DiscontinuitySet* Nearest(const StructPlanesResult& r, const Eigen::Vector3d& pole, double* angle,
                                int* pieces = nullptr) {
  const DiscontinuitySet* best = nullptr;
  *angle = 180;
  if (pieces) *pieces = 0;
  for (const auto& set : r.sets) {
    const double a = AxialAngleDeg(geometry::NormalFromOrientation(set.mean), pole);
    if (pieces) *pieces += a < kSameSetDeg;
    if (a < *angle) *angle = a, best = &set;
  }
  return best;
}

// The share of the mesh path's `set` in the area a scan covers: each point of the scan carries
// the label the mesh path gave the triangle it was sampled from, and weighs its area in the cloud
// path (the holes and the occluded strip of ScannedCloud leave some sets less of their area than
// they have on the whole face: on the face of another seed 70/030 keeps 6.3-6.6 % of the scans'
// area against its 7.3 % of the face's).
double MeshShareOnScan(const StructPlanesResult& mesh, const DiscontinuitySet& set,
                       const std::vector<int>& face_of_point, const CloudElements& elements) {
  double in = 0, total = 0;
  for (std::size_t i = 0; i < face_of_point.size(); ++i) {
    const double a = elements.measures.face_areas[i];
    total += a;
    if (mesh.face_set[static_cast<std::size_t>(face_of_point[i])] == set.id) in += a;
  }
  return total > 0 ? in / total : 0.0;
}

// The cloud path's set nearest to true set `t`: within the bar of the truth, 1 deg of the mesh
// path's set and 1 point of its share in the area the scan covers, and (`share_vs_truth`) 2
// points of the true share.
void ExpectCloudMatchesTruthAndMesh(const StructPlanesResult& cloud, const StructPlanesResult& mesh,
                                    const synth::JointSetTruth& t, bool share_vs_truth,
                                    const std::vector<int>& face_of_point, const CloudElements& elements) {
  double angle = 0, mesh_angle = 0;
  const auto* c = Nearest(cloud, t.normal, &angle);
  const auto* m = Nearest(mesh, t.normal, &mesh_angle);
  ASSERT_NE(c, nullptr);
  ASSERT_NE(m, nullptr);
  EXPECT_LT(angle, kOrientationToleranceDeg);
  EXPECT_LT(AxialAngleDeg(geometry::NormalFromOrientation(c->mean), geometry::NormalFromOrientation(m->mean)),
            kCloudVsMeshDeg);
  if (share_vs_truth) {
    EXPECT_NEAR(c->area_share, t.area_share, kCloudShareTolerance);
  }
  const double on_scan = MeshShareOnScan(mesh, *m, face_of_point, elements);
  EXPECT_NEAR(c->area_share, on_scan, kCloudVsMeshShare)
      << "the mesh path's share of the whole face: " << m->area_share;
  std::printf("set %.0f/%.0f: cloud %.2f %%, mesh path on the scan %.2f %% (whole face %.2f %%), truth %.2f %%\n",
              t.spec.dip_deg, t.spec.dip_direction_deg, 100 * c->area_share, 100 * on_scan,
              100 * m->area_share, 100 * t.area_share);
}

TEST(SynthFaceSets, ScannedCloudFindsTheTrueSetsAndTheMeshPathsSets) {
  const auto& s = DefaultScene();
  const auto& r = ScannedFace();
  const std::string found = Describe(r.cloud), mesh_found = Describe(r.mesh);
  ::testing::Test::RecordProperty("cloud_points", std::to_string(r.points));
  ::testing::Test::RecordProperty("cloud_found_sets", found);
  ::testing::Test::RecordProperty("cloud_patch_angle_deg", std::to_string(DefaultPatchAngleDeg(r.elements.normal_noise_deg)));
  for (const auto& t : s.scene.sets) {
    SCOPED_TRACE("true set " + std::to_string(t.spec.dip_deg) + "/" + std::to_string(t.spec.dip_direction_deg) +
                 "; cloud" + found);
    double angle = 0;
    int pieces = 0;
    const auto* best = Nearest(r.cloud, t.normal, &angle, &pieces);
    ASSERT_NE(best, nullptr);
    EXPECT_LT(angle, kOrientationToleranceDeg);
    EXPECT_EQ(pieces, 1);
    EXPECT_FALSE(best->face_parallel);
  }
  // The mesh path on the exact mesh: the same sets both ways (those above 2 %), within 1 deg.
  for (const auto& [from, to, what] : {std::tuple{&r.mesh, &r.cloud, "mesh"}, std::tuple{&r.cloud, &r.mesh, "cloud"}}) {
    for (const auto& a : from->sets) {
      if (a.area_share < kReportedSetShare) continue;
      SCOPED_TRACE(std::string(what) + " set " + std::to_string(a.mean.dip_deg) + "/" +
                   std::to_string(a.mean.dip_direction_deg) + "; mesh" + mesh_found + "; cloud" + found);
      double angle = 0;
      const auto* b = Nearest(*to, geometry::NormalFromOrientation(a.mean), &angle);
      ASSERT_NE(b, nullptr);
      EXPECT_LT(angle, kCloudVsMeshDeg);
      EXPECT_EQ(b->face_parallel, a.face_parallel);
    }
  }
  // The fresh fracture (the largest set on the mesh, ~88/359) is flagged parallel to the face.
  ASSERT_FALSE(r.mesh.sets.empty());
  EXPECT_TRUE(r.mesh.sets[0].face_parallel) << mesh_found;
}

// The shares of the scanned cloud against the truth (2 points) and the mesh path (1 point), with
// the default (robust) normals: measured 9.9 / 12.2 / 7.0 % for the sets 60/180, 70/030, 80/340
// (truth 10.3 / 11.6 / 6.7 %, mesh path 10.6 / 11.8 / 6.9 %). With PCA normals 7.3 / 6.5 / 3.9 %:
// they tilt within a radius of every joint edge, so the rims stay out of the patches
// (docs/structplanes.md "Point clouds", all six scans).
TEST(SynthFaceSets, ScannedCloudSharesMatchTheTruthAndTheMeshPath) {
  const auto& s = DefaultScene();
  const auto& r = ScannedFace();
  for (const auto& t : s.scene.sets) {
    double angle = 0;
    const auto* best = Nearest(r.cloud, t.normal, &angle);
    ASSERT_NE(best, nullptr);
    EXPECT_NEAR(best->area_share, t.area_share, kCloudShareTolerance) << Describe(r.cloud);
    const auto* on_mesh = Nearest(r.mesh, t.normal, &angle);
    ASSERT_NE(on_mesh, nullptr);
    EXPECT_NEAR(best->area_share, on_mesh->area_share, kCloudVsMeshShare) << Describe(r.mesh);
  }
}

// Every true set on scans of the same face with other noise seeds, within the bar, and within
// 1 deg and 1 point of the mesh path's set. The 80/340 set (20 deg from the fresh fracture, inside
// its noise cone and only a shoulder of its density) is seeded by the clustering's tight-cap seed
// (sphere_clustering.cpp SeedOutside); without it, it merged into the fracture on seeds 3, 7 and
// 11. Measured with the robust normals: 0.02-0.59 deg from the truth, 0.05-0.58 deg from the mesh
// path (the 80/340 set 0.29-0.58; before the robust set centre 0.59-1.16, the mesh path's own
// 80/340 then 0.8 deg off the truth), shares within 0.8 points of the mesh path
// (docs/structplanes.md "Point clouds"); on today's face within 0.82 points of the mesh path's
// share of the scanned area (80/340 on scan 11: 6.38 against 7.20 %).
TEST(SynthFaceSets, ScannedCloudFindsTheTrueSetsOnEveryScan) {
  const auto& s = DefaultScene();
  const auto& mesh = ScannedFace().mesh;
  for (const std::uint64_t seed : {1, 2, 3, 5, 7, 11}) {
    const Scan scan = ScanAndAnalyse(s.face, seed);
    const auto& r = scan.result;
    for (const auto& t : s.scene.sets) {
      SCOPED_TRACE("scan seed " + std::to_string(seed) + ", true set " + std::to_string(t.spec.dip_deg) +
                   "/" + std::to_string(t.spec.dip_direction_deg) + "; cloud" + Describe(r) + "; mesh" +
                   Describe(mesh));
      ExpectCloudMatchesTruthAndMesh(r, mesh, t, false, scan.face_of_point, scan.elements);
    }
  }
}

// The table of docs/structplanes.md "Point clouds", both normal estimators on the six scans: per
// true set the found orientation (deg from the truth / from the mesh path's set) and share, and
// the angle of the normals of points sampled on joint facets from their set's true normal.
// Prints only (run with --gtest_also_run_disabled_tests).
TEST(SynthFaceSets, DISABLED_PrintScanTable) {
  const auto& s = DefaultScene();
  const auto& mesh = ScannedFace().mesh;
  for (const auto estimator : {NormalEstimator::kPca, NormalEstimator::kRobust}) {
    for (const std::uint64_t seed : {1, 2, 3, 5, 7, 11}) {
      double sampled_area = 0, seconds = 0;
      std::vector<int> labels;
      const auto cloud = ScannedCloud(s.face, seed, &sampled_area, &labels);
      CloudElementOptions cloud_options;
      cloud_options.estimator = estimator;
      CloudElements elements;
      const auto r = AnalyseCloud(cloud, &elements, cloud_options, &seconds);
      std::printf("%s seed %2d: noise %.2f mm, normal noise %.2f deg, patch angle %.2f deg, elements %.2f s |",
                  NormalEstimatorName(estimator), static_cast<int>(seed), 1000 * elements.noise_m,
                  elements.normal_noise_deg, DefaultPatchAngleDeg(elements.normal_noise_deg), seconds);
      for (const auto& t : s.scene.sets) {
        double to_truth = 0, unused = 0;
        const auto* b = Nearest(r, t.normal, &to_truth);
        const auto* m = Nearest(mesh, t.normal, &unused);
        if (!b || !m) continue;
        const double to_mesh = AxialAngleDeg(geometry::NormalFromOrientation(b->mean),
                                             geometry::NormalFromOrientation(m->mean));
        std::printf(" %.2f/%.2f (%.2f / %.2f) %.1f%% |", b->mean.dip_deg, b->mean.dip_direction_deg, to_truth,
                    to_mesh, 100 * b->area_share);
      }
      std::vector<double> error;
      for (std::size_t i = 0; i < cloud.size(); ++i) {
        for (const auto& t : s.scene.sets) {
          if (t.id == labels[i]) error.push_back(AxialAngleDeg(elements.measures.face_normals[i], t.normal));
        }
      }
      std::sort(error.begin(), error.end());
      if (!error.empty()) {
        std::printf(" joint normals q50 %.1f q75 %.1f q90 %.1f deg |", error[error.size() / 2],
                    error[error.size() * 3 / 4], error[error.size() * 9 / 10]);
      }
      std::printf(" noise %.1f %%\n", 100 * r.noise_area_share);
    }
  }
}

// ---------------------------------------------------------------- where a set's area and mean come from

// The axial mean (principal axis of the weighted orientation tensor) of `normals` where `take`,
// upward; zero when nothing is taken.
Eigen::Vector3d AxialMeanOf(const std::vector<Eigen::Vector3d>& normals, const std::vector<double>& weights,
                            const std::function<bool(std::size_t)>& take, double* weight) {
  Eigen::Matrix3d t = Eigen::Matrix3d::Zero();
  *weight = 0;
  for (std::size_t i = 0; i < normals.size(); ++i) {
    if (!take(i) || !(normals[i].norm() > 0)) continue;
    const Eigen::Vector3d a = normals[i].normalized();
    t += weights[i] * a * a.transpose();
    *weight += weights[i];
  }
  if (*weight <= 0) return Eigen::Vector3d::Zero();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(t);
  Eigen::Vector3d m = es.eigenvectors().col(2);
  return m.z() < 0 ? Eigen::Vector3d(-m) : m;
}

std::string OrientationText(const Eigen::Vector3d& n) {
  if (!(n.norm() > 0)) return "-";
  const auto o = geometry::OrientationFromNormal(n);
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.2f/%.2f", o.dip_deg, o.dip_direction_deg);
  return buf;
}

// Per true set: the found set nearest to it, the area it holds by true label (the set itself,
// non-joint surface, other sets), where the set's own area went, and the mean of all its elements
// against the mean of only its true ones (and, with patches, of the patches mostly of the set).
// `label`: per element the true set_id (1..K, -1 non-joint).
void PrintDissection(const std::string& what, const MeshMeasures& measures, const std::vector<int>& label,
                     const StructPlanesResult& r, const std::vector<synth::JointSetTruth>& truth,
                     const PlanarPatches* patches) {
  const std::size_t n = label.size();
  const auto& area = measures.face_areas;
  const double total = measures.total_area;
  // Poles in the ENU frame = model frame here; the found sets' face_set per element.
  std::vector<Eigen::Vector3d> normals(measures.face_normals.begin(), measures.face_normals.end());
  std::printf("== %s: %zu sets, noise %.1f %%\n", what.c_str(), r.sets.size(), 100 * r.noise_area_share);
  for (const auto& set : r.sets) {
    std::printf("   found %.2f/%.2f %.2f %% rms %.1f deg%s\n", set.mean.dip_deg, set.mean.dip_direction_deg,
                100 * set.area_share, set.rms_angle_deg, set.face_parallel ? " face-parallel" : "");
  }
  for (const auto& t : truth) {
    double angle = 0;
    const auto* s = Nearest(r, t.normal, &angle);
    if (!s) continue;
    const int sid = s->id;
    double own = 0, nonjoint = 0, other = 0, true_total = 0, true_noise = 0, true_other = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (label[i] == t.id) true_total += area[i];
      if (r.face_set[i] == sid) {
        (label[i] == t.id ? own : label[i] > 0 ? other : nonjoint) += area[i];
      } else if (label[i] == t.id) {
        (r.face_set[i] < 0 ? true_noise : true_other) += area[i];
      }
    }
    double w = 0;
    const Eigen::Vector3d all = AxialMeanOf(normals, area, [&](std::size_t i) { return r.face_set[i] == sid; }, &w);
    const Eigen::Vector3d own_mean =
        AxialMeanOf(normals, area, [&](std::size_t i) { return r.face_set[i] == sid && label[i] == t.id; }, &w);
    const Eigen::Vector3d foreign_mean =
        AxialMeanOf(normals, area, [&](std::size_t i) { return r.face_set[i] == sid && label[i] != t.id; }, &w);
    const Eigen::Vector3d found = geometry::NormalFromOrientation(s->mean);
    // Foreign area by its angle from the true normal.
    std::array<double, 6> ring{};  // < 2, 4, 6, 8, 10, more deg
    for (std::size_t i = 0; i < n; ++i) {
      if (r.face_set[i] != sid || label[i] == t.id || !(normals[i].norm() > 0)) continue;
      const double a = AxialAngleDeg(normals[i], t.normal);
      ring[std::min<std::size_t>(5, static_cast<std::size_t>(a / 2))] += area[i];
    }
    std::printf("-- true %.0f/%.0f (share %.2f %%; %.2f %% of these elements): found %s %.2f %%, %.2f deg off\n",
                t.spec.dip_deg, t.spec.dip_direction_deg, 100 * t.area_share, 100 * true_total / total,
                OrientationText(found).c_str(), 100 * s->area_share, AxialAngleDeg(found, t.normal));
    std::printf("   holds: own %.2f, non-joint %.2f, other sets %.2f points; own area lost: noise %.2f, other sets %.2f\n",
                100 * own / total, 100 * nonjoint / total, 100 * other / total, 100 * true_noise / total,
                100 * true_other / total);
    std::printf("   element means: all %s (%.2f deg), own only %s (%.2f deg), foreign only %s (%.2f deg)\n",
                OrientationText(all).c_str(), AxialAngleDeg(all, t.normal), OrientationText(own_mean).c_str(),
                own_mean.norm() > 0 ? AxialAngleDeg(own_mean, t.normal) : -1.0, OrientationText(foreign_mean).c_str(),
                foreign_mean.norm() > 0 ? AxialAngleDeg(foreign_mean, t.normal) : -1.0);
    std::printf("   foreign area by angle from truth (points): <2 %.2f <4 %.2f <6 %.2f <8 %.2f <10 %.2f more %.2f\n",
                100 * ring[0] / total, 100 * ring[1] / total, 100 * ring[2] / total, 100 * ring[3] / total,
                100 * ring[4] / total, 100 * ring[5] / total);
    if (!patches) continue;
    // Patches of the set by their majority label.
    std::vector<Eigen::Vector3d> pn;
    std::vector<double> pa;
    std::vector<int> pmajor, pset;
    for (const auto& p : patches->patches) {
      double a_own = 0, a_all = 0;
      for (int f : p.faces) {
        a_all += area[f];
        if (label[f] == t.id) a_own += area[f];
      }
      pn.push_back(p.normal);
      pa.push_back(p.area_m2);
      pmajor.push_back(a_own > 0.5 * a_all);
      pset.push_back(r.face_set[p.faces.front()]);
    }
    double w_own = 0, w_foreign = 0;
    const Eigen::Vector3d p_own =
        AxialMeanOf(pn, pa, [&](std::size_t i) { return pset[i] == sid && pmajor[i]; }, &w_own);
    const Eigen::Vector3d p_foreign =
        AxialMeanOf(pn, pa, [&](std::size_t i) { return pset[i] == sid && !pmajor[i]; }, &w_foreign);
    int n_own = 0, n_foreign = 0;
    // Relief range (planar_patches.hpp) of the set's own and foreign patches [mm].
    double own_relief[2] = {1e9, 0}, foreign_relief[2] = {1e9, 0};
    for (std::size_t i = 0; i < pn.size(); ++i) {
      if (pset[i] != sid) continue;
      ++(pmajor[i] ? n_own : n_foreign);
      double* range = pmajor[i] ? own_relief : foreign_relief;
      range[0] = std::min(range[0], 1000 * patches->patches[i].relief_m);
      range[1] = std::max(range[1], 1000 * patches->patches[i].relief_m);
    }
    std::printf("   patches: %d mostly own (%.2f %%, mean %s, %.2f deg, relief %.2f-%.2f mm), %d mostly foreign "
                "(%.2f %%, mean %s, %.2f deg, relief %.2f-%.2f mm)\n",
                n_own, 100 * w_own / total, OrientationText(p_own).c_str(),
                p_own.norm() > 0 ? AxialAngleDeg(p_own, t.normal) : -1.0, n_own ? own_relief[0] : 0.0, own_relief[1],
                n_foreign, 100 * w_foreign / total, OrientationText(p_foreign).c_str(),
                p_foreign.norm() > 0 ? AxialAngleDeg(p_foreign, t.normal) : -1.0, n_foreign ? foreign_relief[0] : 0.0,
                foreign_relief[1]);
  }
}

std::vector<int> SetLabels(const io::TriangleMesh& face) {
  const io::ScalarField* set_id = face.FindFaceField("set_id");
  return std::vector<int>(set_id->values.begin(), set_id->values.end());
}

void DissectMesh(const std::string& what, const io::TriangleMesh& face, const std::vector<int>& label,
                 const std::vector<synth::JointSetTruth>& truth, PlaneElements elements, double patch_angle_deg,
                 bool background = false) {
  StructPlaneOptions options;
  options.clustering.uniform_background = background;
  options.elements = elements;
  options.patches.max_angle_deg = patch_angle_deg;
  core::Rng rng(1);
  const auto measures = ComputeMeshMeasures(face);
  auto frame = geometry::ModelFrame();
  frame.georeferenced = true;
  const auto r = AnalyseDiscontinuities(face, measures, frame, options, nullptr, rng);
  if (elements == PlaneElements::kPatches) {
    const auto patches = GrowPlanarPatches(face, measures, options.patches);
    PrintDissection(what, measures, label, r, truth, &patches);
  } else {
    PrintDissection(what, measures, label, r, truth, nullptr);
  }
}

// Prints only (run with --gtest_also_run_disabled_tests): docs/structplanes.md "Where the 80/340
// set's bias came from".
TEST(SynthFaceSets, DISABLED_PrintSetDissection) {
  synth::FaceSceneOptions other_seed;
  other_seed.seed = 2;
  const Scene seed2 = MakeScene(other_seed);
  for (const auto& [name, scene] : {std::pair<std::string, const Scene*>{"default", &DefaultScene()},
                                    std::pair<std::string, const Scene*>{"awkward", &AwkwardScene()},
                                    std::pair<std::string, const Scene*>{"default sets, scene seed 2", &seed2}}) {
    const auto& s = *scene;
    const auto label = SetLabels(s.face);
    DissectMesh(name + " exact mesh, triangles", s.face, label, s.scene.sets, PlaneElements::kTriangles, 5.0);
    DissectMesh(name + " exact mesh, patches 5 deg", s.face, label, s.scene.sets, PlaneElements::kPatches, 5.0);
    std::vector<int> noisy_label;
    const auto noisy = NoisyResampled(s.face, kResampleCellM, &noisy_label);
    DissectMesh(name + " noisy resampled, patches 15 deg", noisy, noisy_label, s.scene.sets,
                PlaneElements::kPatches, 15.0);
    DissectMesh(name + " noisy resampled, triangles", noisy, noisy_label, s.scene.sets, PlaneElements::kTriangles,
                15.0);
    for (const std::uint64_t seed : {2, 5}) {
      double sampled_area = 0;
      std::vector<int> cloud_label;
      const auto cloud = ScannedCloud(s.face, seed, &sampled_area, &cloud_label);
      CloudElements elements;
      const auto r = AnalyseCloud(cloud, &elements);
      StructPlaneOptions options;
      options.patches.max_angle_deg = DefaultPatchAngleDeg(elements.normal_noise_deg);
      const auto patches = GrowPlanarPatches(elements.neighbours, elements.measures, options.patches, true);
      PrintDissection(name + " scan seed " + std::to_string(seed), elements.measures, cloud_label, r, s.scene.sets,
                      &patches);
    }
  }
}

// ---------------------------------------------------------------- the uniform background

// One analysis of `face` with the uniform background on or off: per true set the nearest found
// set (angle from the truth, share against the true share), the background's and the noise's
// share, ISODATA's iterations, the relabelling's rounds and the CPU seconds.
void PrintBackgroundRow(const std::string& what, const io::TriangleMesh& face,
                        const std::vector<synth::JointSetTruth>& truth, PlaneElements elements,
                        double patch_angle_deg, bool background) {
  StructPlaneOptions options;
  options.elements = elements;
  options.patches.max_angle_deg = patch_angle_deg;
  options.clustering.uniform_background = background;
  core::Rng rng(1);
  auto frame = geometry::ModelFrame();
  frame.georeferenced = true;
  const auto start = std::clock();
  const auto r = AnalyseDiscontinuities(face, ComputeMeshMeasures(face), frame, options, nullptr, rng);
  const double seconds = static_cast<double>(std::clock() - start) / CLOCKS_PER_SEC;
  std::printf("%-34s bg %-3s |", what.c_str(), background ? "on" : "off");
  for (const auto& t : truth) {
    double angle = 0;
    int pieces = 0;
    const auto* b = Nearest(r, t.normal, &angle, &pieces);
    if (!b) continue;
    std::printf(" %2.0f/%03.0f %.2f deg %5.2f%% [%5.2f] %+5.2f%s |", t.spec.dip_deg, t.spec.dip_direction_deg,
                angle, 100 * b->area_share, 100 * t.area_share, 100 * (b->area_share - t.area_share),
                pieces == 1 ? "" : " PIECES");
  }
  std::printf(" sets %zu bg %.2f%% noise %.2f%% it %d rounds %d %.1f s\n", r.sets.size(),
              100 * r.background_area_share, 100 * r.noise_area_share, r.iterations, r.likelihood_rounds, seconds);
}

// The table of docs/structplanes.md "A uniform background". TK_FACE_SEEDS: the scene seeds (a
// comma list, "awkward" for the awkward scene; default 1,3,4,5), TK_FACE_PATHS: "noisy" (the
// noisy triangles only) or "all" (also scans 5 and 2 of the face, the noisy mesh's patches and the
// exact mesh's triangles and patches); TK_FACE_DISSECT set: the noisy triangles' dissection too.
// Prints only (run with --gtest_also_run_disabled_tests).
TEST(SynthFaceSets, DISABLED_PrintBackgroundTable) {
  const char* seeds_env = std::getenv("TK_FACE_SEEDS");
  const char* paths_env = std::getenv("TK_FACE_PATHS");
  std::stringstream seeds(seeds_env ? seeds_env : "1,3,4,5");
  const bool all = paths_env && std::string(paths_env) == "all";
  for (std::string seed; std::getline(seeds, seed, ',');) {
    Scene owned;
    const Scene* s = nullptr;
    if (seed == "awkward") {
      s = &AwkwardScene();
    } else if (seed == "1") {
      s = &DefaultScene();
    } else {
      synth::FaceSceneOptions o;
      o.seed = std::stoull(seed);
      owned = MakeScene(o);
      s = &owned;
    }
    std::vector<int> noisy_label;
    const auto noisy = NoisyResampled(s->face, kResampleCellM, &noisy_label);
    for (bool background : {false, true}) {
      PrintBackgroundRow("seed " + seed + " noisy triangles", noisy, s->scene.sets, PlaneElements::kTriangles, 15.0,
                         background);
      if (std::getenv("TK_FACE_DISSECT")) {
        DissectMesh("seed " + seed + (background ? " background" : ""), noisy, noisy_label, s->scene.sets,
                    PlaneElements::kTriangles, 15.0, background);
      }
    }
    if (!all) continue;
    for (bool background : {false, true}) {
      for (const std::uint64_t scan_seed : {5, 2}) {
        double sampled_area = 0;
        const auto cloud = ScannedCloud(s->face, scan_seed, &sampled_area);
        CloudElements elements;
        const auto r = AnalyseCloud(cloud, &elements, {}, nullptr, &background);
        std::printf("seed %s scan %d bg %-3s |", seed.c_str(), static_cast<int>(scan_seed),
                    background ? "on" : "off");
        for (const auto& t : s->scene.sets) {
          double angle = 0;
          const auto* b = Nearest(r, t.normal, &angle);
          if (b) std::printf(" %2.0f/%03.0f %.2f deg %5.2f%% [%5.2f] |", t.spec.dip_deg, t.spec.dip_direction_deg,
                             angle, 100 * b->area_share, 100 * t.area_share);
        }
        std::printf(" sets %zu bg %.2f%% noise %.2f%%\n", r.sets.size(), 100 * r.background_area_share,
                    100 * r.noise_area_share);
      }
      PrintBackgroundRow("seed " + seed + " noisy patches 15", noisy, s->scene.sets, PlaneElements::kPatches, 15.0,
                         background);
      PrintBackgroundRow("seed " + seed + " exact triangles", s->face, s->scene.sets, PlaneElements::kTriangles, 5.0,
                         background);
      PrintBackgroundRow("seed " + seed + " exact patches 5", s->face, s->scene.sets, PlaneElements::kPatches, 5.0,
                         background);
    }
  }
}

TEST(CloudElements, BadCloudsAreClearErrors) {
  std::vector<Eigen::Vector3d> line;
  for (int i = 0; i < 100; ++i) line.emplace_back(0.01 * i, 0.02 * i, 0.0);
  try {
    ComputeCloudElements(line, CloudElementOptions{}, "line.xyz");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("line.xyz"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("on a line"), std::string::npos) << e.what();
  }
  // A 1 cm grid jittered by up to 1 mm in the plane (no ties among neighbour distances).
  std::vector<Eigen::Vector3d> grid;
  core::Rng jitter(3);
  for (int i = 0; i < 30; ++i) {
    for (int j = 0; j < 30; ++j) {
      grid.emplace_back(0.01 * i + jitter.Uniform(-0.001, 0.001), 0.01 * j + jitter.Uniform(-0.001, 0.001), 0.0);
    }
  }
  auto nan = grid;
  nan[17].y() = std::nan("");
  EXPECT_THROW(ComputeCloudElements(nan, CloudElementOptions{}, "nan.xyz"), Error);
  // Duplicates count once: the area is the grid's, 0.3 x 0.3 m give or take a border.
  auto dup = grid;
  dup.insert(dup.end(), grid.begin(), grid.begin() + 100);
  const auto e = ComputeCloudElements(dup, CloudElementOptions{}, "dup.xyz");
  EXPECT_EQ(e.duplicates, 100u);
  EXPECT_FALSE(e.warnings.empty());
  const auto plain = ComputeCloudElements(grid, CloudElementOptions{}, "grid.xyz");
  EXPECT_NEAR(e.measures.total_area, plain.measures.total_area, 1e-9);
  EXPECT_NEAR(plain.measures.total_area, 0.09, 0.01);
  // Millimetres: warned about.
  auto mm = grid;
  for (auto& p : mm) p *= 1000.0;
  const auto e_mm = ComputeCloudElements(mm, CloudElementOptions{}, "mm.xyz");
  bool warned = false;
  for (const auto& w : e_mm.warnings) warned |= w.find("millimetres") != std::string::npos;
  EXPECT_TRUE(warned);
  // UTM-size coordinates: the same normals and areas as near the origin.
  auto utm = grid;
  for (auto& p : utm) p += Eigen::Vector3d(500000.0, 1e7, 300.0);
  const auto e_utm = ComputeCloudElements(utm, CloudElementOptions{}, "utm.xyz");
  EXPECT_NEAR(e_utm.measures.total_area, plain.measures.total_area, 1e-6 * plain.measures.total_area);
  EXPECT_NEAR(std::abs(e_utm.measures.face_normals[400].z()), 1.0, 1e-9);
}

// A face the cloud defaults were not chosen on (they were chosen on the six scans of the default
// face): the awkward scene's sub-horizontal, north-dipping and east-dipping sets, scanned the same
// way. Every true set within 3 deg, its share within 2 points of the truth and 1 point of the
// mesh path, the set within 1 deg of the mesh path's. Measured: 0.34 / 0.17 / 0.24 deg, shares
// 13.4 / 12.8 / 7.9 % (truth 13.1 / 12.0 / 8.1 %, mesh path 13.5 / 12.2 / 8.4 %); with PCA
// normals 9.2 / 9.4 / 4.4 %.
TEST(SynthFaceSets, ScannedCloudOfAnotherFaceMatchesTheTruthAndTheMeshPath) {
  const auto& s = AwkwardScene();
  const Scan scan = ScanAndAnalyse(s.face, 5);
  const auto& r = scan.result;
  StructPlaneOptions options;
  core::Rng rng(1);
  auto frame = geometry::ModelFrame();
  frame.georeferenced = true;
  const auto mesh =
      AnalyseDiscontinuities(s.face, ComputeMeshMeasures(s.face), frame, options, nullptr, rng);
  for (const auto& t : s.scene.sets) {
    SCOPED_TRACE("true set " + std::to_string(t.spec.dip_deg) + "/" +
                 std::to_string(t.spec.dip_direction_deg) + "; cloud" + Describe(r) + "; mesh" +
                 Describe(mesh));
    ExpectCloudMatchesTruthAndMesh(r, mesh, t, true, scan.face_of_point, scan.elements);
  }
}

// Scans of the face of another seed (SecondSeedScene), which no default was chosen on: every
// true set within 3 deg of the truth and 1 deg of the mesh path's, its share within 2 points of
// the truth and 1 point of the mesh path, on all six scans; the fresh fracture is the largest set
// and flagged parallel to the face. Measured on the face before pull-outs stopped leaving walls
// between neighbouring pulled blocks: 80/340 0.18-0.37 deg off, 7.5-8.0 % (truth 7.2 %); before
// the relief weighting 14.9-19.5 %, 3.0-5.4 deg off (docs/structplanes.md "Patches that are not
// planes"). On today's face: 80/340 7.25-7.77 % (truth 7.63 %), 70/030 6.16-6.54 % against the
// mesh path's 6.36-6.64 % of the scanned area (7.36 % of the whole face, truth 7.27 %: the holes
// take 70/030 area), 60/180 0.39-0.68 points under the mesh path's share of the scanned area.
TEST(SynthFaceSets, ScannedCloudsOfAFaceOfAnotherSeedMatchTheTruthAndTheMeshPath) {
  const auto& s = SecondSeedScene();
  StructPlaneOptions options;
  core::Rng rng(1);
  auto frame = geometry::ModelFrame();
  frame.georeferenced = true;
  const auto mesh = AnalyseDiscontinuities(s.face, ComputeMeshMeasures(s.face), frame, options, nullptr, rng);
  for (const std::uint64_t seed : {1, 2, 3, 5, 7, 11}) {
    const Scan scan = ScanAndAnalyse(s.face, seed);
    const auto& r = scan.result;
    for (const auto& t : s.scene.sets) {
      SCOPED_TRACE("scan seed " + std::to_string(seed) + ", true set " + std::to_string(t.spec.dip_deg) + "/" +
                   std::to_string(t.spec.dip_direction_deg) + " share " + std::to_string(t.area_share) +
                   "; cloud" + Describe(r) + "; mesh" + Describe(mesh));
      ExpectCloudMatchesTruthAndMesh(r, mesh, t, true, scan.face_of_point, scan.elements);
      double angle = 0;
      int pieces = 0;
      const auto* best = Nearest(r, t.normal, &angle, &pieces);
      ASSERT_NE(best, nullptr);
      EXPECT_EQ(pieces, 1);
      EXPECT_FALSE(best->face_parallel);
    }
    ASSERT_FALSE(r.sets.empty());
    EXPECT_TRUE(r.sets[0].face_parallel) << "scan seed " << seed << Describe(r);
  }
}

}  // namespace
}  // namespace tk::rockmass
