// The skeleton of the high-response set of `traces`: thinned to one vertex wide, crest first.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "trace_graph.hpp"

namespace tk::rockmass {

// Thins `high` (per vertex) to a skeleton one vertex wide, the way a binary image is thinned but
// on the mesh graph. Vertices on the set's boundary are removed lowest response first, so the
// skeleton keeps to the crest of the response, never one whose removal would split the high
// vertices of its ring, open a hole, or shorten a line (a vertex with one high neighbour): loops
// of a crease network stay loops. Holes smaller than `min_hole_m` across are filled first (they
// are noise, not the facets a loop goes round). Spurs (an end to a junction) shorter than
// `min_spur_m` are pruned, shortest first.
std::vector<char> ThinToSkeleton(const TraceGraph& g, const std::vector<Eigen::Vector3d>& pos,
                                 std::vector<char> high, const std::vector<double>& response,
                                 double min_hole_m, double min_spur_m);

}  // namespace tk::rockmass
