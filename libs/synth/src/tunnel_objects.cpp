// The interfering objects of the synthetic tunnel (TunnelScene::BuildObjects). Sizes are those of
// a narrow-gauge mine drift: 0.6 m track on timber/concrete sleepers, a flexible ventilation duct
// hung from the roof, cable bundles on brackets, a water or air pipe, mine cars, U-steel arches.
#include <cmath>
#include <string>

#include "tk/synth/tunnel_scene.hpp"

namespace tk::synth {
namespace {

// Track: sleepers 0.12 m high, bedded half into the floor muck, 0.16 m wide along the tunnel,
// reaching 0.3 m past each rail; light rails (15-22 kg/m) 0.06 m wide and 0.1 m high on top.
constexpr double kSleeperBottom_m = -0.06;
constexpr double kSleeperHeight_m = 0.06;  // top of the sleepers above the design floor
constexpr double kSleeperWidth_m = 0.16;
constexpr double kSleeperOverhang_m = 0.3;
constexpr double kRailWidth_m = 0.06;
constexpr double kRailHeight_m = 0.1;
// Clearances from the design line: the duct hangs on 0.12 m hangers, cables sit on 0.08 m
// brackets, pipes on 0.12 m brackets (the rough wall comes a few centimetres inside the design
// line in places).
constexpr double kDuctHanger_m = 0.12;
constexpr double kCableBracket_m = 0.08;
constexpr double kCableStep_m = 0.07;
constexpr double kPipeBracket_m = 0.12;
constexpr double kPipeStep_m = 0.25;
// Mine car: 1.0 m wide, 1.0 m high body on 0.35 m of running gear, 2.2 m long.
constexpr double kCartHalfWidth_m = 0.5;
constexpr double kCartBottom_m = 0.35;
constexpr double kCartTop_m = 1.35;
constexpr double kCartLength_m = 2.2;
// Steel arch: 0.12 m deep flange, 0.15 m wide along the tunnel, 0.1 m inside the design line.
constexpr double kArchGap_m = 0.1;
constexpr double kArchDepth_m = 0.12;
constexpr double kArchWidth_m = 0.15;

// An object that runs the whole length of the tunnel with one cross-section shape.
TunnelObject RunningObject(TunnelClass cls, std::string name, SectionShape shape) {
  TunnelObject object;
  object.cls = cls;
  object.name = std::move(name);
  object.s0 = -1e9;
  object.s1 = 1e9;
  object.shapes.push_back(std::move(shape));
  return object;
}

}  // namespace

void TunnelScene::BuildObjects() {
  const double length = centreline_.length();
  const double track = options_.track_offset_m;
  const double half_gauge = 0.5 * options_.track_gauge_m;

  if (options_.rails) {
    for (int k = 0;; ++k) {
      const double centre = options_.sleeper_spacing_m * (k + 0.5);
      if (centre + 0.5 * kSleeperWidth_m > length) break;
      TunnelObject sleeper;
      sleeper.cls = TunnelClass::kSleeper;
      sleeper.name = "sleeper-" + std::to_string(k);
      sleeper.s0 = centre - 0.5 * kSleeperWidth_m;
      sleeper.s1 = centre + 0.5 * kSleeperWidth_m;
      sleeper.caps = true;
      const double reach = half_gauge + kSleeperOverhang_m;
      sleeper.shapes.push_back(SectionShape::Box(track - reach, kSleeperBottom_m, track + reach,
                                                 kSleeperHeight_m));
      objects_.push_back(std::move(sleeper));
    }
    for (const int side : {-1, 1}) {
      const double h = track + side * half_gauge;
      objects_.push_back(RunningObject(
          TunnelClass::kRail, side < 0 ? "rail-left" : "rail-right",
          SectionShape::Box(h - 0.5 * kRailWidth_m, kSleeperHeight_m, h + 0.5 * kRailWidth_m,
                            kSleeperHeight_m + kRailHeight_m)));
    }
  }

  if (options_.duct_position != "none") {
    const double r = options_.duct_radius_m;
    Eigen::Vector2d centre;
    if (options_.duct_position == "roof") {
      const double h = options_.duct_offset_m;
      centre = {h, profile_.RoofHeightAt(h) - kDuctHanger_m - r};
    } else {
      const int side = options_.duct_position == "right" ? 1 : -1;
      const double v = options_.duct_offset_m;
      centre = {profile_.WallOffsetAt(v, side) - side * (kDuctHanger_m + r), v};
    }
    objects_.push_back(RunningObject(TunnelClass::kDuct, "duct", SectionShape::Circle(centre, r)));
  }

  for (int i = 0; i < options_.cable_count; ++i) {
    const double r = i % 2 == 0 ? 0.02 : 0.015;
    const double v = options_.cable_height_m + i * kCableStep_m;
    objects_.push_back(RunningObject(
        TunnelClass::kCable, "cable-" + std::to_string(i),
        SectionShape::Circle({profile_.WallOffsetAt(v, -1) + kCableBracket_m + r, v}, r)));
  }

  for (int i = 0; i < options_.pipe_count; ++i) {
    const double r = i % 2 == 0 ? 0.05 : 0.075;
    const double v = options_.pipe_height_m + i * kPipeStep_m;
    objects_.push_back(RunningObject(
        TunnelClass::kPipe, "pipe-" + std::to_string(i),
        SectionShape::Circle({profile_.WallOffsetAt(v, 1) - kPipeBracket_m - r, v}, r)));
  }

  for (int i = 0; i < options_.cart_count; ++i) {
    TunnelObject cart;
    cart.cls = TunnelClass::kCart;
    cart.name = "cart-" + std::to_string(i);
    const double centre = length * (i + 1) / (options_.cart_count + 1);
    cart.s0 = centre - 0.5 * kCartLength_m;
    cart.s1 = centre + 0.5 * kCartLength_m;
    cart.caps = true;
    const double lift = options_.rails ? 0.0 : -0.25;
    cart.shapes.push_back(SectionShape::Box(track - kCartHalfWidth_m, kCartBottom_m + lift,
                                            track + kCartHalfWidth_m, kCartTop_m + lift));
    objects_.push_back(std::move(cart));
  }

  if (options_.arch_spacing_m > 0.0) {
    // The band between the design line offset inwards by kArchGap and by kArchGap + kArchDepth,
    // over the walls and the roof: a rectangle per straight piece, an annular sector per arc.
    std::vector<SectionShape> band;
    for (const auto& piece : profile_.pieces()) {
      if (piece.floor) continue;
      if (piece.kind == ProfilePiece::Kind::kLine) {
        const Eigen::Vector2d t = (piece.b - piece.a) / piece.length;
        const Eigen::Vector2d inward(-t.y(), t.x());
        const Eigen::Vector2d a = piece.a + kArchGap_m * inward;
        const Eigen::Vector2d b = piece.b + kArchGap_m * inward;
        const Eigen::Vector2d d = kArchDepth_m * inward;
        band.push_back(SectionShape::Polygon({a, b, b + d, a + d}));
      } else {
        band.push_back(SectionShape::AnnularSector(piece.centre,
                                                   piece.radius - kArchGap_m - kArchDepth_m,
                                                   piece.radius - kArchGap_m, piece.angle0,
                                                   piece.angle1));
      }
    }
    for (int k = 0;; ++k) {
      const double centre = options_.arch_spacing_m * (k + 0.5);
      if (centre + 0.5 * kArchWidth_m > length) break;
      TunnelObject arch;
      arch.cls = TunnelClass::kArch;
      arch.name = "arch-" + std::to_string(k);
      arch.s0 = centre - 0.5 * kArchWidth_m;
      arch.s1 = centre + 0.5 * kArchWidth_m;
      arch.caps = true;
      arch.shapes = band;
      objects_.push_back(std::move(arch));
    }
  }
}

}  // namespace tk::synth
