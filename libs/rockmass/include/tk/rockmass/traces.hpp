// Structural traces of a face mesh by minimum-cost paths, [face-blasting] §3.2.2 eq. 5-9
// (docs/traces.md has the formulas, the defaults and why).
//
// The mesh is a weighted graph: vertices are nodes, mesh edges are graph edges. Per vertex the
// curvature K (the mesh's `curvature` vertex field when it has one, else computed by
// tk/rockmass/curvature.hpp) and per edge the normal angle Theta = angle(n_i, n_j) are normalised
// to [0, 1] over the mesh (eq. 6, 7: min-max, or clipped at a quantile so one spike does not
// flatten the rest; the angle's span capped so a strong break counts in full). Edge cost (eq. 5;
// its exact form is lost in the paper's text, so a family):
//   kProduct   w = d * (eps + (1 - a K^) (1 - b Theta^))
//   kInverse   w = d / (eps + a K^ + b Theta^)
// with d the edge length and K^ the mean of the two vertices' normalised curvature: paths through
// high curvature and across orientation breaks are cheap.
// Candidate endpoints: the combined response per vertex r = 1 - (1 - a K^)(1 - b Theta^max)
// (Theta^max the largest normalised angle of its edges) is thresholded with hysteresis. The high
// set is thinned to a skeleton one vertex wide along its crest (loops kept, short spurs pruned),
// and both the skeleton's connected sets and the high-response regions themselves are reduced to
// terminal points greedily (the two ends of the longest geodesic, then the farthest remaining
// point from the paths so far, branch by branch).
// Dijkstra's algorithm joins each endpoint pair (a branch end to the nearest path vertex).
// Paths shorter than the minimum length, paths mostly outside the high-response region, and paths
// mostly within a few cm of a longer path (duplicates) are removed; path ends whose response
// falls off (a groove's end cap) are trimmed.
// Per trace: ordered vertices, length (eq. 8), best-fit line and its trend / plunge. Overall:
// count, total length, length statistics and histogram, density = total length projected on the
// plane perpendicular to the mean normal / area projected there (eq. 9).
// Units follow the mesh (metres). Throws tk::Error for a mesh without faces of positive area.
#pragma once

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "tk/core/progress.hpp"
#include "tk/io/point_cloud.hpp"
#include "tk/rockmass/curvature.hpp"

