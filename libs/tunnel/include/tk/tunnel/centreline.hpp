// The tunnel centreline ([tunnel-pointnet] §2.3.2) as a smooth 3D curve with chainage.
//
// Two orderings of the points along the tunnel, then the same steps:
//   distance  the paper's: the point farthest from the centroid is the start p0; points are
//             ordered by |p - p0|. Needs no principal direction, works on bends, but folds when
//             the tunnel turns back towards p0 (a U-turn, a spiral ramp).
//   graph     ours, for such tunnels: a kNN graph of coarse voxel centres; its longest shortest
//             path (two Dijkstra sweeps) runs end to end along the tunnel; a point's key is the
//             arc length of its nearest path node.
//   auto      distance, unless the Euclidean distance from p0 drops along the graph path by more
//             than the fold tolerance (the tunnel comes back): then graph.
// Then: equal-count bins of the ordered points, the geometric median of each bin (Weiszfeld),
// centres closer than min_centre_spacing_m to the previous one removed, and an open cubic
// smoothing B-spline through the centres (chord-length parameter; SmoothCentreline).
// `refine_iterations` times (ours) the points are re-keyed by their chainage on that spline and
// binned again, which removes the bias of the spherical distance shells near p0.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "tk/core/progress.hpp"
#include "tk/geometry/point_index.hpp"
#include "tk/tunnel/spline.hpp"

namespace tk::tunnel {

enum class CentrelineMethod { kAuto, kDistance, kGraph };
const char* CentrelineMethodName(CentrelineMethod m);
CentrelineMethod CentrelineMethodFromName(const std::string& name);  // throws tk::UsageError

struct CentrelineOptions {
  CentrelineMethod method = CentrelineMethod::kAuto;
  double bin_length_m = 1.0;          // bins = key range / this (equal point counts)
  double min_centre_spacing_m = 0.1;  // [tunnel-pointnet] §2.3.2
  double smoothing = 2.0;             // m^4: bending penalty per metre of tunnel (see SmoothCentreline)
  double control_spacing_m = 1.0;     // spline control points every so many metres
  int refine_iterations = 2;
  double graph_voxel_m = 0.5;
  int graph_k = 12;
  double fold_tolerance_m = 0.0;  // 0: the tunnel radius estimate (min 1 m)

  bool Check(std::string* why) const;
};

// A smooth curve with arc length s in [0, length()] (local coordinates, metres).
class Centreline {
 public:
  Centreline() = default;
  explicit Centreline(CubicBSpline spline);
  // A copy rebuilds the kd-tree over its own samples (a few thousand points); moves are cheap.
  Centreline(const Centreline& other);
  Centreline& operator=(const Centreline& other);
  Centreline(Centreline&&) noexcept = default;
  Centreline& operator=(Centreline&&) noexcept = default;
  // A centreline through given points (a truth or design alignment), lightly smoothed.
  static Centreline FromPolyline(const std::vector<Eigen::Vector3d>& points);

  double length() const { return s_.empty() ? 0.0 : s_.back(); }
  Eigen::Vector3d Point(double s) const;
  Eigen::Vector3d Tangent(double s) const;  // unit
  double Curvature(double s) const;         // 1/m
  // Chainage of the nearest point of the curve (clamped to [0, length]) and the distance to it.
  double Project(const Eigen::Vector3d& p, double* distance = nullptr) const;
  // Dense samples (every ~2 cm) for output.
  const std::vector<Eigen::Vector3d>& samples() const { return index_.owned_points(); }
  const std::vector<double>& sample_chainages() const { return s_; }

 private:
  double ParamAt(double s) const;
  CubicBSpline spline_;
  std::vector<double> s_, t_;  // chainage and spline parameter of each sample
  geometry::PointIndex index_{std::vector<Eigen::Vector3d>{}};  // owns the samples
};

struct CentrelineResult {
  Centreline centreline;
  CentrelineMethod method_used = CentrelineMethod::kDistance;
  bool fold_detected = false;
  double fold_drop_m = 0.0;  // largest drop of |p - p0| along the graph path
  std::vector<Eigen::Vector3d> centres;  // the bin medians of the last pass
  double radius_estimate_m = 0.0;        // median distance of the points to their bin centre
};

// Throws tk::Error when there are too few points, or the points do not extend along a line
// (not a tunnel: the extent along the centreline is less than twice the cross-section size).
CentrelineResult ExtractCentreline(const std::vector<Eigen::Vector3d>& points,
                                   const CentrelineOptions& options,
                                   core::Progress& progress = core::NullProgress());

// The smoothing spline of ExtractCentreline's last step through ordered centres (chord-length
// parameter, a control point every control_spacing_m). Its second-difference penalty is scaled so
// that `smoothing` is a physical constant (m^4), the same for any tunnel length and control
// spacing: the line runs inside a bend of radius R by about smoothing / R^3 (2 mm at R = 9 m for
// the default 2) and wiggles shorter than about smoothing^(1/4) metres (1.2 m) are damped.
Centreline SmoothCentreline(const std::vector<Eigen::Vector3d>& centres, const CentrelineOptions& options);

// Geometric median (Weiszfeld iterations from the centroid).
Eigen::Vector3d GeometricMedian(const std::vector<Eigen::Vector3d>& points,
                                const std::vector<int>& indices);

}  // namespace tk::tunnel
