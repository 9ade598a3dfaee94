// Standard errors of the over- and under-break areas from the range noise. Private to tk_tunnel.
//
// A break area is the integral of the curve's radial deviation from the design over the runs of
// rays where it lies outside (or inside). The fitted curve is a weighted least-squares mean of
// the slab points, so the mean offset of a run of length L errs by sigma sqrt(sum w^2) / sum w
// over the points on it, and its area by L times that; the runs' errors are independent. Runs
// shorter than the spline's two knot spacings take the points of that window, which the spline
// averages over there. Rays on unseen arcs carry no measurement and are left out: the errors are
// those of the seen parts of the areas.
#pragma once

#include <vector>

#include "tk/tunnel/section.hpp"

namespace tk::tunnel::detail {

// One ray of the break comparison, in ray order.
struct BreakRay {
  bool hit = false;    // meets both the design and the measured curve
  bool seen = true;    // not on an unseen arc of the measured curve
  bool over = false;   // the measured curve lies outside the design
  double length_m = 0.0;  // length of the measured curve the ray stands for
  int sample = -1;     // the measured curve's sample nearest the hit
};

struct BreakErrors {
  double over_m2 = 0.0, under_m2 = 0.0;
};

BreakErrors BreakStandardErrors(const Profile& profile, const std::vector<BreakRay>& rays);

// The curve sample nearest `q`, searched within `window` samples of `hint` (all when hint < 0).
int NearestSample(const std::vector<Eigen::Vector2d>& curve, bool closed, const Eigen::Vector2d& q, int hint,
                  int window);

}  // namespace tk::tunnel::detail
