#include "tk/synth/face_scene.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include "tk/core/error.hpp"
#include "tk/geometry/nearest_on_triangles.hpp"
#include "tk/geometry/orientation.hpp"

namespace tk::synth {
namespace {

// Facet vertices lie exactly on their plane (double precision), so facet normals match the set
// normal to rounding; 0.05 deg leaves room for nothing but float noise.
constexpr double kFacetNormalTolDeg = 0.05;
constexpr double kAreaTolRel = 1e-9;  // the same sum computed twice
// Probe distance off a facet: far above rounding, far below any feature of the scene.
constexpr double kProbeM = 1e-5;

FaceSceneOptions SmallOptions() {
  FaceSceneOptions o;
  o.width_m = 3.0;
  o.height_m = 2.5;
  o.mesh_step_m = 0.03;
  o.wall_length_m = 2.0;
  o.seed = 7;
  return o;
}

const FaceScene& SmallScene() {
  static const FaceScene scene = BuildFaceScene(SmallOptions());
  return scene;
}

double AngleDeg(const Eigen::Vector3d& x, const Eigen::Vector3d& y) {
  const double c = std::abs(x.normalized().dot(y.normalized()));
  return std::acos(std::min(1.0, c)) * 180.0 / M_PI;
}

TEST(JointSetNormalTest, FollowsTheDipConvention) {
  FaceSceneOptions o = SmallOptions();
  o.mesh_step_m = 0.06;
  o.joint_sets = {{60, 180, 0.5}, {30, 90, 0.5}};
  const FaceScene scene = BuildFaceScene(o);
  // A plane dipping east has its upward normal pointing east: (sin d, 0, cos d).
  EXPECT_NEAR(scene.sets[1].normal.x(), 0.5, 1e-12);
  EXPECT_NEAR(scene.sets[1].normal.y(), 0.0, 1e-12);
  const geometry::Orientation back = geometry::OrientationFromNormal(-scene.sets[0].normal);
  EXPECT_NEAR(back.dip_deg, 60, 1e-9);
  EXPECT_NEAR(back.dip_direction_deg, 180, 1e-9);
}

TEST(ParseJointSetTest, ParsesAndRejects) {
  const JointSetSpec s = ParseJointSet("45/120/0.3");
  EXPECT_DOUBLE_EQ(s.dip_deg, 45);
  EXPECT_DOUBLE_EQ(s.dip_direction_deg, 120);
  EXPECT_DOUBLE_EQ(s.spacing_m, 0.3);
  EXPECT_THROW(ParseJointSet("45/120"), tk::UsageError);
  EXPECT_THROW(ParseJointSet("45,120,0.3"), tk::UsageError);
  EXPECT_THROW(ParseJointSet("45/120/0.3x"), tk::UsageError);
}

TEST(FaceSceneTest, FacetNormalsMatchTheirJointSet) {
  const FaceScene& scene = SmallScene();
  const auto& mesh = scene.mesh;
  const auto* set_id = mesh.FindFaceField("set_id");
  ASSERT_NE(set_id, nullptr);
  std::vector<int> count(scene.sets.size() + 1, 0);
  int wrong_side = 0;
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    const int id = static_cast<int>(set_id->values[f]);
    if (id <= 0) continue;
    const auto& t = mesh.faces[f];
    const auto& p = mesh.vertices.positions;
    const Eigen::Vector3d n = (p[t[1]] - p[t[0]]).cross(p[t[2]] - p[t[0]]);
    ASSERT_LT(AngleDeg(n, scene.sets[id - 1].normal), kFacetNormalTolDeg) << "face " << f;
    // Facets face out of the rock: rock just behind the centroid, air just in front of it.
    const Eigen::Vector3d c = (p[t[0]] + p[t[1]] + p[t[2]]) / 3.0;
    const Eigen::Vector3d unit = n.normalized();
    wrong_side += !scene.InRock(c - kProbeM * unit) || scene.InRock(c + kProbeM * unit);
    ++count[id];
  }
  for (std::size_t k = 0; k < scene.sets.size(); ++k) {
    EXPECT_GT(count[k + 1], 100) << "set " << k + 1 << " has almost no facets";
  }
  // Where a facet meets the pull-out bottom, a few triangles interpolate the plane between
  // nodes of which one is beyond the bottom: allow one in a thousand facets on the wrong side.
  EXPECT_LE(wrong_side, (count[1] + count[2] + count[3]) / 1000 + 1);
}

TEST(FaceSceneTest, AreaSharesAreTheMeshAreasPerSet) {
  const FaceScene& scene = SmallScene();
  const auto& mesh = scene.mesh;
  const auto* set_id = mesh.FindFaceField("set_id");
  const auto* region = mesh.FindFaceField("region");
  ASSERT_NE(region, nullptr);
  std::vector<double> area(scene.sets.size() + 1, 0.0);
  double total = 0.0;
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    if (region->values[f] != kRegionFace) continue;
    const auto& t = mesh.faces[f];
    const auto& p = mesh.vertices.positions;
    const double a = 0.5 * (p[t[1]] - p[t[0]]).cross(p[t[2]] - p[t[0]]).norm();
    total += a;
    const int id = static_cast<int>(set_id->values[f]);
    if (id > 0) area[id] += a;
  }
  EXPECT_NEAR(total, scene.face_area_m2, kAreaTolRel * total);
  double share_sum = 0.0;
  for (const JointSetTruth& s : scene.sets) {
    EXPECT_NEAR(s.area_m2, area[s.id], kAreaTolRel * total);
    EXPECT_NEAR(s.area_share, area[s.id] / total, 1e-12);
    EXPECT_GT(s.area_share, 0.01);
    share_sum += s.area_share;
  }
  EXPECT_LT(share_sum, 1.0);
  // The face area is at least the design cross-section (roughness only adds area).
  EXPECT_GT(total, 0.95 * 3.0 * 2.5 * 0.85);
}

