// The analytic model behind a FaceScene: fracture surface, joint planes, blocks and the ray march
// that finds the exposed surface. Internal to tk_synth; face_scene.cpp builds the mesh from it and
// the renderer asks it for block identities.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

#include "tk/synth/face_scene.hpp"

namespace tk::synth::detail {

inline constexpr int kMaxSets = 4;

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
  // The exposed surface at (a, h): march from F along t through pulled-out blocks.
  SurfaceSample Surface(double a, double h) const;
  std::array<std::int64_t, kMaxSets> Cell(const Eigen::Vector3d& p) const;
  bool Removed(const std::array<std::int64_t, kMaxSets>& cell) const;
  std::uint64_t CellHash(const std::array<std::int64_t, kMaxSets>& cell) const;
  // Signed plane function n_k . p - offset_k in units of the spacing (plane i at value i).
  double PlaneCoordinate(int k, const Eigen::Vector3d& p) const;
  int num_sets() const { return num_sets_; }

 private:
  double FractureUnmarked(double a, double h) const;

  const FaceScene& scene_;
  int num_sets_ = 0;
  std::array<Eigen::Vector3d, kMaxSets> normal_;
  std::array<double, kMaxSets> offset_{}, spacing_{}, rate_{};  // rate = n . t
  std::vector<double> octave_wavelength_, octave_amplitude_;
  struct MarkerDisc {
    double a, h, inner, outer, depth;
  };
  std::vector<MarkerDisc> markers_;
};

}  // namespace tk::synth::detail
