// The analytic model behind a FaceScene: fracture surface, joint planes, blocks and the ray march
// that finds the exposed surface. Internal to tk_synth; face_scene.cpp builds the mesh from it and
// the renderer asks it for block identities.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "tk/synth/face_scene.hpp"

namespace tk::synth::detail {

inline constexpr int kMaxSets = 4;

// Mean curvature of a depth map s = D(a, h) from its derivatives, positive where it bulges toward
// the tunnel (-t).
inline double MeanCurvatureOfDepth(double da, double dh, double daa, double dhh, double dah) {
  const double g = 1.0 + da * da + dh * dh;
  return ((1.0 + dh * dh) * daa - 2.0 * da * dh * dah + (1.0 + da * da) * dhh) /
         (2.0 * g * std::sqrt(g));
}

enum class SurfaceKind : std::uint8_t { kFracture, kJoint, kBottom };

struct SurfaceSample {
  double s = 0.0;  // depth along t
  SurfaceKind kind = SurfaceKind::kFracture;
  int set = -1;               // 0-based joint set of a kJoint sample
  std::int64_t plane = 0;     // plane index of a kJoint sample
  std::array<std::int64_t, kMaxSets> cell{};  // block behind the surface point
};

class FaceModel {
 public:
  explicit FaceModel(const FaceScene& scene);

  // Fracture surface depth F(a, h) (zones + roughness, flattened under the markers).
  double Fracture(double a, double h) const;
  // Depth of the pull-out bottom B(a, h) = F0(a, h) + pull-out depth, F0 = FractureBase: a fresh
  // fracture as rough as F, without F's grooves (an open joint meets the bottom elsewhere, if at
  // all) and markers (never on a pull-out). Never in front of F.
  double Bottom(double a, double h) const;
  // Signed mean curvature of s = F(a, h) and of s = B(a, h) (1/m), positive where it bulges toward
  // the tunnel: central differences of the C2 surfaces at 1 mm.
  double FractureMeanCurvature(double a, double h) const;
  double BottomMeanCurvature(double a, double h) const;
  // The exposed surface at (a, h): march from F along t through pulled-out blocks. Blocks count
  // as pulled out when Removed and, once UsePulledBlocks was called, listed there; `visited`
  // (when given) receives the hashes of the pulled-out blocks the march passes.
  SurfaceSample Surface(double a, double h, std::vector<std::uint64_t>* visited = nullptr) const;
  // Restricts the pulled-out blocks to these (sorted CellHash values; the pointer must outlive
  // the model).
  void UsePulledBlocks(const std::vector<std::uint64_t>* sorted_hashes) { pulled_ = sorted_hashes; }
  bool Pulled(const std::array<std::int64_t, kMaxSets>& cell) const;
  // Clearance (m) of (a, h) from the marker discs' outer rims: < 0 on a disc (intact rock there);
  // a large value when there are no markers.
  double MarkerClearance(double a, double h) const;

