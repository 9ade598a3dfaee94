// structplanes' analysis on the true mesh of `synth face`: joint sets of known orientation and
// area share (docs/synth.md "face"), on the exact mesh and on a noisy copy.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <set>
#include <sstream>
#include <string>

#include "tk/core/random.hpp"
#include "tk/rockmass/discontinuity_sets.hpp"
#include "tk/rockmass/mesh_selection.hpp"
#include "tk/synth/face_scene.hpp"

namespace tk::rockmass {
namespace {

constexpr double kOrientationToleranceDeg = 3.0;  // the bar
constexpr double kShareTolerance = 0.05;          // 5 percentage points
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
io::TriangleMesh NoisyResampled(const io::TriangleMesh& mesh, double cell_m) {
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
  for (const auto& f : mesh.faces) {
    const Eigen::Vector3i t(cluster[f[0]], cluster[f[1]], cluster[f[2]]);
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) continue;
    std::array<int, 3> key = {t[0], t[1], t[2]};
    std::sort(key.begin(), key.end());
    if (seen.insert(key).second) out.faces.push_back(t);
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
                         PlaneElements elements, double patch_angle_deg) {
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
    EXPECT_NEAR(best->area_share, t.area_share, kShareTolerance) << "true set " << name;
    EXPECT_EQ(pieces, 1) << "true set " << name;
  }
}

TEST(SynthFaceSets, ExactMeshPatches) {
  const auto& s = DefaultScene();
  ExpectTrueSetsFound(s.face, s.scene.sets, PlaneElements::kPatches, 5.0);
}

TEST(SynthFaceSets, ExactMeshTriangles) {
  const auto& s = DefaultScene();
  ExpectTrueSetsFound(s.face, s.scene.sets, PlaneElements::kTriangles, 5.0);
}

TEST(SynthFaceSets, NoisyMeshPatches) {
  // 2 mm of vertex noise on 3 cm triangles tilts them by ~5 deg: patches need a wider angle.
  const auto& s = DefaultScene();
  ExpectTrueSetsFound(NoisyResampled(s.face, kResampleCellM), s.scene.sets,
                      PlaneElements::kPatches, 15.0);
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

}  // namespace
}  // namespace tk::rockmass
