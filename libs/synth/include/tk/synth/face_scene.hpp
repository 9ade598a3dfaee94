// The geometry of a synthetic blasted tunnel face with exact ground truth (docs/synth.md "face").
//
// Frame: world x = east, y = north, z = up, metres. The tunnel axis is horizontal with azimuth
// `axis_azimuth_deg` (clockwise from north); the unit vectors of the tunnel frame are
//   t = (sin az, cos az, 0)   along the axis, from the cameras into the rock,
//   r = (cos az, -sin az, 0)  to the right of a viewer looking along t,
//   u = (0, 0, 1)             up,
// and a point with tunnel coordinates (a, s, h) is  a r + s t + h u  in the world. The design face
// is the plane s = 0 (the world origin is the centre of the face at floor level); the cameras
// stand at s < 0.
//
// The rock mass is cut by 2-4 persistent joint sets; set k is the plane family
//   n_k . x = offset_k + i spacing_k   (i integer),
// n_k the upward unit normal of dip / dip direction (tk/geometry/orientation.hpp: dip = acos(n_z),
// dip direction = atan2(n_x, n_y) mod 360, as [face-blasting] §3.2.1 eq. 2). The planes cut the rock into
// blocks (cells). The blast breaks the rock along a rough fracture surface s = F(a, h) (design
// face + zones of protrusion and undercut + multi-scale roughness); some blocks cut by it are
// pulled out whole (probability `pullout_probability`), down to at most `pullout_depth_m`
// behind F, exposing the joint planes that bound them as exact planar facets with steps between
// them. The exposed face is the boundary of that rock solid (fallen blocks included wherever
// they reach, so pull-outs have steep side walls, roofs and floors), meshed by marching
// tetrahedra on a 3D grid of `mesh_step_m` (docs/synth.md "Face mesh").
//
// Labels (per-face `set_id` in the mesh): 1..K a facet lying exactly in a plane of joint set k;
// -1 face surface that is no joint plane (fresh fracture, pull-out bottom, and the one-cell
// chamfer along creases); -2 tunnel wall and roof; -3 floor. Per-face `region`: 0 face, 1
// wall/roof, 2 floor, 3 hidden face fringe.
//
// Traces ([face-blasting] §3.2.2): where the exposed surface crosses a joint plane, i.e. where the
// block behind the surface changes. A joint is open (a visible trace) where its persistence noise
// is above a threshold (`persistence` = open share of the plane) or next to a pull-out.
//
// Curvature (per-vertex `curvature`, 1/m): the signed mean curvature of the face, positive
// where the surface bulges toward the tunnel (protrusion), negative in hollows. Analytic (central
// differences of the C2 fracture surface F at 1 mm) on the fracture and the pull-out bottom; 0 on
// joint facets; at creases the discrete mean curvature of the mesh (dihedral angles). Walls and
// roof carry the curvature of the smooth design contour (0 on straight walls, -1/(2 R) on a
// circular arch of radius R); the floor 0.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "tk/core/progress.hpp"
#include "tk/io/point_cloud.hpp"

