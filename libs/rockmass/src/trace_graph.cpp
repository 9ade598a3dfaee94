#include "trace_graph.hpp"

#include <algorithm>
#include <utility>

namespace tk::rockmass {

TraceGraph BuildTraceGraph(const io::TriangleMesh& mesh) {
  const int nv = static_cast<int>(mesh.vertices.size());
  std::vector<std::pair<int, int>> pairs;
  pairs.reserve(mesh.faces.size() * 3);
  for (const Eigen::Vector3i& f : mesh.faces) {
    for (int c = 0; c < 3; ++c) {
      const int a = f[c], b = f[(c + 1) % 3];
      if (a == b) continue;
      pairs.emplace_back(std::min(a, b), std::max(a, b));
    }
  }
  std::sort(pairs.begin(), pairs.end());
  TraceGraph g;
  g.border.assign(nv, 0);
  for (std::size_t i = 0; i < pairs.size();) {
    std::size_t j = i;
    while (j < pairs.size() && pairs[j] == pairs[i]) ++j;
    if (j - i == 1) g.border[pairs[i].first] = g.border[pairs[i].second] = 1;
    i = j;
  }
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  g.edges.reserve(pairs.size());
  std::vector<int> degree(nv, 0);
  for (const auto& [a, b] : pairs) {
    g.edges.emplace_back(a, b);
    g.length.push_back((mesh.vertices.positions[a] - mesh.vertices.positions[b]).norm());
    ++degree[a];
    ++degree[b];
  }
  g.start.assign(nv + 1, 0);
  for (int v = 0; v < nv; ++v) g.start[v + 1] = g.start[v] + degree[v];
  g.to.resize(g.start[nv]);
  g.edge.resize(g.start[nv]);
  std::vector<int> fill(g.start.begin(), g.start.end() - 1);
  for (int e = 0; e < static_cast<int>(g.edges.size()); ++e) {
    const int a = g.edges[e][0], b = g.edges[e][1];
    g.to[fill[a]] = b;
    g.edge[fill[a]++] = e;
    g.to[fill[b]] = a;
    g.edge[fill[b]++] = e;
  }
  return g;
}

std::vector<std::vector<int>> ConnectedSets(const TraceGraph& g, const std::vector<char>& in) {
  const int nv = static_cast<int>(in.size());
  std::vector<char> seen(nv, 0);
  std::vector<std::vector<int>> sets;
  for (int v = 0; v < nv; ++v) {
    if (!in[v] || seen[v]) continue;
    std::vector<int> members{v};
    seen[v] = 1;
    for (std::size_t q = 0; q < members.size(); ++q) {
      const int x = members[q];
      for (int i = g.start[x]; i < g.start[x + 1]; ++i) {
        const int u = g.to[i];
        if (in[u] && !seen[u]) {
          seen[u] = 1;
          members.push_back(u);
        }
      }
    }
    sets.push_back(std::move(members));
  }
  return sets;
}

}  // namespace tk::rockmass
