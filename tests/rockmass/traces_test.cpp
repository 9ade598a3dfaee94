#include "tk/rockmass/traces.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "test_meshes.hpp"
#include "tk/core/error.hpp"

namespace tk::rockmass {
namespace {

// The bars: >= 80 % of the true length found and <= 20 % of the extracted length false,
// within two mean edge lengths; total length and density within 15 %.
constexpr double kMinRecall = 0.8;
constexpr double kMinPrecision = 0.8;
constexpr double kLengthTolRel = 0.15;

struct Crease {
  Eigen::Vector2d a, b;
};

double DistanceToSegment(const Eigen::Vector2d& p, const Crease& c) {
  const Eigen::Vector2d ab = c.b - c.a;
  const double t = std::clamp((p - c.a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return (c.a + t * ab - p).norm();
}

// A 2 x 2 m grid (step 2 cm) over [-1, 1]^2 on a gentle wave, with V-shaped creases of depth
// `depth` and half-width `half_width` planted along the segments: a mesh that did not come from
// synth.
io::TriangleMesh CreasedPlane(const std::vector<Crease>& creases, double depth, double half_width) {
  io::TriangleMesh mesh = testing::PlaneGrid(2.0, 100);  // [0, 2]^2
  for (Eigen::Vector3d& p : mesh.vertices.positions) {
    p.x() -= 1.0;
    p.y() -= 1.0;
    const Eigen::Vector2d q(p.x(), p.y());
    double z = 0.01 * std::sin(2 * M_PI * q.x()) * std::cos(2 * M_PI * q.y() / 1.5);
    double groove = 0;
    for (const Crease& c : creases) {
      groove = std::max(groove, depth * std::max(0.0, 1.0 - DistanceToSegment(q, c) / half_width));
    }
    p.z() = z - groove;
  }
  return mesh;
}

std::vector<std::vector<Eigen::Vector3d>> CreaseLines(const io::TriangleMesh& mesh,
                                                      const std::vector<Crease>& creases,
                                                      double depth) {
  std::vector<std::vector<Eigen::Vector3d>> lines;
  (void)mesh;
  for (const Crease& c : creases) {
    std::vector<Eigen::Vector3d> line;
    for (int i = 0; i <= 100; ++i) {
      const Eigen::Vector2d q = c.a + (i / 100.0) * (c.b - c.a);
      line.emplace_back(q.x(), q.y(),
                        0.01 * std::sin(2 * M_PI * q.x()) * std::cos(2 * M_PI * q.y() / 1.5) - depth);
    }
    lines.push_back(line);
  }
  return lines;
}

// Three V-grooves planted in a mesh that did not come from synth (computed cotangent mean
// curvature, no field), with the bars. Measured: 3 traces, recall 1.000, precision 1.000,
// length ratio 1.065 (the groove's end caps add a little length beyond the crease's ends).
TEST(Traces, FindsPlantedCreasesOnAnAnalyticMesh) {
  // CreasedPlane spans [-1, 1]^2.
  const std::vector<Crease> creases = {{{-0.8, -0.7}, {0.5, -0.5}},
                                       {{-0.6, 0.6}, {-0.1, 0.0}},
                                       {{0.4, 0.4}, {0.7, 0.6}}};
  const io::TriangleMesh mesh = CreasedPlane(creases, 0.03, 0.06);
  TraceOptions options;  // no curvature field: computed (mean curvature)
  const TraceResult result = ExtractTraces(mesh, options);
  EXPECT_EQ(result.curvature_source, "computed (mean)");
  const auto truth = CreaseLines(mesh, creases, 0.03);
  const auto cmp =
      CompareWithTruth(mesh, TracePolylines(mesh, result), truth, 2 * result.mean_edge_length_m);
  std::printf("planted creases: %zu traces, recall %.3f, precision %.3f, length ratio %.3f, "
              "density ratio %.3f\n",
              result.traces.size(), cmp.recall, cmp.precision, cmp.length_ratio, cmp.density_ratio);
  EXPECT_GE(cmp.recall, kMinRecall);
  EXPECT_GE(cmp.precision, kMinPrecision);
  EXPECT_NEAR(cmp.length_ratio, 1.0, kLengthTolRel);
  EXPECT_NEAR(cmp.density_ratio, 1.0, kLengthTolRel);
  EXPECT_EQ(result.stats.count, 3u);
  // The longest crease (1.32 m, from (-0.8,-0.7) to (0.5,-0.5)): trend of the line pointing down
  // is along +-x, plunge near the slope of the wave (small).
  ASSERT_FALSE(result.traces.empty());
  EXPECT_NEAR(result.traces[0].length_m, std::hypot(1.3, 0.2), 0.1);
  EXPECT_LT(result.traces[0].plunge_deg, 5.0);
}

// The three V-grooves above with noise as on a mesh reconstructed from photos (1-2 mm on 9-10 mm
// triangles there; 3 mm normal to the plane on the 2 cm grid here, Gaussian, fixed seed): the
// noise tilts each triangle by several degrees, about as much as a groove bends one edge, and
// the response of the edge angles between vertex normals lines the whole mesh. With the normals
// averaged over 3.5 cm (the radius the face chain's reconstructions take, chosen on seeds 4 and
// 6) the grooves stand out again. The angle term alone, as in the face chain, where the
// `curvature` field is curvature's surface variation, under the least curvature span (the
// cotangent mean curvature of a noisy mesh is noise too: with it, precision 0.242 averaged).
// Measured: 115 traces, recall 1.000, precision 0.097, length ratio 13.2 with the vertices' own
// normals; 3 traces, 1.000, 1.000, 1.055 averaged.
TEST(Traces, AveragedNormalsFindTheCreasesOfANoisyMesh) {
  const std::vector<Crease> creases = {
      {{-0.8, -0.7}, {0.5, -0.5}}, {{-0.6, 0.6}, {-0.1, 0.0}}, {{0.4, 0.4}, {0.7, 0.6}}};
  io::TriangleMesh mesh = CreasedPlane(creases, 0.03, 0.06);
  std::mt19937 random(7);
  std::normal_distribution<double> noise(0.0, 0.003);
  for (Eigen::Vector3d& p : mesh.vertices.positions) p.z() += noise(random);
  const auto truth = CreaseLines(mesh, creases, 0.03);
  auto run = [&](double radius) {
    TraceOptions options;
    options.normal_radius_m = radius;
    options.weight_curvature = 0;
    const TraceResult result = ExtractTraces(mesh, options);
    const auto cmp =
        CompareWithTruth(mesh, TracePolylines(mesh, result), truth, 2 * result.mean_edge_length_m);
    std::printf(
        "noisy planted creases (normal noise %.2f deg), normals averaged over %.3f m: %zu traces, "
        "recall %.3f, precision %.3f, length ratio %.3f\n",
        result.normal_noise_deg, result.normal_radius_m, result.traces.size(), cmp.recall,
        cmp.precision, cmp.length_ratio);
    return cmp;
  };
  const auto raw = run(0.0);
  const auto averaged = run(0.035);
  EXPECT_GE(averaged.recall, kMinRecall);
  EXPECT_GE(averaged.precision, kMinPrecision);
  EXPECT_NEAR(averaged.length_ratio, 1.0, kLengthTolRel);
  EXPECT_LT(raw.precision, kMinPrecision);
  // The default takes the radius from the mesh's normal noise and meets the same bars.
  const auto automatic = run(kAutoNormalRadius);
  EXPECT_GE(automatic.recall, kMinRecall);
  EXPECT_GE(automatic.precision, kMinPrecision);
  EXPECT_NEAR(automatic.length_ratio, 1.0, kLengthTolRel);
}

// Two V-grooves meeting at a right angle make one L-shaped region; its paths run inside it, and
// one trace rounds the corner along both grooves. Measured: 1 trace, recall 1.000, precision
// 1.000, length ratio 1.001 (the same with --free-paths).
TEST(Traces, OneTraceRoundsTheCornerOfAnLShapedRegion) {
  const std::vector<Crease> creases = {{{-0.6, -0.4}, {0.2, -0.4}}, {{0.2, -0.4}, {0.2, 0.5}}};
  const io::TriangleMesh mesh = CreasedPlane(creases, 0.03, 0.06);
  const TraceResult result = ExtractTraces(mesh, TraceOptions{});
  const auto cmp = CompareWithTruth(mesh, TracePolylines(mesh, result),
                                    CreaseLines(mesh, creases, 0.03), 2 * result.mean_edge_length_m);
  EXPECT_EQ(result.traces.size(), 1u);
  EXPECT_GE(cmp.recall, kMinRecall);
  EXPECT_GE(cmp.precision, kMinPrecision);
  EXPECT_NEAR(cmp.length_ratio, 1.0, kLengthTolRel);
}

// A ladder of V-grooves: two rails 1.2 m long, 0.3 m apart, and three rungs between them, with
// the bars: a network of creases with loops, whose rims close into a loop inside each cell.
// Measured: 7 traces, recall 0.877, precision 0.848, length ratio 0.959 (0.955 with the 20 deg cap
// of before; with the 25 deg cap 0.920 / 0.760 / 1.085: a rim beside a stretch of rail no trace
// covered was kept; with a duplicate share of 0.6, 9 traces, precision 0.775).
TEST(Traces, FindsTheCreasesOfALadder) {
  std::vector<Crease> creases = {{{-0.6, -0.15}, {0.6, -0.15}}, {{-0.6, 0.15}, {0.6, 0.15}}};
  for (double x : {-0.4, 0.0, 0.4}) creases.push_back({{x, -0.15}, {x, 0.15}});
  const io::TriangleMesh mesh = CreasedPlane(creases, 0.03, 0.06);
  const TraceResult result = ExtractTraces(mesh, TraceOptions{});
  const auto cmp = CompareWithTruth(mesh, TracePolylines(mesh, result),
                                    CreaseLines(mesh, creases, 0.03), 2 * result.mean_edge_length_m);
  std::printf("ladder: %zu traces, recall %.3f, precision %.3f, length ratio %.3f\n",
              result.traces.size(), cmp.recall, cmp.precision, cmp.length_ratio);
  EXPECT_GE(cmp.recall, kMinRecall);
  EXPECT_GE(cmp.precision, kMinPrecision);
  EXPECT_NEAR(cmp.length_ratio, 1.0, kLengthTolRel);
}

TEST(Traces, SmoothSurfaceWithoutCreasesGivesNoLongTraces) {
  const io::TriangleMesh mesh = CreasedPlane({}, 0.0, 0.03);
  const TraceResult result = ExtractTraces(mesh, TraceOptions{});
  // The gentle wave has no discontinuity; whatever remains is short and sparse.
  EXPECT_LT(result.stats.density_per_m, 0.3);
}

TEST(Traces, UsesTheCurvatureFieldWhenPresent) {
  const std::vector<Crease> creases = {{{-0.5, 0.0}, {0.5, 0.0}}};
  io::TriangleMesh mesh = CreasedPlane(creases, 0.02, 0.03);
  // A field that marks only a different line: the traces must follow the field, not the mesh.
  auto& field = mesh.vertices.AddField("curvature", io::ScalarType::kFloat32);
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    const Eigen::Vector3d& p = mesh.vertices.positions[v];
    field.values[v] = std::abs(p.y() - 0.5) < 0.015 && std::abs(p.x()) < 0.5 ? 50.0 : 0.0;
  }
  TraceOptions options;
  options.weight_normal = 0.0;
  const TraceResult result = ExtractTraces(mesh, options);
  EXPECT_EQ(result.curvature_source, "field curvature");
  ASSERT_GE(result.traces.size(), 1u);
  EXPECT_NEAR(result.traces[0].centroid.y(), 0.5, 0.03);
}

TEST(Traces, StatisticsFollowEquations8And9) {
  // Two straight polylines of 0.5 m and 1.5 m on a 2 x 2 m plane: density 2 / 4 = 0.5 m/m^2.
  const io::TriangleMesh mesh = testing::PlaneGrid(2.0, 10);
  const std::vector<std::vector<Eigen::Vector3d>> lines = {
      {{0, 0, 0}, {0.5, 0, 0}}, {{-0.7, -0.5, 0}, {0.8, -0.5, 0}}};
  const TraceStatistics st = ComputeTraceStatistics(mesh, lines);
  EXPECT_EQ(st.count, 2u);
  EXPECT_NEAR(st.total_length_m, 2.0, 1e-12);
  EXPECT_NEAR(st.density_per_m, 0.5, 1e-9);
  EXPECT_NEAR(st.projected_area_m2, 4.0, 1e-9);
  EXPECT_NEAR(st.share_0p1_to_0p9, 0.5, 1e-12);
  EXPECT_NEAR(st.share_over_1, 0.5, 1e-12);
  EXPECT_EQ(st.histogram[5], 1u);
  EXPECT_EQ(st.histogram[15], 1u);
}

// Recall by class: a true line of two 1 m segments of different classes, an extracted trace
// along the first only; a class without segments has no length.
TEST(Traces, RecallByClassSplitsTheTrueLengthBySegment) {
  const std::vector<std::vector<Eigen::Vector3d>> truth = {
      {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}}};
  const std::vector<std::vector<Eigen::Vector3d>> extracted = {{{0, 0.005, 0}, {1, 0.005, 0}}};
  const auto by = RecallByClass(extracted, truth, {{0, 1}}, {"sharp", "gentle", "none"}, 0.01);
  ASSERT_EQ(by.size(), 3u);
  EXPECT_EQ(by[0].name, "sharp");
  EXPECT_NEAR(by[0].true_length_m, 1.0, 1e-12);
  EXPECT_NEAR(by[0].recall, 1.0, 0.01);
  EXPECT_NEAR(by[1].true_length_m, 1.0, 1e-12);
  EXPECT_NEAR(by[1].recall, 0.0, 0.01);
  EXPECT_EQ(by[2].true_length_m, 0.0);
  EXPECT_THROW(RecallByClass(extracted, truth, {{0}}, {"a"}, 0.01), Error);      // one short
  EXPECT_THROW(RecallByClass(extracted, truth, {{0, 3}}, {"a"}, 0.01), Error);   // out of range
}

TEST(Traces, RejectsBadOptionsAndEmptyMeshes) {
  TraceOptions o;
  std::string why;
  o.response_threshold = 1.5;
  EXPECT_FALSE(o.Check(&why));
  o = TraceOptions{};
  o.weight_curvature = 2.0;  // the product form needs weights <= 1
  EXPECT_FALSE(o.Check(&why));
  o = TraceOptions{};
  o.duplicate_m = -0.01;
  EXPECT_FALSE(o.Check(&why));
  EXPECT_NE(why.find("--duplicate-m"), std::string::npos) << why;
  o = TraceOptions{};
  o.path_angle_span_deg = 200;
  EXPECT_FALSE(o.Check(&why));
  EXPECT_NE(why.find("--path-angle-span-deg"), std::string::npos) << why;
  o = TraceOptions{};
  o.duplicate_angle_deg = 100;
  EXPECT_FALSE(o.Check(&why));
  EXPECT_NE(why.find("--duplicate-angle-deg"), std::string::npos) << why;
  o = TraceOptions{};
  o.skeleton_branch_m = -0.05;
  EXPECT_FALSE(o.Check(&why));
  EXPECT_NE(why.find("--skeleton-branch-m"), std::string::npos) << why;
  o = TraceOptions{};
  o.normal_radius_m = -0.01;
  EXPECT_FALSE(o.Check(&why));
  EXPECT_NE(why.find("--normal-radius-m"), std::string::npos) << why;
  EXPECT_THROW(TraceCandidatesFromName("everywhere"), tk::UsageError);
  for (auto c : {TraceCandidates::kBoth, TraceCandidates::kSkeleton, TraceCandidates::kRegions}) {
    EXPECT_EQ(TraceCandidatesFromName(TraceCandidatesName(c)), c);
  }
  io::TriangleMesh empty;
  EXPECT_THROW(ExtractTraces(empty, TraceOptions{}), tk::Error);
}

}  // namespace
}  // namespace tk::rockmass