namespace tk::synth {

struct JointSetSpec {
  double dip_deg = 60.0;
  double dip_direction_deg = 180.0;
  double spacing_m = 0.5;
};

// Parses "DIP/DIPDIR/SPACING" (degrees, degrees, metres), e.g. "60/180/0.5". Throws
// tk::UsageError naming the text when it is malformed.
JointSetSpec ParseJointSet(const std::string& text);

struct FaceSceneOptions {
  double width_m = 4.0;    // excavation width (span of the walls)
  double height_m = 3.0;   // excavation height (floor to crown)
  double axis_azimuth_deg = 0.0;
  std::vector<JointSetSpec> joint_sets = {{60.0, 180.0, 0.45}, {70.0, 30.0, 0.6},
                                          {80.0, 340.0, 0.7}};
  double mesh_step_m = 0.02;
  double roughness_m = 0.015;             // amplitude of the longest roughness wavelength
  double roughness_wavelength_m = 0.8;    // longest wavelength; halves per octave down to 4 steps
  double pullout_probability = 0.45;      // share of blocks cut by the fracture that fall out
  double pullout_depth_m = 0.25;          // deepest pull-out behind the fracture surface
  double persistence = 0.6;               // open share of each joint plane (visible traces)
  // Trace population (docs/synth.md "Traces"): kPlanes, every open stretch of a persistent joint
  // plane where the block behind the surface changes (long traces, no geometry of their own);
  // kShort, short open joints of lognormal length carved as grooves into the fracture surface
  // (the population of [face-blasting] §3.2.2 Table 3: most 0.1-0.9 m, few over 1 m).
  enum class TracePopulation { kPlanes, kShort };
  TracePopulation trace_population = TracePopulation::kPlanes;
  double trace_mean_m = 0.6;         // kShort: mean trace length (lognormal)
  double trace_sd_m = 0.4;           // kShort: its standard deviation
  double trace_min_m = 0.1;          // kShort: lengths outside [min, max] are drawn again
  double trace_max_m = 2.3;
  double trace_termination = 0.3;    // kShort: share of trace ends stopping at an earlier trace
  double trace_width_m = 0.025;      // kShort: groove half-width (Gaussian sigma)
  double trace_depth_m = 0.02;       // kShort: groove depth into the rock
  int zones = 3;                          // zones of protrusion / undercut
  double protrusion_m = 0.25;             // peak of the first zone, toward the tunnel
  double undercut_m = 0.2;                // peak of the second zone, into the rock
  double wall_length_m = 6.0;             // tunnel wall/roof/floor stub in front of the face
  double overbreak_m = 0.05;              // largest outward roughness of the wall contour
  int markers = 4;                        // flat circular targets (control points) on the face
  double marker_radius_m = 0.05;          // the flat disc under a target is 1.3 x this in radius
  // What is printed on the flat disc (docs/synth.md "Targets"): kCoded, a black disc with a white
  // centre dot and an 8-sector code; kAruco, an ArUco marker of `marker_dictionary` (id = the
  // control point's id) as a printed square: the marker's black border and bits, `marker_size_m`
  // on a side (0 = 1.3 x marker_radius_m), on a white sheet one module wider on every side.
  enum class MarkerStyle { kCoded, kAruco };
  MarkerStyle marker_style = MarkerStyle::kCoded;
  std::string marker_dictionary = "DICT_4X4_50";
  double marker_size_m = 0.0;
  // The flat disc's radius and the default printed side, in units of marker_radius_m.
  static constexpr double kFlatDiscRadius = 1.3;
  static constexpr double kDefaultPrintedSide = 1.3;
  double PrintedMarkerSide() const;  // kAruco: the marker's printed side [m]
  std::uint64_t seed = 1;