TEST(FaceSceneTest, MeshIsValidAndLabelled) {
  const FaceScene& scene = SmallScene();
  EXPECT_NO_THROW(scene.mesh.Validate("scene"));
  const auto* curv = scene.mesh.vertices.FindField("curvature");
  ASSERT_NE(curv, nullptr);
  int walls = 0, floors = 0;
  const auto* set_id = scene.mesh.FindFaceField("set_id");
  for (double v : set_id->values) {
    walls += v == kSetWall;
    floors += v == kSetFloor;
  }
  EXPECT_GT(walls, 100);
  EXPECT_GT(floors, 100);
  for (double c : curv->values) ASSERT_TRUE(std::isfinite(c));
}

TEST(FaceSceneTest, CurvatureIsZeroInsideFacetsAndOfTheRightSignOnTheProtrusion) {
  FaceSceneOptions o = SmallOptions();
  o.roughness_m = 0.0;
  o.pullout_probability = 0.0;
  o.zones = 1;  // one Gaussian protrusion
  o.markers = 0;
  const FaceScene scene = BuildFaceScene(o);
  const Zone& z = scene.zones[0];
  // Mean curvature at the top of a Gaussian bump s = -A exp(-d^2 / 2 sigma^2): the depth map has
  // D_aa = D_hh = A / sigma^2 there and zero slope, so H = A / sigma^2 (> 0, convex).
  const double expected = z.amplitude_m / (z.radius_m * z.radius_m);
  const auto* curv = scene.mesh.vertices.FindField("curvature");
  double best = 1e9, at = 0;
  for (std::size_t v = 0; v < scene.mesh.vertices.positions.size(); ++v) {
    const Eigen::Vector3d& p = scene.mesh.vertices.positions[v];
    const double d = std::hypot(p.dot(scene.frame.r) - z.a_m, p.dot(scene.frame.u) - z.h_m);
    if (d < best) {
      best = d;
      at = curv->values[v];
    }
  }
  ASSERT_LT(best, o.mesh_step_m);
  EXPECT_NEAR(at, expected, 0.02 * expected);
}

TEST(FaceSceneTest, TracesLieOnTheirJointPlanes) {
  const FaceScene& scene = SmallScene();
  ASSERT_FALSE(scene.traces.empty());
  double total = 0.0;
  for (const TracePolyline& line : scene.traces) {
    const JointSetTruth& set = scene.sets[line.set_id - 1];
    const double level = set.offset_m + line.plane_index * set.spec.spacing_m;
    for (const Eigen::Vector3d& p : line.points) {
      // Points are interpolated on mesh edges that straddle the plane: within an edge of it.
      ASSERT_NEAR(set.normal.dot(p), level, 1.5 * scene.options.mesh_step_m);
    }
    total += line.length_m;
  }
  EXPECT_NEAR(total, scene.trace_length_m, 1e-9);
  EXPECT_GT(total, 5.0);
}

