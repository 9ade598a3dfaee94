#include "tk/rockmass/discontinuity_sets.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <vector>

#include "test_meshes.hpp"
#include "tk/core/random.hpp"
#include "tk/rockmass/planar_patches.hpp"
#include "tk/rockmass/triangle_normals.hpp"
#include "tk/rockmass/triangle_relief.hpp"

namespace tk::rockmass {
namespace {

// A sawtooth face in the plane y = 0 looking south (-y): ridges run horizontally, each tooth has
// an upper facet tilted up by `a` and a lower facet tilted down by `b`. Facet areas and
// orientations are exact, so the set shares and means are known.
io::TriangleMesh Sawtooth(double width, double height, int teeth, double a_deg, double b_deg,
                          double* upper_area, double* lower_area) {
  const double a = a_deg * M_PI / 180, b = b_deg * M_PI / 180;
  const double pitch = height / teeth;
  // Tooth depth d: the two facets meet at depth d with tan(a) = d / h_up, tan(b) = d / h_down.
  const double d = pitch / (1 / std::tan(a) + 1 / std::tan(b));
  const double h_up = d / std::tan(a);
  io::TriangleMesh mesh;
  auto& p = mesh.vertices.positions;
  for (int t = 0; t <= teeth; ++t) {
    const double z0 = t * pitch;
    p.emplace_back(0, 0, z0);
    p.emplace_back(width, 0, z0);
    if (t < teeth) {
      p.emplace_back(0, -d, z0 + h_up);  // the ridge sticks out towards the tunnel (-y)
      p.emplace_back(width, -d, z0 + h_up);
    }
  }
  *upper_area = *lower_area = 0;
  for (int t = 0; t < teeth; ++t) {
    const int base = 4 * t, ridge = base + 2, next = base + 4;
    // Lower facet (from the base up to the ridge) faces down-south; upper faces up-south.
    mesh.faces.push_back({base, base + 1, ridge});  // counter-clockwise seen from -y
    mesh.faces.push_back({base + 1, ridge + 1, ridge});
    mesh.faces.push_back({ridge, ridge + 1, next});
    mesh.faces.push_back({ridge + 1, next + 1, next});
    *lower_area += width * std::hypot(d, h_up);
    *upper_area += width * std::hypot(d, pitch - h_up);
  }
  return mesh;
}

TEST(DiscontinuitySets, SawtoothGivesTwoSetsWithExactSharesAndOrientations) {
  double upper = 0, lower = 0;
  const auto mesh = Sawtooth(4.0, 3.0, 6, 40.0, 60.0, &upper, &lower);
  const auto measures = ComputeMeshMeasures(mesh);
  ASSERT_NEAR(measures.total_area, upper + lower, 1e-9);
  StructPlaneOptions options;
  options.clustering.initial_clusters = 2;
  core::Rng rng(1);
  std::vector<unsigned char> high(mesh.faces.size(), 0);
  for (std::size_t f = 0; f < mesh.faces.size(); f += 4) high[f] = high[f + 1] = 1;  // lower facets
  const auto r = AnalyseDiscontinuities(mesh, measures, geometry::ModelFrame(), options, &high, rng);
  ASSERT_EQ(r.sets.size(), 2u);
  // Lower facets (rising out of the face at `a` = 40 deg) face down-south: as planes they dip
  // 90 - 40 = 50 deg to the north; upper facets (60 deg) dip 30 deg to the south. The lower facets
  // hold more area, so they come first.
  EXPECT_NEAR(r.sets[0].mean.dip_deg, 50.0, 1e-6);
  EXPECT_NEAR(std::fmod(r.sets[0].mean.dip_direction_deg + 180, 360), 180.0, 1e-6);  // north
  EXPECT_NEAR(r.sets[1].mean.dip_deg, 30.0, 1e-6);
  EXPECT_NEAR(r.sets[1].mean.dip_direction_deg, 180.0, 1e-6);
  for (const auto& s : r.sets) EXPECT_EQ(s.facets, 12u);
  const double share_total = r.sets[0].area_share + r.sets[1].area_share;
  EXPECT_NEAR(share_total, 1.0, 1e-12);
  EXPECT_NEAR(r.noise_area_share, 0.0, 1e-12);
  // The larger set first; overlap with the mask is 1 for the lower facets, 0 for the upper.
  const double big = std::max(upper, lower) / (upper + lower);
  EXPECT_NEAR(r.sets[0].area_share, big, 1e-9);
  EXPECT_DOUBLE_EQ(r.sets[0].overlap_ratio, 1.0);
  EXPECT_DOUBLE_EQ(r.sets[1].overlap_ratio, 0.0);
  // The face spans the whole height: centroids sit in the middle column.
  EXPECT_EQ(r.sets[0].horizontal_zone, "centre");
  // The out direction is the area-weighted mean facet normal: lower facets (0, -sin 50, -cos 50),
  // upper facets (0, -sin 30, cos 30), both pointing to the tunnel (-y).
  const double d2r = M_PI / 180;
  const Eigen::Vector3d expected_out =
      (lower * Eigen::Vector3d(0, -std::sin(50 * d2r), -std::cos(50 * d2r)) +
       upper * Eigen::Vector3d(0, -std::sin(30 * d2r), std::cos(30 * d2r)))
          .normalized();
  EXPECT_LT(std::acos(std::min(1.0, r.out_direction_model.normalized().dot(expected_out))) / d2r, 0.01)
      << r.out_direction_model.transpose() << " vs " << expected_out.transpose();
}

// Ten elements in a chain on the plane z = 0, 1 cm apart, except the last 5 cm off it; 7 and 8
// have normals tilted 40 deg (a rim's PCA normals), so growth stops at 6. Each rim ring takes the
// next tilted element on the plane into the patch; the one off the plane never joins.
TEST(PlanarPatches, RimRingsTakeTiltedElementsOnThePlane) {
  MeshMeasures m;
  std::vector<std::vector<int>> neighbours(10);
  const Eigen::Vector3d tilted(std::sin(40 * M_PI / 180), 0, std::cos(40 * M_PI / 180));
  for (int i = 0; i < 10; ++i) {
    m.face_centroids.emplace_back(0.01 * i, 0, i == 9 ? 0.05 : 0.0);
    m.face_normals.push_back(i == 7 || i == 8 ? tilted : Eigen::Vector3d::UnitZ());
    m.face_areas.push_back(0.01);
    if (i > 0) neighbours[i].push_back(i - 1);
    if (i < 9) neighbours[i].push_back(i + 1);
  }
  m.total_area = 0.1;
  PlanarPatchOptions o;
  o.min_area_m2 = 0.03;
  for (int rings = 0; rings <= 3; ++rings) {
    o.rim_rings = rings;
    const PlanarPatches p = GrowPlanarPatches(neighbours, m, o, true);
    ASSERT_EQ(p.patches.size(), 1u) << rings;
    const int taken = std::min(rings, 2);
    EXPECT_EQ(p.patches[0].faces.size(), 7u + taken) << rings;
    EXPECT_NEAR(p.patches[0].area_m2, 0.07 + 0.01 * taken, 1e-12) << rings;
    EXPECT_NEAR(p.small_patch_area_m2, 0.03 - 0.01 * taken, 1e-12) << rings;
    EXPECT_EQ(p.face_patch[7], rings >= 1 ? 0 : -1);
    EXPECT_EQ(p.face_patch[8], rings >= 2 ? 0 : -1);
    EXPECT_EQ(p.face_patch[9], -1);
    EXPECT_TRUE(p.patches[0].normal.isApprox(Eigen::Vector3d::UnitZ()));  // the grown part's
  }
}

// The relief of a patch (the departure from its plane that neighbouring vertices share): 2 mm of
// independent vertex noise on a plane leaves it near 0, while a bowl keeps its RMS departure from
// the plane, with the noise or without.
TEST(PlanarPatches, ReliefIgnoresNoiseButNotCurvature) {
  constexpr double kHalf = 0.2, kNoise = 0.002, kBowl = 0.1;  // z = kBowl r^2 [m]
  // The bowl's RMS departure from its mean plane over the square: kBowl a^2 sqrt(8/45).
  const double bowl_rms = kBowl * kHalf * kHalf * std::sqrt(8.0 / 45.0);
  PlanarPatchOptions o;
  // One patch over everything: a narrower angle keeps the faces whose vertices' noise agrees, which
  // correlates what is left (2 mm of noise on 1 cm triangles at 30 deg: a relief of 0.97 mm).
  o.max_angle_deg = 60;
  o.max_distance_m = 0.05;
  for (const bool bowl : {false, true}) {
    for (const bool noisy : {false, true}) {
      io::TriangleMesh mesh = testing::PlaneGrid(2 * kHalf, 20);
      core::Rng rng(3);
      for (auto& v : mesh.vertices.positions) {
        v -= Eigen::Vector3d(kHalf, kHalf, 0);
        if (bowl) v.z() += kBowl * v.head<2>().squaredNorm();
        if (noisy) v.z() += kNoise * rng.Normal();
      }
      const PlanarPatches p = GrowPlanarPatches(mesh, ComputeMeshMeasures(mesh), o);
      ASSERT_EQ(p.patches.size(), 1u);
      const double relief = p.patches[0].relief_m;
      SCOPED_TRACE(std::string(bowl ? "bowl" : "plane") + (noisy ? ", noisy" : "") + ": relief " +
                   std::to_string(relief));
      if (bowl) {
        EXPECT_NEAR(relief, bowl_rms, 0.1 * bowl_rms);
      } else {
        EXPECT_LT(relief, 0.1 * kNoise);
      }
    }
  }
}

// A triangle's relief is that of the faces around it: 0 on a plane, on a bowl z = k r^2 the RMS
// departure of a disc of the radius from its plane, k R^2 / sqrt(12) (r^2 / R^2 is uniform over a
// disc), within 20 % (the neighbourhood is whole triangles of 0.5 cm, not a disc of 3 cm).
TEST(PlanarPatches, TriangleReliefIsZeroOnAPlaneAndTheBowlsDeparture) {
  constexpr double kHalf = 0.2, kBowl = 1.0, kRadius = 0.03;
  const double expected = kBowl * kRadius * kRadius / std::sqrt(12.0);
  for (const bool bowl : {false, true}) {
    io::TriangleMesh mesh = testing::PlaneGrid(2 * kHalf, 80);
    for (auto& v : mesh.vertices.positions) {
      v -= Eigen::Vector3d(kHalf, kHalf, 0);
      if (bowl) v.z() += kBowl * v.head<2>().squaredNorm();
    }
    const MeshMeasures measures = ComputeMeshMeasures(mesh);
    const std::vector<double> relief = TriangleReliefs(mesh, measures, FaceNeighbours(mesh), kRadius);
    ASSERT_EQ(relief.size(), mesh.faces.size());
    for (std::size_t f = 0; f < relief.size(); ++f) {
      if (measures.face_centroids[f].head<2>().cwiseAbs().maxCoeff() > kHalf - kRadius) continue;  // whole discs
      if (bowl) {
        ASSERT_NEAR(relief[f], expected, 0.2 * expected) << "face " << f;
      } else {
        ASSERT_LT(relief[f], 1e-9) << "face " << f;
      }
    }
  }
}

// A plane of 3 cm triangles: exact, it shows no normal noise and keeps its normals; with 2 mm of
// vertex noise the neighbourhood that averaging (noise / target)^2 faces needs is a disc of that
// many faces' area, and the averaged normals lie at most half as far from the plane's as the
// faces' own (the median angle; averaging N faces would divide it by sqrt(N) were their errors
// independent, and neighbours share vertices).
TEST(DiscontinuitySets, NoisyTriangleNormalsAreAveragedAndExactOnesKept) {
  constexpr double kSide = 1.2, kNoise = 0.002, kTargetDeg = 1.5;
  constexpr int kCells = 40;  // 3 cm squares, two triangles each
  EXPECT_DOUBLE_EQ(NormalSmoothingRadius(6.0, 4e-4, kTargetDeg), std::sqrt(16 * 4e-4 / M_PI));
  EXPECT_EQ(NormalSmoothingRadius(1.5 * std::sqrt(1.9), 4e-4, kTargetDeg), 0.0);  // under two faces
  for (const bool noisy : {false, true}) {
    io::TriangleMesh mesh = testing::PlaneGrid(kSide, kCells);
    core::Rng rng(5);
    if (noisy) {
      for (auto& v : mesh.vertices.positions) v += kNoise * Eigen::Vector3d(rng.Normal(), rng.Normal(), rng.Normal());
    }
    const MeshMeasures measures = ComputeMeshMeasures(mesh);
    const auto neighbours = FaceNeighbours(mesh);
    const double noise = TriangleNormalNoiseDeg(measures, neighbours);
    const double face_area = kSide * kSide / (2.0 * kCells * kCells);
    const double radius = NormalSmoothingRadius(noise, face_area, kTargetDeg);
    SCOPED_TRACE(std::string(noisy ? "noisy" : "exact") + ": noise " + std::to_string(noise) + " deg, radius " +
                 std::to_string(radius) + " m");
    if (!noisy) {
      EXPECT_LT(noise, 1e-6);
      EXPECT_EQ(radius, 0.0);
      continue;
    }
    ASSERT_GT(radius, 0.0);
    const std::vector<Eigen::Vector3d> smoothed = SmoothedFaceNormals(measures, neighbours, radius);
    ASSERT_EQ(smoothed.size(), mesh.faces.size());
    std::vector<double> own, averaged;
    for (std::size_t f = 0; f < smoothed.size(); ++f) {
      if (measures.face_centroids[f].head<2>().maxCoeff() > kSide - radius ||
          measures.face_centroids[f].head<2>().minCoeff() < radius) {
        continue;  // whole discs
      }
      own.push_back(std::acos(std::min(1.0, std::abs(measures.face_normals[f].z()))));
      averaged.push_back(std::acos(std::min(1.0, std::abs(smoothed[f].z()))));
    }
    ASSERT_FALSE(own.empty());
    std::nth_element(own.begin(), own.begin() + own.size() / 2, own.end());
    std::nth_element(averaged.begin(), averaged.begin() + averaged.size() / 2, averaged.end());
    EXPECT_LT(averaged[averaged.size() / 2], 0.5 * own[own.size() / 2]);
  }
}

TEST(DiscontinuitySets, OrientationColourIsHsv) {
  EXPECT_EQ(OrientationColour({0, 123}), (std::array<unsigned char, 3>{255, 255, 255}));
  EXPECT_EQ(OrientationColour({90, 0}), (std::array<unsigned char, 3>{255, 0, 0}));
  EXPECT_EQ(OrientationColour({90, 120}), (std::array<unsigned char, 3>{0, 255, 0}));
  EXPECT_EQ(OrientationColour({90, 240}), (std::array<unsigned char, 3>{0, 0, 255}));
}

}  // namespace
}  // namespace tk::rockmass
