// structplanes' analysis on the true mesh of `synth face`: joint sets of known orientation and
// area share (docs/synth.md "face"), on the exact mesh and on a noisy copy.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "tk/core/random.hpp"
#include "tk/rockmass/discontinuity_sets.hpp"
#include "tk/rockmass/mesh_selection.hpp"
#include "tk/synth/face_scene.hpp"

namespace tk::rockmass {
namespace {

constexpr double kOrientationToleranceDeg = 3.0;  // the bar
constexpr double kShareTolerance = 0.05;          // 5 percentage points
// Sets exposing less than this share of the face are below what pole clustering can separate
// from the face-parallel fresh fracture on this scene (docs/structplanes.md, "Limits").
constexpr double kDetectableShare = 0.03;

double AxialAngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::min(1.0, std::abs(a.normalized().dot(b.normalized())))) * 180 / M_PI;
}

struct Scene {
  synth::FaceScene scene;
  io::TriangleMesh face;  // region 0 only
};

const Scene& DefaultScene() {
  static const Scene s = [] {
    Scene out;
    out.scene = synth::BuildFaceScene(synth::FaceSceneOptions{});
    out.face = SelectFaces(out.scene.mesh, "region", synth::kRegionFace, "synth face");
    return out;
  }();
  return s;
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
  int checked = 0;
  for (const auto& t : truth) {
    if (t.area_share < kDetectableShare) continue;
    ++checked;
    const DiscontinuitySet* best = nullptr;
    double best_angle = 180;
    for (const auto& s : result.sets) {
      const double a = AxialAngleDeg(geometry::NormalFromOrientation(s.mean), t.normal);
      if (a < best_angle) best_angle = a, best = &s;
    }
    ASSERT_NE(best, nullptr);
    EXPECT_LT(best_angle, kOrientationToleranceDeg)
        << "true set " << t.spec.dip_deg << "/" << t.spec.dip_direction_deg;
    EXPECT_NEAR(best->area_share, t.area_share, kShareTolerance)
        << "true set " << t.spec.dip_deg << "/" << t.spec.dip_direction_deg;
  }
  EXPECT_GE(checked, 2);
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
  // 2 mm of vertex noise on a 2 cm grid tilts triangles by ~8 deg: patches need a wider angle.
  const auto& s = DefaultScene();
  io::TriangleMesh noisy = s.face;
  core::Rng rng(7);
  for (auto& p : noisy.vertices.positions) {
    p += 0.002 * Eigen::Vector3d(rng.Normal(), rng.Normal(), rng.Normal());
  }
  ExpectTrueSetsFound(noisy, s.scene.sets, PlaneElements::kPatches, 15.0);
}

}  // namespace
}  // namespace tk::rockmass