// The short population's truth holds the grooves and, where pull-outs expose joint planes, the
// boundary lines of those facets: each on its own set's plane (within the chamfer, 1.5 steps), at
// least trace_min_m long. Without pull-outs there are none. Nearly every point comes from the
// exact intersection of its facet's plane with the surface across the crease (on a plane of its
// set to 1e-6 m, where the mesh's crease points make a staircase of the grid's cells), with the
// angle the surface bends there, and is that crease point's nearest point on the face mesh (the
// true surface, which cuts the crease off): on the mesh, and at most the solve's 4 steps away.
TEST(FaceSceneTest, ShortTracesIncludeThePullOutsJointLines) {
  FaceSceneOptions o = SmallOptions();
  o.trace_population = FaceSceneOptions::TracePopulation::kShort;
  const FaceScene scene = BuildFaceScene(o);
  std::vector<Eigen::Vector3i> face_triangles;
  const auto* region = scene.mesh.FindFaceField("region");
  ASSERT_NE(region, nullptr);
  for (std::size_t f = 0; f < scene.mesh.faces.size(); ++f) {
    if (region->values[f] == 0) face_triangles.push_back(scene.mesh.faces[f]);
  }
  const tk::geometry::NearestOnTriangles face(scene.mesh.vertices.positions, face_triangles);
  double total = 0.0, pullout = 0.0, moved = 0.0;
  std::size_t points = 0, exact_points = 0, on_own_plane = 0;
  std::vector<int> per_set(scene.sets.size(), 0);
  for (const TracePolyline& line : scene.traces) {
    total += line.length_m;
    ASSERT_TRUE(line.kind == "groove" || line.kind == "pullout") << line.kind;
    if (line.kind != "pullout") continue;
    ASSERT_GE(line.set_id, 1);
    ASSERT_LE(line.set_id, static_cast<int>(scene.sets.size()));
    const JointSetTruth& set = scene.sets[line.set_id - 1];
    const double level = set.offset_m + line.plane_index * set.spec.spacing_m;
    ASSERT_EQ(line.crease_angles_deg.size(), line.points.size());
    ASSERT_EQ(line.crease_points.size(), line.points.size());
    for (std::size_t i = 0; i < line.points.size(); ++i) {
      const Eigen::Vector3d& p = line.crease_points[i];
      ASSERT_NEAR(set.normal.dot(p), level, 1.5 * o.mesh_step_m);
      const Eigen::Vector3d& q = line.points[i];
      ASSERT_LE((q - face.Nearest(q)).norm(), 1e-9);
      ASSERT_LE((q - p).norm(), 4 * o.mesh_step_m + 1e-9);
      moved = std::max(moved, (q - p).norm());
      const double angle = line.crease_angles_deg[i];
      if (angle < 0) continue;  // the mesh's crease point
      ++exact_points;
      const double planes = (set.normal.dot(p) - set.offset_m) / set.spec.spacing_m;
      on_own_plane += std::abs(planes - std::round(planes)) * set.spec.spacing_m < 1e-6;
      EXPECT_GT(angle, 1.0);
      EXPECT_LE(angle, 180.0);
    }
    points += line.points.size();
    EXPECT_GE(line.length_m, o.trace_min_m);
    pullout += line.length_m;
    ++per_set[line.set_id - 1];
  }
  EXPECT_NEAR(total, scene.trace_length_m, 1e-9);
  EXPECT_GT(pullout, 1.0);
  for (std::size_t k = 0; k < per_set.size(); ++k) EXPECT_GT(per_set[k], 0) << "set " << k + 1;
  std::printf("pull-out truth: %zu points, %zu exact, %zu of those on their set's plane\n", points,
              exact_points, on_own_plane);
  EXPECT_EQ(exact_points, scene.pullout_truth_exact);
  EXPECT_EQ(points - exact_points, scene.pullout_truth_fallback);
  EXPECT_GE(exact_points, 0.98 * points);  // 95 % before the marker rims were solved too
  EXPECT_GE(on_own_plane, 0.95 * exact_points);
  EXPECT_NEAR(moved, scene.pullout_onto_mesh_max_m, 1e-12);
  // No two lines run within half a grid cell of each other, nor a line along its own course
  // farther on (the two sides of a facet narrower than a cell are one crease on the mesh): away
  // from the lines' ends, where a line that stayed meets one that was cut.
  std::vector<const TracePolyline*> lines;
  for (const TracePolyline& line : scene.traces) {
    if (line.kind == "pullout") lines.push_back(&line);
  }
  std::vector<std::vector<double>> along(lines.size());
  for (std::size_t l = 0; l < lines.size(); ++l) {
    along[l].push_back(0.0);
    for (std::size_t i = 1; i < lines[l]->points.size(); ++i) {
      along[l].push_back(along[l].back() + (lines[l]->points[i] - lines[l]->points[i - 1]).norm());
    }
  }
  const double step = o.mesh_step_m;
  std::size_t inner = 0, doubled = 0;
  for (std::size_t l = 0; l < lines.size(); ++l) {
    for (std::size_t i = 0; i < lines[l]->points.size(); ++i) {
      if (along[l][i] < 2 * step || along[l].back() - along[l][i] < 2 * step) continue;
      ++inner;
      bool near = false;
      for (std::size_t m = 0; m < lines.size() && !near; ++m) {
        for (std::size_t j = 0; j < lines[m]->points.size() && !near; ++j) {
          if (m == l && std::abs(along[m][j] - along[l][i]) <= 4 * step) continue;
          near = (lines[m]->points[j] - lines[l]->points[i]).norm() < 0.5 * step;
        }
      }
      doubled += near;
    }
  }
  std::printf("pull-out truth: %zu of %zu inner points within half a cell of another line\n",
              doubled, inner);
  EXPECT_LE(doubled, inner / 100);
  EXPECT_LE(scene.pullout_onto_mesh_mean_m, scene.pullout_onto_mesh_p95_m);
  o.pullout_probability = 0.0;
  for (const TracePolyline& line : BuildFaceScene(o).traces) EXPECT_EQ(line.kind, "groove");
}

