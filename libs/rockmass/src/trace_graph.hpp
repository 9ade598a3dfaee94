// The mesh as a graph for `traces`: vertices are nodes, mesh edges are graph edges (compressed
// adjacency, one entry per directed edge).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "tk/io/point_cloud.hpp"

namespace tk::rockmass {

struct TraceGraph {
  std::vector<int> start;     // per vertex, into `to` / `edge`
  std::vector<int> to, edge;  // neighbour and undirected edge id
  std::vector<Eigen::Vector2i> edges;
  std::vector<double> length;  // per undirected edge
  std::vector<char> border;    // per vertex: on an edge that only one face has
};

TraceGraph BuildTraceGraph(const io::TriangleMesh& mesh);

// The connected sets of the vertices with in[v] set (mesh edges join them).
std::vector<std::vector<int>> ConnectedSets(const TraceGraph& g, const std::vector<char>& in);

}  // namespace tk::rockmass