  // ---- The solid as an implicit function (docs/synth.md "face", "Face mesh").
  // Phi(p) = max(F - s, max over pulled blocks C of min(g_C(p), B - s, marker clearance)),
  // g_C the least distance from p to the planes bounding C (> 0 inside). Phi > 0 in the air,
  // <= 0 in the rock; each term is linear in p on its plane (exactly so for the joint planes).
  // Term identifiers: kTermFront, kTermBottom, kTermMarker or a joint plane (PlaneTerm).
  struct PhiValue {
    double value = 0.0;
    std::int64_t term = 0;
  };
  // A plane term is the signed distance to plane `plane` of set k, positive on the side `above`
  // (increasing plane coordinate) or below it.
  static constexpr std::int64_t kTermFront = -1, kTermBottom = -2, kTermMarker = -3;
  static std::int64_t PlaneTerm(int k, std::int64_t plane, bool above) {
    return ((plane + (std::int64_t{1} << 40)) << 4) | (above ? 8 : 0) | k;
  }
  static bool IsPlaneTerm(std::int64_t term) { return term >= 0; }
  static int TermSet(std::int64_t term) { return static_cast<int>(term & 7); }
  static bool TermAbove(std::int64_t term) { return (term & 8) != 0; }
  static std::int64_t TermPlane(std::int64_t term) { return (term >> 4) - (std::int64_t{1} << 40); }
  // `fracture` = F(a, h), `bottom` = B(a, h) and `clearance` = MarkerClearance(a, h) of p's
  // column (a, s, h); `band_m`: blocks farther than this from p do not enter the max (their terms
  // are < -band_m).
  PhiValue Phi(const Eigen::Vector3d& p, double s, double fracture, double bottom,
               double clearance, double band_m) const;
  // The value of one term at p (tunnel coordinates a, s, h; p = World(a, s, h)).
  double TermValue(std::int64_t term, const Eigen::Vector3d& p, double a, double s,
                   double h) const;
  // The point nearest `p` where both terms vanish (the crease between two surfaces of the solid:
  // a joint plane and the fracture, the pull-out bottom, a marker's clearance cylinder or another
  // joint plane), by Gauss-Newton steps of least norm; false when it does not converge to 1e-7 m
  // within 20 steps (without markers the marker term is constant and never converges).
  bool NearestOnCrease(std::int64_t term1, std::int64_t term2, const Eigen::Vector3d& p,
                       Eigen::Vector3d* on_crease) const;
  // The point of the crease of joint plane term `plane_term` with term `partner` nearest `p`, if it
  // lies at most `max_move` away and the solid's surface really runs there (Phi = 0).
  bool CreasePointWith(std::int64_t plane_term, std::int64_t partner, const Eigen::Vector3d& p,
                       double max_move, Eigen::Vector3d* on_crease) const;
  // How far the surface bends at crease point p [deg]: the angle between the two surfaces' normals
  // (0 = no crease, 90 = a right-angled step, toward 180 = a knife edge). Each term's gradient is
  // turned toward `side1` / `side2`, rough normals of either surface toward the air (e.g. the
  // mesh's): a term's own sign does not say which side is air outside the block it bounds.
  double CreaseAngleDeg(std::int64_t term1, std::int64_t term2, const Eigen::Vector3d& p,
                        const Eigen::Vector3d& side1, const Eigen::Vector3d& side2) const;
  // The nearest such point over the partners a facet of `plane_term` can meet: the fracture, the
  // pull-out bottom, the clearance cylinder of the nearest marker (pull-outs stop short of the
  // targets) and the nearest two planes of every other set; false when there is none.
  bool NearestCreasePoint(std::int64_t plane_term, const Eigen::Vector3d& p, double max_move,
                          Eigen::Vector3d* on_crease, std::int64_t* partner) const;
  std::array<std::int64_t, kMaxSets> Cell(const Eigen::Vector3d& p) const;
  bool Removed(const std::array<std::int64_t, kMaxSets>& cell) const;
  std::uint64_t CellHash(const std::array<std::int64_t, kMaxSets>& cell) const;
  // Signed plane function n_k . p - offset_k in units of the spacing (plane i at value i).
  double PlaneCoordinate(int k, const Eigen::Vector3d& p) const;
  int num_sets() const { return num_sets_; }

  // The fracture surface before grooves and markers: zones + roughness.
  double FractureBase(double a, double h) const;
  // Groove depth (>= 0, into the rock) of the short traces at (a, h), given F0 = FractureBase.
  double GrooveDepth(double a, double h, double base) const;
  // Across-trace distance (m) of (a, h) from trace `trace`'s centre line and its along-trace
  // coordinate tau, given F0.
  void TraceCoordinates(const ShortTrace& trace, double a, double h, double base, double* across,
                        double* tau) const;
  // Set geometry in the tunnel frame: the normal's r and u components over their 2D norm m.
  double SetNr(int k) const { return nr_[k]; }
  double SetNu(int k) const { return nu_[k]; }
  double SetInPlane(int k) const { return m_[k]; }
  double SetRate(int k) const { return rate_[k]; }

 private:
  // F from its base F0 = FractureBase(a, h): the grooves carved into it, then the marker discs.
  double FractureOnBase(double a, double h, double base) const;
  double Marked(double a, double h, double unmarked) const;
  double TermAt(std::int64_t term, const Eigen::Vector3d& x) const;  // TermValue at world x
  Eigen::Vector3d TermGradient(std::int64_t term, const Eigen::Vector3d& x) const;

  const FaceScene& scene_;
  int num_sets_ = 0;
  std::array<Eigen::Vector3d, kMaxSets> normal_;
  std::array<double, kMaxSets> offset_{}, spacing_{}, rate_{};  // rate = n . t
  std::array<double, kMaxSets> nr_{}, nu_{}, m_{};               // n . r, n . u, |(nr, nu)|
  std::vector<double> octave_wavelength_, octave_amplitude_;
  struct MarkerDisc {
    double a, h, inner, outer, depth;
  };
  std::vector<MarkerDisc> markers_;
  const std::vector<std::uint64_t>* pulled_ = nullptr;
};

}  // namespace tk::synth::detail