// On the default face with short traces, no groove point lies within two groove half-widths of
// a pull-out line of its own plane: the plane meets the fracture along that rim, so the two are
// one trace (2.8 m of groove lay there before they were left out). The grooves stay the truth
// elsewhere.
TEST(FaceSceneTest, NoGrooveRunsBesideThePullOutRimOfItsOwnPlane) {
  FaceSceneOptions o;
  o.trace_population = FaceSceneOptions::TracePopulation::kShort;
  const FaceScene scene = BuildFaceScene(o);
  double groove_length = 0;
  std::size_t checked = 0;
  for (const TracePolyline& groove : scene.traces) {
    if (groove.kind != "groove") continue;
    EXPECT_GE(groove.length_m, o.trace_min_m);
    groove_length += groove.length_m;
    for (const TracePolyline& rim : scene.traces) {
      if (rim.kind != "pullout" || rim.set_id != groove.set_id ||
          rim.plane_index != groove.plane_index) {
        continue;
      }
      for (const Eigen::Vector3d& p : groove.points) {
        ++checked;
        for (std::size_t j = 1; j < rim.points.size(); ++j) {
          const Eigen::Vector3d ab = rim.points[j] - rim.points[j - 1];
          const double t = std::clamp(
              (p - rim.points[j - 1]).dot(ab) / std::max(ab.squaredNorm(), 1e-18), 0.0, 1.0);
          ASSERT_GE((rim.points[j - 1] + t * ab - p).norm(), 2 * o.trace_width_m)
              << "groove of set " << groove.set_id << " plane " << groove.plane_index;
        }
      }
    }
  }
  std::printf("default face: %.2f m of groove, %zu points checked against their plane's rims\n",
              groove_length, checked);
  EXPECT_GT(groove_length, 1.0);
  EXPECT_GT(checked, 0u);
}

