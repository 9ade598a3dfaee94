// The points of a section slab in section coordinates, as if they lay on the section plane.
//
// A slab of thickness t holds the wall over t along the tunnel. Where the wall changes along the
// axis within the slab, its profile is the mean over that stretch, not the wall at the station:
// at the lookout step that starts each drill-and-blast round (the wall comes back to the design
// line over a few decimetres) a 0.3 m slab centred on the step sees the end of the last round
// 1 cm outside the new one. kHinge fits, per angular sector about the slab's centre, the wall's
// radius r against the signed distance s of each point from the plane, with a common slope and a
// kink at the plane (r = a + b s + k |s|: slope b - k behind it, b + k ahead), pools the kink over
// the sectors within 30 deg (a lookout spans the whole wall; one sector's points leave it close
// to its noise), keeps each only where it stands 4 standard errors out, and moves each point
// radially by the fitted change back to s = 0. That is exact for a wall linear on either side of
// the station (a kink there, as where a round starts on the station), the linear correction
// where there is no kink, and no change on a wall that does not vary along the axis.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "tk/tunnel/section.hpp"

namespace tk::tunnel {

const char* AlongAxisName(AlongAxis a);
AlongAxis AlongAxisFromName(const std::string& name);  // throws tk::UsageError
const char* AlongWeightName(AlongWeight w);
AlongWeight AlongWeightFromName(const std::string& name);  // throws tk::UsageError

// `points` in the frame's local coordinates (the same as frame.origin), all within the slab.
// Returns their section coordinates (h, v), sorted (for a deterministic fit), with each one's
// signed distance from the plane.
ProjectedSlab ProjectSlab(const SectionFrame& frame, const std::vector<Eigen::Vector3d>& points,
                          AlongAxis mode);

}  // namespace tk::tunnel