  bool Check(std::string* why) const;
};

struct TunnelFrame {
  Eigen::Vector3d t, r, u;  // see the header comment
  Eigen::Vector3d World(double a, double s, double h) const { return a * r + s * t + h * u; }
};

struct JointSetTruth {
  int id = 0;  // 1..K
  JointSetSpec spec;
  Eigen::Vector3d normal;  // upward unit normal
  double offset_m = 0.0;   // plane i: normal . x = offset_m + i * spacing_m
  double area_m2 = 0.0;    // measured on the mesh: faces with this set_id
  double area_share = 0.0; // area_m2 / face area (region 0)
};

struct TracePolyline {
  int set_id = 0;
  std::int64_t plane_index = 0;
  // "plane" (kPlanes), "groove" (kShort) or "pullout" (kShort: a boundary line of a joint facet
  // a pull-out exposes, see FaceScene::traces)
  std::string kind = "plane";
  std::vector<Eigen::Vector3d> points;
  // "pullout": per point, the angle between the normals of the two surfaces that meet there (how
  // sharp the crease is: 0 = none); -1 where the point is the mesh's crease, not the exact one.
  std::vector<double> crease_angles_deg;
  // "pullout": per point, the crease point `points` holds the nearest mesh point of (the exact
  // crease, or the mesh's crease point where the angle is -1); not written to traces.json.
  std::vector<Eigen::Vector3d> crease_points;
  double length_m = 0.0;
};

// One short trace (kShort): joint plane `plane` of set `set_index` (0-based), open over the
// stretch tau in [tau0_m, tau1_m] along the plane's line on the face. Its centre line is where
// the plane meets the fracture surface without grooves: nr a + nu h + nt F0(a, h) = c_m, with
// (nr, nu, nt) the set normal in the tunnel frame; tau = (-nu a + nr h) / |(nr, nu)|.
struct ShortTrace {
  int set_index = 0;
  std::int64_t plane = 0;
  double c_m = 0.0, tau0_m = 0.0, tau1_m = 0.0;
  std::vector<Eigen::Vector2d> centre_ah;  // the centre line sampled in (a, h)
};

// The short traces and a grid over (a, h) listing the traces near each cell.
struct ShortTraceField {
  std::vector<ShortTrace> traces;
  double cell_m = 0.25, a_min = 0.0, h_min = 0.0;
  int na = 0, nh = 0;
  std::vector<std::vector<int>> cells;
  const std::vector<int>* Near(double a, double h) const;  // null outside the grid
};

struct ControlPoint {
  int id = 0;
  Eigen::Vector3d center;  // world, on the face surface
  Eigen::Vector3d normal;  // the marker faces this way (toward the tunnel)
  double radius_m = 0.0;
  // kAruco: the printed marker's modules (1 = white), row-major from its top-left corner as a
  // viewer looking along t sees it (columns along r, rows down along -u), border included:
  // modules_per_side^2 values; empty for coded targets. module_m: one module's side on the face.
  std::vector<std::uint8_t> modules;
  int modules_per_side = 0;
  double module_m = 0.0;
};

struct Zone {
  double a_m = 0.0, h_m = 0.0;  // centre in tunnel coordinates
  double radius_m = 0.0;        // Gaussian sigma
  double amplitude_m = 0.0;     // > 0 protrusion toward the tunnel, < 0 undercut into the rock
};

// Labels of the surface kinds (see the header comment).
inline constexpr int kSetFaceOther = -1;
inline constexpr int kSetWall = -2;
inline constexpr int kSetFloor = -3;
inline constexpr int kRegionFace = 0;
inline constexpr int kRegionWall = 1;
inline constexpr int kRegionFloor = 2;

struct FaceScene {
  FaceSceneOptions options;
  TunnelFrame frame;
  std::vector<JointSetTruth> sets;
  std::vector<Zone> zones;
  std::vector<ControlPoint> control_points;
  // Vertices with normals and the `curvature` field; faces with `set_id` and `region` fields.
  tk::io::TriangleMesh mesh;
  std::vector<float> vertex_open;  // 1 where a trace next to this vertex is open (rendering)
  // kPlanes: open stretches of the joint planes where the block behind the surface changes.
  // kShort: the grooves' centre lines on the fracture, and where pull-outs expose joint planes
  // the boundary lines of those facets (the planes' intersections with the exposed surface: rims,
  // corners; a line two facets share once, for the lower set id; pieces under trace_min_m left
  // out).
  std::vector<TracePolyline> traces;
  ShortTraceField short_traces;    // kShort only
  double face_area_m2 = 0.0;       // region 0
  double trace_length_m = 0.0;
  // kShort: pull-out truth points placed on the exact intersection of the two surfaces, and those
  // left at the mesh's crease (where that solve fails).
  std::size_t pullout_truth_exact = 0, pullout_truth_fallback = 0;
  // How far the pull-out truth points moved onto the mesh (the nearest point of its face
  // triangles): the mesh cuts a sharp crease off by up to a few cells. Mean, 95th percentile, max.
  double pullout_onto_mesh_mean_m = 0.0, pullout_onto_mesh_p95_m = 0.0,
         pullout_onto_mesh_max_m = 0.0;
  double open_threshold = 0.0;     // persistence noise level above which a joint is open
  // The pulled-out blocks (hashes of their plane indices, sorted): the blocks the fracture
  // surface cuts that fell out, and those behind them along t, down to pullout_depth_m.
  std::vector<std::uint64_t> pulled_blocks;

  // Depth s of the first rock along t at tunnel coordinates (a, h) (behind an overhang the mesh
  // has more surface); label as in set_id.
  double Depth(double a, double h, int* label = nullptr) const;
  // Whether world point p lies in the rock (behind the exposed face surface; the tunnel in
  // front of the face counts as air, the walls are not considered).
  bool InRock(const Eigen::Vector3d& p) const;
  // Whether the joint of set index k (0-based), plane `plane_index`, is open at world point p.
  bool JointOpen(int k, std::int64_t plane_index, const Eigen::Vector3d& p) const;
  // The block (cell) behind a world point: a hash of its plane indices.
  std::uint64_t BlockHash(const Eigen::Vector3d& p) const;
  // Tunnel-contour test: whether (a, h) lies inside the design cross-section.
  bool InsideContour(double a, double h) const;
};

// Builds the whole scene. Deterministic in options.seed. Throws tk::UsageError when
// options.Check fails.
FaceScene BuildFaceScene(const FaceSceneOptions& options,
                         tk::core::Progress& progress = tk::core::NullProgress());

}  // namespace tk::synth