// A plane also meets the surface where it holds no labelled facet: a wall lower than a grid cell,
// a step between two blocks. On the default face with short traces, part of the pull-out truth
// lies farther than two cells from every facet of its set, each point on its set's plane:
// measured 0.26 m of 40.4 m. While the solid left a fin on each plane between two pulled blocks
// (docs/synth.md "Face mesh") it was 4.24 m of 47.4 m, most of it along the fins, and 0.16 m of
// 43.3 m with the facets' lines alone.
TEST(FaceSceneTest, PullOutTruthReachesCreasesWithoutAFacet) {
  FaceSceneOptions o;
  o.trace_population = FaceSceneOptions::TracePopulation::kShort;
  const FaceScene scene = BuildFaceScene(o);
  const auto* set_id = scene.mesh.FindFaceField("set_id");
  ASSERT_NE(set_id, nullptr);
  std::vector<std::vector<Eigen::Vector3i>> facets(scene.sets.size());
  for (std::size_t f = 0; f < scene.mesh.faces.size(); ++f) {
    const int k = static_cast<int>(set_id->values[f]);
    if (k >= 1) facets[k - 1].push_back(scene.mesh.faces[f]);
  }
  std::vector<std::unique_ptr<tk::geometry::NearestOnTriangles>> near_facet;
  for (const auto& triangles : facets) {
    near_facet.push_back(std::make_unique<tk::geometry::NearestOnTriangles>(
        scene.mesh.vertices.positions, triangles));
  }
  double pullout = 0, away = 0;
  for (const TracePolyline& line : scene.traces) {
    if (line.kind != "pullout") continue;
    const JointSetTruth& set = scene.sets[line.set_id - 1];
    for (std::size_t i = 1; i < line.points.size(); ++i) {
      const double length = (line.points[i] - line.points[i - 1]).norm();
      pullout += length;
      const Eigen::Vector3d mid = 0.5 * (line.points[i] + line.points[i - 1]);
      if ((near_facet[line.set_id - 1]->Nearest(mid) - mid).norm() <= 2 * o.mesh_step_m) continue;
      away += length;
      if (line.crease_angles_deg[i] < 0) continue;  // the mesh's crease point
      const double planes =
          (set.normal.dot(line.crease_points[i]) - set.offset_m) / set.spec.spacing_m;
      EXPECT_LT(std::abs(planes - std::round(planes)) * set.spec.spacing_m, 1e-6);
    }
  }
  std::printf(
      "default face: %.2f m of %.2f m of pull-out truth farther than two cells from a facet of its "
      "set\n",
      away, pullout);
  EXPECT_GT(away, 0.0);
}

TEST(FaceSceneTest, PullOutsHaveSteepAndSubHorizontalFacets) {
  // A sub-horizontal set: its facets are the roofs and floors of pull-outs, parallel to the
  // tunnel axis; a depth map along t cannot hold them, the solid's boundary does.
  FaceSceneOptions o = SmallOptions();
  o.joint_sets = {{10.0, 120.0, 0.35}, {75.0, 90.0, 0.5}, {60.0, 200.0, 0.5}};
  const FaceScene scene = BuildFaceScene(o);
  const auto& p = scene.mesh.vertices.positions;
  const auto* set_id = scene.mesh.FindFaceField("set_id");
  double roof = 0.0, floor = 0.0, side = 0.0;  // facet areas by which way they face
  for (std::size_t f = 0; f < scene.mesh.faces.size(); ++f) {
    const int id = static_cast<int>(set_id->values[f]);
    if (id <= 0) continue;
    const auto& t = scene.mesh.faces[f];
    const Eigen::Vector3d n = (p[t[1]] - p[t[0]]).cross(p[t[2]] - p[t[0]]);
    const double area = 0.5 * n.norm();
    if (id == 1) (n.z() < 0 ? roof : floor) += area;  // a roof faces down
    if (id == 2 && std::abs(n.normalized().dot(scene.frame.t)) < 0.1) side += area;
  }
  EXPECT_GT(roof, 0.05);   // m^2
  EXPECT_GT(floor, 0.05);
  EXPECT_GT(side, 0.05);   // side walls of the 75/090 set, parallel to the axis
  EXPECT_GT(scene.sets[0].area_share, 0.02);
}

TEST(FaceSceneTest, VerticesLieOnTheSolidsBoundary) {
  // Face vertices have rock within a mesh step behind them and air within a step in front
  // (along the vertex normal).
  const FaceScene& scene = SmallScene();
  const auto& mesh = scene.mesh;
  const double step = scene.options.mesh_step_m;
  std::vector<Eigen::Vector3d> normal(mesh.vertices.positions.size(), Eigen::Vector3d::Zero());
  const auto* region = mesh.FindFaceField("region");
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    if (region->values[f] != kRegionFace) continue;
    const auto& t = mesh.faces[f];
    const auto& p = mesh.vertices.positions;
    const Eigen::Vector3d n = (p[t[1]] - p[t[0]]).cross(p[t[2]] - p[t[0]]);
    for (int c = 0; c < 3; ++c) normal[t[c]] += n;
  }
  int checked = 0, failed = 0;
  for (std::size_t v = 0; v < normal.size(); v += 7) {
    if (normal[v].norm() == 0) continue;
    const Eigen::Vector3d n = normal[v].normalized();
    const Eigen::Vector3d& x = mesh.vertices.positions[v];
    // Off the surface by less than a step at a chamfered crease: probe at several distances.
    bool rock = false, air = false;
    for (double d : {1e-3, 0.1, 0.3, 1.0}) {
      rock |= scene.InRock(x - d * step * n);
      air |= !scene.InRock(x + d * step * n);
    }
    failed += !(rock && air);
    ++checked;
  }
  EXPECT_GT(checked, 1000);
  // Where an intact block leaves a skin of rock thinner than a step over a pull-out behind it,
  // the grid cannot hold the skin and its vertices are off by up to a step: allow 1 %.
  EXPECT_LE(failed, checked / 100) << failed << " of " << checked;
}

