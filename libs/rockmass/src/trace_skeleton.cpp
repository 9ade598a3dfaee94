#include "trace_skeleton.hpp"

#include <algorithm>
#include <queue>
#include <tuple>

namespace tk::rockmass {
namespace {

// Number of groups of the neighbours u of v with (in[u] != 0) == want, two neighbours joined when
// a mesh edge links them (the ring of an interior vertex is a cycle, so these are its runs).
int RingGroups(const TraceGraph& g, int v, const std::vector<char>& in, bool want) {
  std::vector<int> nb, label;
  for (int i = g.start[v]; i < g.start[v + 1]; ++i) {
    if ((in[g.to[i]] != 0) == want) nb.push_back(g.to[i]);
  }
  label.resize(nb.size());
  for (std::size_t i = 0; i < nb.size(); ++i) label[i] = static_cast<int>(i);
  auto find = [&](int x) {
    while (label[x] != x) x = label[x] = label[label[x]];
    return x;
  };
  for (std::size_t i = 0; i < nb.size(); ++i) {
    for (int k = g.start[nb[i]]; k < g.start[nb[i] + 1]; ++k) {
      for (std::size_t j = i + 1; j < nb.size(); ++j) {
        if (g.to[k] == nb[j]) label[find(static_cast<int>(j))] = find(static_cast<int>(i));
      }
    }
  }
  int groups = 0;
  for (std::size_t i = 0; i < nb.size(); ++i)
    groups += find(static_cast<int>(i)) == static_cast<int>(i);
  return groups;
}

void FillSmallHoles(const TraceGraph& g, const std::vector<Eigen::Vector3d>& pos, double min_hole_m,
                    std::vector<char>* high) {
  std::vector<char>& in = *high;
  std::vector<char> outside(in.size());
  for (std::size_t v = 0; v < in.size(); ++v) outside[v] = !in[v];
  for (const std::vector<int>& members : ConnectedSets(g, outside)) {
    Eigen::Vector3d lo = pos[members.front()], hi = lo;
    bool open = false;  // reaches the mesh border: outside, not a hole
    for (int x : members) {
      open = open || g.border[x];
      lo = lo.cwiseMin(pos[x]);
      hi = hi.cwiseMax(pos[x]);
    }
    if (!open && (hi - lo).norm() < min_hole_m) {
      for (int x : members) in[x] = 1;
    }
  }
}

void Thin(const TraceGraph& g, const std::vector<double>& response, std::vector<char>* high) {
  std::vector<char>& in = *high;
  const int nv = static_cast<int>(in.size());
  // Depth in edges from the set's outside: among equal responses the outer layers go first.
  std::vector<int> depth(nv, -1), queue;
  for (int v = 0; v < nv; ++v) {
    if (!in[v]) {
      depth[v] = 0;
      queue.push_back(v);
    }
  }
  for (std::size_t q = 0; q < queue.size(); ++q) {
    for (int i = g.start[queue[q]]; i < g.start[queue[q] + 1]; ++i) {
      if (depth[g.to[i]] < 0) {
        depth[g.to[i]] = depth[queue[q]] + 1;
        queue.push_back(g.to[i]);
      }
    }
  }
  using Item = std::tuple<double, int, int>;  // response, depth, vertex
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> heap;
  for (int v = 0; v < nv; ++v) {
    if (in[v] && depth[v] == 1) heap.emplace(response[v], depth[v], v);
  }
  while (!heap.empty()) {
    const int v = std::get<2>(heap.top());
    heap.pop();
    if (!in[v]) continue;
    int neighbours = 0;
    for (int i = g.start[v]; i < g.start[v + 1]; ++i) neighbours += in[g.to[i]] != 0;
    if (neighbours <= 1) continue;                  // a line's end
    if (RingGroups(g, v, in, true) != 1) continue;  // would split the set
    const int outside = RingGroups(g, v, in, false);
    if (outside == 0 ? !g.border[v] : outside != 1) continue;  // interior, or a bridge
    in[v] = 0;
    for (int i = g.start[v]; i < g.start[v + 1]; ++i) {
      const int u = g.to[i];
      if (in[u]) heap.emplace(response[u], depth[u], u);  // re-examined: its ring changed
    }
  }
}

void PruneSpurs(const TraceGraph& g, const std::vector<Eigen::Vector3d>& pos, double min_spur_m,
                std::vector<char>* skeleton) {
  std::vector<char>& in = *skeleton;
  const int nv = static_cast<int>(in.size());
  for (int round = 0; round < 5; ++round) {
    std::vector<int> degree(nv, 0);
    for (int v = 0; v < nv; ++v) {
      if (!in[v]) continue;
      for (int i = g.start[v]; i < g.start[v + 1]; ++i) degree[v] += in[g.to[i]] != 0;
    }
    struct Spur {
      double length;
      int junction;
      std::vector<int> vertices;
    };
    std::vector<Spur> spurs;
    for (int v = 0; v < nv; ++v) {
      if (!in[v] || degree[v] != 1) continue;
      Spur s{0.0, -1, {v}};
      int prev = -1, cur = v;
      while (true) {
        int next = -1;
        for (int i = g.start[cur]; i < g.start[cur + 1]; ++i) {
          if (in[g.to[i]] && g.to[i] != prev) next = g.to[i];
        }
        if (next < 0) break;
        s.length += (pos[next] - pos[cur]).norm();
        if (degree[next] != 2) {
          if (degree[next] >= 3) s.junction = next;
          break;
        }
        s.vertices.push_back(next);
        prev = cur;
        cur = next;
        if (s.length >= min_spur_m) break;
      }
      if (s.junction >= 0 && s.length < min_spur_m) spurs.push_back(std::move(s));
    }
    std::sort(spurs.begin(), spurs.end(),
              [](const Spur& a, const Spur& b) { return a.length < b.length; });
    bool pruned = false;
    for (const Spur& s : spurs) {
      if (degree[s.junction] < 3) continue;  // no longer a junction: the spur is a line's part
      for (int x : s.vertices) in[x] = 0;
      --degree[s.junction];
      pruned = true;
    }
    if (!pruned) break;
  }
}

}  // namespace

std::vector<char> ThinToSkeleton(const TraceGraph& g, const std::vector<Eigen::Vector3d>& pos,
                                 std::vector<char> high, const std::vector<double>& response,
                                 double min_hole_m, double min_spur_m) {
  FillSmallHoles(g, pos, min_hole_m, &high);
  Thin(g, response, &high);
  PruneSpurs(g, pos, min_spur_m, &high);
  return high;
}

}  // namespace tk::rockmass