namespace tk::rockmass {

enum class TraceCostForm { kProduct, kInverse };
enum class TraceNormalisation { kMinMax, kQuantile };
// Where the candidate paths are sought: on the skeleton the high-response set thins to, in each
// high-response region as a whole, or both (the filters take the regions' paths first).
enum class TraceCandidates { kBoth, kSkeleton, kRegions };

const char* TraceCostFormName(TraceCostForm form);            // "product", "inverse"
TraceCostForm TraceCostFormFromName(const std::string& name);  // throws tk::UsageError
const char* TraceNormalisationName(TraceNormalisation n);      // "minmax", "quantile"
TraceNormalisation TraceNormalisationFromName(const std::string& name);
const char* TraceCandidatesName(TraceCandidates c);             // "both", "skeleton", "regions"
TraceCandidates TraceCandidatesFromName(const std::string& name);  // throws tk::UsageError

// TraceOptions::normal_radius_m chosen from the mesh: kNoisyMeshNormalRadiusM where its normal
// noise is above kNoisyMeshNormalDeg, else 0. The gate lies between the normal noise of exact
// `synth face` meshes (0.32-0.34 deg) and of the face meshes poisson reconstructs from its photos
// (2.44-2.62 deg); the radius was chosen on the reconstructions of two faces (docs/traces.md). A
// radius in edge lengths (3.56, the same 3.5 cm there) failed a coarser, noisier mesh (2.3 cm
// edges, 10 deg: 8.3 cm, precision 0.74), where 3.5 cm meets the bars.
constexpr double kAutoNormalRadius = -1.0;
constexpr double kNoisyMeshNormalDeg = 1.0;
constexpr double kNoisyMeshNormalRadiusM = 0.035;

struct TraceOptions {
  TraceCostForm cost = TraceCostForm::kProduct;
  double weight_curvature = 1.0;  // a
  double weight_normal = 1.0;     // b
  double epsilon = 0.05;          // eps: no edge is free
  TraceNormalisation normalisation = TraceNormalisation::kQuantile;
  double quantile = 0.995;          // kQuantile: K and Theta are clipped at this quantile
  double delta = 1e-12;            // eq. 6: avoids a division by zero on a flat mesh
  // Least span of the normalisation (K_max - K_min, Theta_max - Theta_min): a smooth face,
  // whose largest values are small, keeps small responses instead of being stretched to [0, 1].
  double min_curvature_span = 2.0;  // in the curvature's unit (1/m for mean curvature)
  double min_angle_span_deg = 5.0;
  // Most span of the angle normalisation (0 = none): a break of this many degrees counts in full,
  // so the 90 deg steps of a pull-out do not push the 20-30 deg creases of other joints below the
  // threshold.
  double max_angle_span_deg = 19.5;
  // The same cap for the edge costs the paths follow (0 = none): inside a high-response region,
  // where the response of a pull-out's crease is 1 all across its chamfer, a wider span keeps the
  // path on the sharpest edges instead of the shortest way through the band.
  double path_angle_span_deg = 40.0;
  // The normals whose edge angles Theta are taken: each vertex's the area-weighted mean of the
  // vertex normals within this distance (straight-line, flooded over the mesh; 0 = its own). On
  // a mesh reconstructed from photos the noise tilts each triangle by a few degrees, as much as
  // a crease bends one edge; a few cm average the noise out and keep the bends.
  // kAutoNormalRadius: from the mesh's normal noise (TriangleNormalNoiseDeg, above).
  double normal_radius_m = kAutoNormalRadius;
  double response_threshold = 0.6;  // high-response region: r >= this
  // Hysteresis: vertices with r >= this joined to a high-response region belong to it (0 or >=
  // the threshold: none)
  double grow_threshold = 0.55;
  double min_length_m = 0.1;        // shorter paths are removed (Table 3 starts at 0.1 m)
  // The min-cost paths run inside their high-response region; with free_paths they may leave it
  // (eq. 7 on the whole mesh), and min_support then drops those mostly outside it.
  bool free_paths = false;
  double min_support = 0.6;         // share of a path's vertices in the high-response region
  // A path with more than duplicate_share of its vertices within duplicate_m (straight-line) of a
  // longer trace, running alongside it (directions within duplicate_angle_deg), is dropped: a
  // second line along one crease, or along a groove's shoulder, whose convex rim about 1.7 groove
  // half-widths off its bottom also responds. A path that crosses or meets a trace, such as a
  // chord between two sides of a crease loop, is no duplicate of it (90 = any direction).
  double duplicate_share = 0.58;
  double duplicate_m = 0.075;
  double duplicate_angle_deg = 45.0;
  // A path's end vertices with a response below this share of the path's median response are
  // trimmed (the end cap of a groove: its rim is high-response but lies beyond the crease's end).
  double end_trim = 0.9;            // 0 = no trimming
  // Branches per region (or skeleton piece): the crease network of a pull-out is one region with
  // dozens.
  int max_branches = 100;
  TraceCandidates candidates = TraceCandidates::kBoth;
  // A branch of a region's paths reaches at least this far from the rest (the shortest trace
  // counted); also the shortest spur the thinned skeleton keeps.
  double min_branch_m = 0.15;
  // The same for the paths along the thinned skeleton, whose spurs are already pruned: a chord
  // of a crease loop is reached by a branch from its middle, half its length away.
  double skeleton_branch_m = 0.05;
  // Half-window of the moving average along a path before its length is measured: a path on
  // mesh edges zigzags around the true line and is up to ~1.3x longer (0 = raw edges).
  int smooth_half_window = 4;
  std::string curvature_field = "curvature";  // vertex field to use when present
  CurvatureOptions curvature{CurvatureMeasure::kMean, 0.1};  // when the field is absent
  Eigen::Vector3d up = Eigen::Vector3d::UnitZ();  // for trend / plunge (x east, y north)
  bool Check(std::string* why) const;
};

struct Trace {
  std::vector<int> vertices;  // ordered, mesh vertex indices
  std::vector<Eigen::Vector3d> points;  // the vertices smoothed along the path (local frame)
  double length_m = 0;        // eq. 8, of `points`
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();   // mesh (local) coordinates
  Eigen::Vector3d direction = Eigen::Vector3d::UnitX();  // best-fit line, pointing down
  double trend_deg = 0, plunge_deg = 0;
  double mean_response = 0;
};

struct TraceStatistics {
  std::size_t count = 0;
  double total_length_m = 0, mean_m = 0, median_m = 0, min_m = 0, max_m = 0, std_m = 0;
  double share_0p1_to_0p9 = 0;  // share of traces with 0.1 <= L <= 0.9 m (Table 3)
  double share_over_1 = 0;      // share with L > 1 m
  double histogram_bin_m = 0.1;
  std::vector<std::size_t> histogram;  // counts per bin from 0; the last bin holds the rest
  Eigen::Vector3d mean_normal = Eigen::Vector3d::UnitZ();
  double projected_length_m = 0, projected_area_m2 = 0;
  double density_per_m = 0;  // eq. 9: projected length / projected area [m/m^2]
};

struct TraceResult {
  std::vector<Trace> traces;  // by decreasing length
  TraceStatistics stats;
  std::string curvature_source;  // "field curvature" or "computed (mean)"
  double mean_edge_length_m = 0;
  double normal_noise_deg = 0;  // TriangleNormalNoiseDeg of the mesh
  double normal_radius_m = 0;   // the normals' averaging radius used (0: their own)
  std::size_t edges = 0, high_vertices = 0, regions = 0, candidate_paths = 0;
  std::size_t removed_short = 0, removed_unsupported = 0, removed_duplicate = 0;
  std::vector<double> response;  // per vertex, r
  // Per horizontal band of the face seen from the tunnel (upper, middle_upper, middle, lower as
  // in discontinuity_sets.hpp, over the extent of the face centroids): trace length (by segment
  // midpoint), area and their ratio [m/m^2], unprojected.
  std::array<double, 4> zone_length_m{}, zone_area_m2{}, zone_density_per_m{};
};

TraceResult ExtractTraces(const io::TriangleMesh& mesh, const TraceOptions& options,
                          core::Progress& progress = core::NullProgress());

TraceStatistics ComputeTraceStatistics(const io::TriangleMesh& mesh,
                                       const std::vector<std::vector<Eigen::Vector3d>>& polylines);

// Polylines of the traces (their smoothed points) in mesh-local coordinates.
std::vector<std::vector<Eigen::Vector3d>> TracePolylines(const io::TriangleMesh& mesh,
                                                         const TraceResult& result);

// Comparison with true trace lines (e.g. `synth face`'s traces.json): recall = share of the true
// length within `tolerance_m` of an extracted trace, precision = share of the extracted length
// within `tolerance_m` of a true one (both sampled every tolerance / 4).
struct TraceTruthComparison {
  double tolerance_m = 0;
  double true_length_m = 0, extracted_length_m = 0;
  double recall = 0, precision = 0;
  double length_ratio = 0;   // extracted / true total length
  double density_ratio = 0;  // eq. 9 densities, both projected on the mesh's mean-normal plane
  std::size_t true_count = 0, extracted_count = 0;
};
TraceTruthComparison CompareWithTruth(const io::TriangleMesh& mesh,
                                      const std::vector<std::vector<Eigen::Vector3d>>& extracted,
                                      const std::vector<std::vector<Eigen::Vector3d>>& truth,
                                      double tolerance_m);

// Recall by class of true segment: segment i (points i to i + 1) of true line l has class
// segment_class[l][i], an index into `names` (e.g. by kind and by how sharp the true crease is).
// Each class: its true length and the share of it within `tolerance_m` of an extracted trace.
struct TraceRecallClass {
  std::string name;
  double true_length_m = 0, recall = 0;
};
std::vector<TraceRecallClass> RecallByClass(
    const std::vector<std::vector<Eigen::Vector3d>>& extracted,
    const std::vector<std::vector<Eigen::Vector3d>>& truth,
    const std::vector<std::vector<int>>& segment_class, const std::vector<std::string>& names,
    double tolerance_m);

}  // namespace tk::rockmass