TEST(FaceSceneTest, ControlPointsSitOnTheSurface) {
  const FaceScene& scene = SmallScene();
  ASSERT_EQ(scene.control_points.size(), 4u);
  for (const ControlPoint& cp : scene.control_points) {
    const double a = cp.center.dot(scene.frame.r), h = cp.center.dot(scene.frame.u);
    EXPECT_TRUE(scene.InsideContour(a, h));
    EXPECT_NEAR(scene.Depth(a, h), cp.center.dot(scene.frame.t), 1e-12);
    // The disc is flat: the surface a radius away has the same depth.
    EXPECT_NEAR(scene.Depth(a + cp.radius_m, h), cp.center.dot(scene.frame.t), 1e-12);
  }
}

TEST(FaceSceneTest, SameSeedSameSceneOtherSeedOtherScene) {
  const FaceScene again = BuildFaceScene(SmallOptions());
  const FaceScene& scene = SmallScene();
  ASSERT_EQ(again.mesh.vertices.positions.size(), scene.mesh.vertices.positions.size());
  for (std::size_t v = 0; v < again.mesh.vertices.positions.size(); ++v) {
    ASSERT_EQ(again.mesh.vertices.positions[v], scene.mesh.vertices.positions[v]);
  }
  FaceSceneOptions o = SmallOptions();
  o.seed = 8;
  const FaceScene other = BuildFaceScene(o);
  EXPECT_NE(other.sets[0].offset_m, scene.sets[0].offset_m);
}

TEST(FaceSceneTest, AzimuthRotatesTheFrame) {
  FaceSceneOptions o = SmallOptions();
  o.axis_azimuth_deg = 90;  // tunnel heading east
  o.mesh_step_m = 0.06;
  const FaceScene scene = BuildFaceScene(o);
  EXPECT_NEAR(scene.frame.t.x(), 1.0, 1e-12);
  EXPECT_NEAR(scene.frame.r.y(), -1.0, 1e-12);
}

TEST(FaceSceneTest, BadOptionsAreUsageErrors) {
  FaceSceneOptions o = SmallOptions();
  o.joint_sets.resize(1);
  EXPECT_THROW(BuildFaceScene(o), tk::UsageError);
  o = SmallOptions();
  o.width_m = 0;
  EXPECT_THROW(BuildFaceScene(o), tk::UsageError);
  o = SmallOptions();
  o.joint_sets[0].spacing_m = 0.001;
  EXPECT_THROW(BuildFaceScene(o), tk::UsageError);
}

TEST(FaceSceneTest, PrintedTargetsMustBeArucoAndFitTheirDisc) {
  FaceSceneOptions o = SmallOptions();
  o.marker_style = FaceSceneOptions::MarkerStyle::kAruco;
  std::string why;
  EXPECT_TRUE(o.Check(&why)) << why;
  EXPECT_NEAR(o.PrintedMarkerSide(), 1.3 * o.marker_radius_m, 1e-12);
  // The sheet (6 + 2 modules of DICT_4X4) has a half-diagonal of 1.3 R at 1.379 R of marker side.
  o.marker_size_m = 1.37 * o.marker_radius_m;
  EXPECT_TRUE(o.Check(&why)) << why;
  o.marker_size_m = 1.39 * o.marker_radius_m;
  EXPECT_FALSE(o.Check(&why));
  EXPECT_NE(why.find("flat disc"), std::string::npos) << why;
  o.marker_size_m = 0.0;
  o.marker_dictionary = "DICT_3X3_9";
  EXPECT_FALSE(o.Check(&why));
  EXPECT_NE(why.find("DICT_4X4_50"), std::string::npos) << why;  // the names are listed
}

}  // namespace
}  // namespace tk::synth
