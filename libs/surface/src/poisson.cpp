// Screened Poisson reconstruction on an adaptive octree (see poisson.hpp for what it computes).
//
// Layout. A node at depth d is a cell (i, j, k) of the 2^d grid; its function is the tensor
// product of quadratic B-splines centred on the cell (support 3 cells). Node keys pack the three
// indices (offset by 2) into 21 bits each, so sorting keys sorts lexicographically (x, y, z):
// the nodes of one (x, y) "row" are contiguous with increasing z, which is how the 5x5x5
// operator stencil is swept without per-node neighbour tables.
//
// Node sets. N_D = sample cells dilated by 1 (every function that a sample touches), with the
// cells of the two points kNormalReach finest cells along each sample's normal counted as sample
// cells at every depth; N_{D-1} = dilated by 2, coarser depths by 3. These radii are what the
// coarse-to-fine coupling needs: a node of N_d overlaps only parents within that ring, so the
// solution of the coarser depths, kept as coefficients T_{d-1} on N_{d-1}, is exact on every
// function of N_d (the prolongation of quadratic B-splines is exact:
// B(x) = (B(2x+1.5) + 3B(2x+.5) + 3B(2x-.5) + B(2x-1.5)) / 4).
//
// Per depth d, coarse to fine: rhs b_d = <grad B_d, V> - A_{d,d-1} T_{d-1}, CG on A_dd x_d = rhs,
// T_d = P T_{d-1} + x_d. The divergence <grad B_d, V> of the normals splatted at finer depths
// reaches B_d by restriction (transpose of P) on temporary rings, of coarser depths through the
// prolongated field U_d = P (U_{d-1} + V_{d-1}).
#include "tk/surface/poisson.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>

#include "tk/core/error.hpp"
#include "tk/core/parallel.hpp"

namespace tk::surface {

const char* BoundaryTypeName(BoundaryType type) {
  switch (type) {
    case BoundaryType::kNeumann: return "neumann";
    case BoundaryType::kDirichlet: return "dirichlet";
    case BoundaryType::kFree: return "free";
  }
  return "?";
}

BoundaryType BoundaryTypeFromName(const std::string& name) {
  if (name == "neumann") return BoundaryType::kNeumann;
  if (name == "dirichlet") return BoundaryType::kDirichlet;
  if (name == "free") return BoundaryType::kFree;
  throw UsageError("--boundary must be neumann, dirichlet or free, not '" + name + "'");
}

bool PoissonOptions::Check(std::string* why) const {
  auto fail = [&](const std::string& w) {
    if (why) *why = w;
    return false;
  };
  if (depth < 2 || depth > 12) return fail("--depth must be in 2..12");
  if (!(samples_per_node > 0) || !std::isfinite(samples_per_node))
    return fail("--samples-per-node must be > 0");
  if (!(point_weight >= 0) || !std::isfinite(point_weight)) return fail("--point-weight must be >= 0");
  if (!(scale >= 1.0) || !std::isfinite(scale)) return fail("scale must be >= 1");
  if (max_iterations < 1) return fail("max_iterations must be >= 1");
  if (!(tolerance > 0)) return fail("tolerance must be > 0");
  return true;
}

namespace {

using Key = std::uint64_t;
constexpr int kOff = 2;
constexpr Key kNoKey = ~Key{0};

inline Key PackKey(int x, int y, int z) {
  return (static_cast<Key>(x + kOff) << 42) | (static_cast<Key>(y + kOff) << 21) |
         static_cast<Key>(z + kOff);
}
inline void UnpackKey(Key k, int* x, int* y, int* z) {
  *x = static_cast<int>((k >> 42) & 0x1FFFFF) - kOff;
  *y = static_cast<int>((k >> 21) & 0x1FFFFF) - kOff;
  *z = static_cast<int>(k & 0x1FFFFF) - kOff;
}
inline int FloorHalf(int i) { return i >= 0 ? i / 2 : -((1 - i) / 2); }

inline std::uint64_t Mix(std::uint64_t x) {
  x ^= x >> 33;
  x *= 0xff51afd7ed558ccdULL;
  x ^= x >> 33;
  x *= 0xc4ceb9fe1a85ec53ULL;
  x ^= x >> 33;
  return x;
}

// Open-addressing map from key to a 32-bit value; Find is thread-safe once built.
class KeyMap {
 public:
  void Reserve(std::size_t n) {
    std::size_t cap = 16;
    while (3 * cap < 4 * n + 4) cap <<= 1;
    keys_.assign(cap, kNoKey);
    vals_.assign(cap, -1);
    mask_ = cap - 1;
    size_ = 0;
  }
  void BuildFromSorted(const std::vector<Key>& keys) {
    Reserve(keys.size());
    for (std::size_t i = 0; i < keys.size(); ++i) Insert(keys[i], static_cast<std::int32_t>(i));
  }
  // Inserts when absent; returns the stored value.
  std::int32_t Insert(Key k, std::int32_t v) {
    if (4 * (size_ + 1) > 3 * keys_.size()) Grow();
    std::size_t h = Mix(k) & mask_;
    while (keys_[h] != kNoKey) {
      if (keys_[h] == k) return vals_[h];
      h = (h + 1) & mask_;
    }
    keys_[h] = k;
    vals_[h] = v;
    ++size_;
    return v;
  }
  std::int32_t Find(Key k) const {
    if (keys_.empty()) return -1;
    std::size_t h = Mix(k) & mask_;
    while (keys_[h] != kNoKey) {
      if (keys_[h] == k) return vals_[h];
      h = (h + 1) & mask_;
    }
    return -1;
  }
  std::size_t size() const { return size_; }
  std::size_t bytes() const { return keys_.size() * 12; }

 private:
  void Grow() {
    std::vector<Key> ok;
    std::vector<std::int32_t> ov;
    ok.swap(keys_);
    ov.swap(vals_);
    Reserve(std::max<std::size_t>(16, ok.size()));
    for (std::size_t i = 0; i < ok.size(); ++i)
      if (ok[i] != kNoKey) Insert(ok[i], ov[i]);
  }
  std::vector<Key> keys_;
  std::vector<std::int32_t> vals_;
  std::size_t mask_ = 0, size_ = 0;
};

// Quadratic B-spline of unit knot spacing centred at 0 and its derivative.
inline double Beta(double t) {
  const double a = std::abs(t);
  if (a < 0.5) return 0.75 - t * t;
  if (a < 1.5) return 0.5 * (1.5 - a) * (1.5 - a);
  return 0.0;
}
inline double BetaPrime(double t) {
  const double a = std::abs(t);
  if (a < 0.5) return -2 * t;
  if (a < 1.5) return t > 0 ? -(1.5 - a) : (1.5 - a);
  return 0.0;
}

// The 1D basis of one depth: index range, reflection sign, value and derivative (d/dx, x in the
// unit cube).
struct Basis1D {
  int n = 1;        // cells
  int lo = 0, hi = 0;
  double sign = 0;  // reflection: +1 Neumann, -1 Dirichlet, 0 none (free)
  double Value(int i, double x) const {
    const double s = x * n;
    double v = Beta(s - i - 0.5);
    if (sign != 0) v += sign * (Beta(s + i + 0.5) + Beta(s - (2 * n - 1 - i) - 0.5));
    return v;
  }
  double Deriv(int i, double x) const {
    const double s = x * n;
    double v = BetaPrime(s - i - 0.5);
    if (sign != 0) v += sign * (-BetaPrime(-s - i - 0.5) - BetaPrime(2 * n - 1 - i + 0.5 - s));
    return v * n;
  }
};

// The mirrored derivatives use Beta'(-t) = -Beta'(t): d/ds Beta(s + i + .5) = -Beta'(-s - i - .5).

// Products of two 1D functions integrated over the domain by 3-point Gauss-Legendre per cell of
// the finer grid (exact: the integrands are piecewise polynomials of degree <= 4 with knots on
// that grid).
struct Integrals {
  double mm = 0, dd = 0, dm = 0;  // int f g, int f' g', int f' g
};
Integrals Integrate(const Basis1D& bf, int i, const Basis1D& bg, int j, bool whole_line) {
  static const double kGx[3] = {-0.7745966692414834, 0.0, 0.7745966692414834};
  static const double kGw[3] = {5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0};
  const int n = bf.n;  // bf is on the finer (or same) grid
  const int ratio = n / bg.n;
  // Support of f in fine cells: [i-1, i+2); of g: [(j-1)*ratio, (j+2)*ratio).
  int c0 = std::max(i - 1, (j - 1) * ratio), c1 = std::min(i + 2, (j + 2) * ratio);
  if (bf.sign != 0 || bg.sign != 0) {
    c0 = std::min(c0, 0);
    c1 = std::max(c1, n);
  }
  if (!whole_line) {
    c0 = std::max(c0, 0);
    c1 = std::min(c1, n);
  }
  Integrals r;
  const double h = 1.0 / n;
  for (int c = c0; c < c1; ++c) {
    for (int q = 0; q < 3; ++q) {
      const double x = (c + 0.5 + 0.5 * kGx[q]) * h;
      const double w = kGw[q] * 0.5 * h;
      const double f = bf.Value(i, x), fd = bf.Deriv(i, x);
      const double g = bg.Value(j, x), gd = bg.Deriv(j, x);
      r.mm += w * f * g;
      r.dd += w * fd * gd;
      r.dm += w * fd * g;
    }
  }
  return r;
}

// How far along its normal (in cells of its finest depth) a sample also claims nodes: the nodes
// of its finest depth are the functions nonzero at the sample and at the two points this far
// along the normal on either side. The functions that touch only the samples' cells stop the
// finest depth's correction a cell and a half from the samples, inside the band where chi still
// changes, and where the surface runs parallel to the grid planes that cut-off depends on the
// surface's offset from the planes (the rings of the sphere's max error, docs/poisson.md).
constexpr double kNormalReach = 0.75;

// Restriction/prolongation weights of a parent I to its children 2I-1+k, k = 0..3.
constexpr double kChildW[4] = {0.25, 0.75, 0.75, 0.25};

// Per-axis 1D integral tables of one depth: [i - lo][offset] (see Level::same and cross).
using AxisTable = std::vector<std::array<Integrals, 5>>;
// The three 1D integrals of the node (x, y, z) with the node at table offsets (ox, oy, oz).
struct Tables3 {
  const Integrals& x;
  const Integrals& y;
  const Integrals& z;
};
inline Tables3 TablesAt(const AxisTable& t, int lo, int x, int y, int z, int ox, int oy, int oz) {
  return {t[static_cast<std::size_t>(x - lo)][static_cast<std::size_t>(ox)],
          t[static_cast<std::size_t>(y - lo)][static_cast<std::size_t>(oy)],
          t[static_cast<std::size_t>(z - lo)][static_cast<std::size_t>(oz)]};
}
// <grad B_a, grad B_q> and <grad B_a, v B_q> of the two tensor-product functions.
inline double Stiffness(const Tables3& t) {
  return t.x.dd * t.y.mm * t.z.mm + t.x.mm * t.y.dd * t.z.mm + t.x.mm * t.y.mm * t.z.dd;
}
inline double DivergenceOf(const Tables3& t, const Eigen::Vector3d& v) {
  return v[0] * t.x.dm * t.y.mm * t.z.mm + v[1] * t.x.mm * t.y.dm * t.z.mm + v[2] * t.x.mm * t.y.mm * t.z.dm;
}

struct Sample {
  Eigen::Vector3d u;  // in the unit cube
  Eigen::Vector3d n;
  std::uint64_t morton;
  std::uint32_t index;  // in the input: ties of equal Morton codes keep the input order
};

// Morton code of the cell of u at `bits` depth (x, y, z interleaved, x highest).
std::uint64_t MortonCode(const Eigen::Vector3d& u, int bits) {
  const int n = 1 << bits;
  int c[3];
  for (int a = 0; a < 3; ++a) c[a] = std::clamp(static_cast<int>(std::floor(u[a] * n)), 0, n - 1);
  std::uint64_t m = 0;
  for (int b = bits - 1; b >= 0; --b) {
    m = (m << 3) | (static_cast<std::uint64_t>((c[0] >> b) & 1) << 2) |
        (static_cast<std::uint64_t>((c[1] >> b) & 1) << 1) | static_cast<std::uint64_t>((c[2] >> b) & 1);
  }
  return m;
}

void SortSamples(std::vector<Sample>* samples) {
  std::sort(samples->begin(), samples->end(), [](const Sample& a, const Sample& b) {
    return a.morton != b.morton ? a.morton < b.morton : a.index < b.index;
  });
}

// The 1D basis of depth d under the boundary condition (free: one function past each end).
Basis1D MakeBasis(int d, BoundaryType boundary) {
  Basis1D b;
  b.n = 1 << d;
  if (boundary == BoundaryType::kFree) {
    b.lo = -1;
    b.hi = b.n;
    b.sign = 0;
  } else {
    b.lo = 0;
    b.hi = b.n - 1;
    b.sign = boundary == BoundaryType::kNeumann ? 1.0 : -1.0;
  }
  return b;
}

// Per-point basis values of the 3 nodes around the point's cell along each axis.
struct PointBasis {
  int c[3];          // cell
  double v[3][3];    // v[axis][o] = value of node c-1+o
};
inline void EvalPointBasis(const Basis1D& b, const Eigen::Vector3d& u, PointBasis* pb) {
  for (int a = 0; a < 3; ++a) {
    int c = static_cast<int>(std::floor(u[a] * b.n));
    c = std::clamp(c, 0, b.n - 1);
    pb->c[a] = c;
    for (int o = 0; o < 3; ++o) {
      const int i = c - 1 + o;
      pb->v[a][o] = i < b.lo || i > b.hi ? 0.0 : b.Value(i, u[a]);
    }
  }
}

struct Rep {  // aggregated samples of one cell, for the screening term
  Eigen::Vector3d pos;
  double weight;
  PointBasis pb;
  std::array<std::int32_t, 27> nodes;  // node indices of the 27 functions (-1 if none)
};

struct Level {
  int depth = 0;
  Basis1D basis;
  std::vector<Key> keys;  // sorted
  std::vector<Key> row_keys;             // (x, y) << 21 ... as key >> 21
  std::vector<std::int32_t> row_begin;   // size rows + 1
  KeyMap row_index;
  // 1D tables, indexed [i - lo][delta + 2] for same-depth pairs (j = i + delta) and
  // [i - lo][I - (FloorHalf(i) - 2)] for the parent depth.
  AxisTable same, cross;
  std::vector<Rep> reps;
  std::vector<std::int32_t> node_rep_begin, node_reps;  // reps touching each node (CSR)
  double alpha = 0;
  std::array<double, 125> interior{};  // stiffness of nodes >= 2 from the range ends
  std::vector<double> x, T, b;
  std::vector<Eigen::Vector3d> V, U;
  std::size_t splats = 0;

  std::size_t size() const { return keys.size(); }
  // Nodes are found by their row's map, then a binary search in the row (rows are short): no
  // map over every node, which at the finest depth was the largest single table. Row(x, y) is
  // the row's node range (empty when absent), FindIn the node of a z in it.
  struct Range {
    int b = 0, e = 0;
  };
  Range Row(int x, int y) const {
    if (x < basis.lo || x > basis.hi || y < basis.lo || y > basis.hi) return {};
    const int r = row_index.Find((static_cast<Key>(x + kOff) << 21) | static_cast<Key>(y + kOff));
    if (r < 0) return {};
    return {row_begin[static_cast<std::size_t>(r)], row_begin[static_cast<std::size_t>(r) + 1]};
  }
  int FindIn(Range row, int x, int y, int z) const {
    if (row.b == row.e || z < basis.lo || z > basis.hi) return -1;
    const Key k = PackKey(x, y, z);
    const auto b = keys.begin() + row.b, e = keys.begin() + row.e;
    const auto it = std::lower_bound(b, e, k);
    return it != e && *it == k ? static_cast<int>(it - keys.begin()) : -1;
  }
  int Find(int x, int y, int z) const { return FindIn(Row(x, y), x, y, z); }
};

template <typename L_>
void BuildRows(L_* L) {
  L->row_keys.clear();
  L->row_begin.clear();
  for (std::size_t i = 0; i < L->keys.size(); ++i) {
    const Key r = L->keys[i] >> 21;
    if (L->row_keys.empty() || L->row_keys.back() != r) {
      L->row_keys.push_back(r);
      L->row_begin.push_back(static_cast<std::int32_t>(i));
    }
  }
  L->row_begin.push_back(static_cast<std::int32_t>(L->keys.size()));
  L->row_index.BuildFromSorted(L->row_keys);
}

// The key with its components rotated: (x, y, z) -> (y, z, x).
inline Key RotateKey(Key k) {
  int x, y, z;
  UnpackKey(k, &x, &y, &z);
  return PackKey(y, z, x);
}

// Sorted unique `keys` dilated by r along the last component, clipped to [lo, hi]. The keys of
// one row (the first two components) are contiguous with the last increasing, so the dilated
// intervals of a row merge in order and the output comes out sorted, without a sort of
// (2r + 1) times the keys.
std::vector<Key> DilateLast(const std::vector<Key>& keys, int r, int lo, int hi) {
  std::vector<Key> out;
  out.reserve(keys.size() + keys.size() / 2);
  std::size_t i = 0;
  while (i < keys.size()) {
    const Key row = keys[i] >> 21;
    int a = 0, b = -1;  // the interval being merged (empty)
    for (; i < keys.size() && (keys[i] >> 21) == row; ++i) {
      const int z = static_cast<int>(keys[i] & 0x1FFFFF) - kOff;
      const int a0 = std::max(lo, z - r), a1 = std::min(hi, z + r);
      if (b >= a && a0 <= b + 1) {
        b = std::max(b, a1);
        continue;
      }
      for (int c = a; c <= b; ++c) out.push_back((row << 21) | static_cast<Key>(c + kOff));
      a = a0;
      b = a1;
    }
    for (int c = a; c <= b; ++c) out.push_back((row << 21) | static_cast<Key>(c + kOff));
  }
  return out;
}

// Sorted unique keys of `cells` (sorted unique, inside [lo, hi]) dilated by r along each axis
// (separably), clipped to [lo, hi]: z, then x and y by rotating the components so that the
// axis is the last one.
std::vector<Key> Dilate(std::vector<Key> cells, int r, int lo, int hi) {
  for (int axis = 0; axis < 3; ++axis) {
    cells = DilateLast(cells, r, lo, hi);
    for (Key& k : cells) k = RotateKey(k);
    std::sort(cells.begin(), cells.end());
  }
  return cells;
}

// Deterministic sum of f(i) over [0, n): fixed chunks, summed in order.
template <typename F>
double OrderedSum(std::int64_t n, F f) {
  constexpr std::int64_t kChunk = 8192;
  const std::int64_t chunks = (n + kChunk - 1) / kChunk;
  std::vector<double> part(static_cast<std::size_t>(std::max<std::int64_t>(chunks, 0)), 0.0);
  core::ParallelFor(0, chunks, [&](std::int64_t c) {
    double s = 0;
    const std::int64_t e = std::min(n, (c + 1) * kChunk);
    for (std::int64_t i = c * kChunk; i < e; ++i) s += f(i);
    part[static_cast<std::size_t>(c)] = s;
  });
  double s = 0;
  for (double p : part) s += p;
  return s;
}

// Calls body(a, q, dx, dy, dz, x, y, z) for every node a = (x, y, z) of `out` and node q of `in`
// at (x + dx, y + dy, z + dz) with |dx|, |dy|, |dz| <= 2; rows of `out` in parallel. Both sets
// are sorted keys with row tables (see BuildRows); body must only write to data of `a`.
// With kParent, `in` is the parent depth and the offsets are taken from the parent cell
// (FloorHalf of each coordinate) instead.
template <bool kParent = false, typename A, typename B, typename Body>
void SweepStencil(const A& out, const B& in, Body body) {
  const std::int64_t rows = static_cast<std::int64_t>(out.row_keys.size());
  auto centre = [](int c) { return kParent ? FloorHalf(c) : c; };
  core::ParallelFor(0, rows, [&](std::int64_t r) {
    const Key rk = out.row_keys[static_cast<std::size_t>(r)];
    const int ox = static_cast<int>((rk >> 21) & 0x1FFFFF) - kOff;
    const int oy = static_cast<int>(rk & 0x1FFFFF) - kOff;
    const int rx = centre(ox), ry = centre(oy);
    const int b0 = out.row_begin[static_cast<std::size_t>(r)];
    const int b1 = out.row_begin[static_cast<std::size_t>(r) + 1];
    for (int dx = -2; dx <= 2; ++dx) {
      for (int dy = -2; dy <= 2; ++dy) {
        if (rx + dx + kOff < 0 || ry + dy + kOff < 0) continue;
        const Key nk = (static_cast<Key>(rx + dx + kOff) << 21) | static_cast<Key>(ry + dy + kOff);
        const int nr = in.row_index.Find(nk);
        if (nr < 0) continue;
        const int n0 = in.row_begin[static_cast<std::size_t>(nr)];
        const int n1 = in.row_begin[static_cast<std::size_t>(nr) + 1];
        int p = n0;
        for (int a = b0; a < b1; ++a) {
          const int oz = static_cast<int>(out.keys[static_cast<std::size_t>(a)] & 0x1FFFFF) - kOff;
          const int z = centre(oz);
          while (p < n1 &&
                 static_cast<int>(in.keys[static_cast<std::size_t>(p)] & 0x1FFFFF) - kOff < z - 2)
            ++p;
          for (int q = p; q < n1; ++q) {
            const int zq = static_cast<int>(in.keys[static_cast<std::size_t>(q)] & 0x1FFFFF) - kOff;
            if (zq > z + 2) break;
            body(a, q, dx, dy, zq - z, ox, oy, oz);
          }
        }
      }
    }
  });
}

// A sorted key set with row tables, for the temporary rings of the divergence.
struct KeySet {
  std::vector<Key> keys;
  std::vector<Key> row_keys;
  std::vector<std::int32_t> row_begin;
  KeyMap row_index;
  KeyMap index;
};

struct DensityGrid {
  Basis1D plain;  // the kernel depth's basis without reflection
  KeyMap index;
  std::vector<double> values;
};
DensityGrid SplatDensity(const std::vector<Sample>& samples, int finest, int kd, const Basis1D& basis);
double DensityOf(const DensityGrid& g, const Eigen::Vector3d& u);

// Index of key k in a KeySet with row tables, or -1: the row by its map, then a binary search
// in the row (rows of a ring are short). Saves a map over every key of the ring.
int FindInRows(const KeySet& s, Key k) {
  const int r = s.row_index.Find(k >> 21);
  if (r < 0) return -1;
  const auto b = s.keys.begin() + s.row_begin[static_cast<std::size_t>(r)];
  const auto e = s.keys.begin() + s.row_begin[static_cast<std::size_t>(r) + 1];
  const auto it = std::lower_bound(b, e, k);
  return it != e && *it == k ? static_cast<int>(it - s.keys.begin()) : -1;
}

// Parents of each fine index along one axis with their weights (children of I are 2I-1+k,
// k = 0..3, folded back into the range by the reflection of the basis, or dropped when free).
std::vector<std::vector<std::pair<int, double>>> ParentLists(const Basis1D& coarse,
                                                              const Basis1D& fine) {
  std::vector<std::vector<std::pair<int, double>>> lists(
      static_cast<std::size_t>(fine.hi - fine.lo + 1));
  for (int I = coarse.lo; I <= coarse.hi; ++I) {
    for (int k = 0; k < 4; ++k) {
      int ci = 2 * I - 1 + k;
      double w = kChildW[k];
      if (fine.sign != 0) {
        if (ci < 0) {
          ci = -1 - ci;
          w *= fine.sign;
        } else if (ci >= fine.n) {
          ci = 2 * fine.n - 1 - ci;
          w *= fine.sign;
        }
      }
      if (ci < fine.lo || ci > fine.hi) continue;
      lists[static_cast<std::size_t>(ci - fine.lo)].emplace_back(I, w);
    }
  }
  return lists;
}

// out = P in: the coarse function `in` (on C's nodes) written in F's basis, on F's nodes.
template <typename T>
void Prolongate(const Level& C, const std::vector<T>& in, Level* F, std::vector<T>* out,
                const T& zero) {
  const auto lists = ParentLists(C.basis, F->basis);
  out->assign(F->size(), zero);
  core::ParallelFor(0, static_cast<std::int64_t>(F->size()), [&](std::int64_t t) {
    int x, y, z;
    UnpackKey(F->keys[static_cast<std::size_t>(t)], &x, &y, &z);
    const auto& lx = lists[static_cast<std::size_t>(x - F->basis.lo)];
    const auto& ly = lists[static_cast<std::size_t>(y - F->basis.lo)];
    const auto& lz = lists[static_cast<std::size_t>(z - F->basis.lo)];
    T sum = zero;
    for (const auto& [X, wx] : lx)
      for (const auto& [Y, wy] : ly) {
        const Level::Range row = C.Row(X, Y);
        if (row.b == row.e) continue;
        for (const auto& [Z, wz] : lz) {
          const int j = C.FindIn(row, X, Y, Z);
          if (j >= 0) sum += (wx * wy * wz) * in[static_cast<std::size_t>(j)];
        }
      }
    (*out)[static_cast<std::size_t>(t)] = sum;
  });
}

class Solver {
 public:
  Solver(const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector3f>& normals,
         const PoissonOptions& options, core::Progress* progress)
      : opt_(options), progress_(progress) {
    Setup(points, normals);
  }

  PoissonResult Run();

 private:
  void Setup(const std::vector<Eigen::Vector3d>& points,
             const std::vector<Eigen::Vector3f>& normals);
  void BuildLevels();
  void BuildTables(Level* L, const Level* parent);
  void BuildReps(Level* L);
  int DataDepth();
  double SplatDepth(double rho, int kernel_depth) const;
  void EstimateDensity();
  void SplatNormals();
  void Divergence();
  void SolveLevel(int li, PoissonLevelStats* stats);
  void ApplyOperator(const Level& L, const std::vector<double>& u, std::vector<double>* out) const;
  void ApplyStiffness(const Level& L, const std::vector<double>& u, std::vector<double>* out) const;
  double EvaluateAt(const Eigen::Vector3d& u) const;
  double DensityAt(const Eigen::Vector3d& u) const;
  void Extract(PoissonResult* result);

  double Kernel3(const Level& L, int x, int y, int z, int dx, int dy, int dz) const {
    return Stiffness(TablesAt(L.same, L.basis.lo, x, y, z, dx + 2, dy + 2, dz + 2));
  }

  PoissonOptions opt_;
  core::Progress* progress_;
  std::vector<Sample> samples_;
  std::vector<double> sample_density_, sample_area_;
  // Per sample: the depth its normal is splatted at (clamped to [d0, depth], split between the
  // two neighbouring integer depths, see SplatNormals), and that depth rounded up.
  std::vector<double> sample_splat_depth_;
  std::vector<int> sample_finest_;
  Eigen::Vector3d cube_min_;
  double cube_side_ = 1;
  int d0_ = 2, depth_ = 8, kernel_depth_ = 6;
  std::vector<Level> levels_;  // levels_[d - d0_]
  DensityGrid density_;  // the kernel-depth density splat
  double area_ = 0;
  double density_scale_ = 1, median_density_ = 0;
};

void Solver::Setup(const std::vector<Eigen::Vector3d>& points,
                   const std::vector<Eigen::Vector3f>& normals) {
  if (points.size() != normals.size()) throw Error("points and normals differ in number");
  if (points.size() < 4) {
    throw Error("needs at least 4 oriented points, got " + std::to_string(points.size()));
  }
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite()) throw Error("point " + std::to_string(i) + " is not finite");
    if (!normals[i].allFinite()) throw Error("normal " + std::to_string(i) + " is not finite");
    lo = lo.cwiseMin(points[i]);
    hi = hi.cwiseMax(points[i]);
  }
  const double extent = (hi - lo).maxCoeff();
  if (!(extent > 0)) throw Error("all points coincide: no surface to reconstruct");
  cube_side_ = extent * opt_.scale;
  cube_min_ = 0.5 * (lo + hi) - Eigen::Vector3d::Constant(0.5 * cube_side_);
  depth_ = opt_.depth;
  d0_ = std::min(2, depth_);
  samples_.resize(points.size());
  std::size_t zero_normals = 0;
  core::ParallelFor(0, static_cast<std::int64_t>(points.size()), [&](std::int64_t i) {
    Sample& s = samples_[static_cast<std::size_t>(i)];
    s.u = (points[static_cast<std::size_t>(i)] - cube_min_) / cube_side_;
    Eigen::Vector3d n = normals[static_cast<std::size_t>(i)].cast<double>();
    const double len = n.norm();
    s.n = len > 0 ? Eigen::Vector3d(n / len) : Eigen::Vector3d::Zero();
    s.morton = MortonCode(s.u, depth_);
    s.index = static_cast<std::uint32_t>(i);
  });
  for (const auto& s : samples_) zero_normals += s.n.squaredNorm() == 0;
  if (zero_normals == samples_.size()) throw Error("every normal is zero");
  SortSamples(&samples_);
  // The finest depth follows the sampling density. The density is estimated again at each
  // coarser depth until the depth holds: a kernel cell of the requested depth may hold a sample
  // or two, too few for a stable estimate (it fluctuates by tens of percent, and the deepest
  // sample decides). The fixed point is a depth D whose own estimate gives
  // D, and the samples are in the order of a run at --depth D, so it gives the same bytes.
  for (int d = DataDepth(); d < depth_; d = DataDepth()) {
    const int shift = 3 * (depth_ - d);
    for (auto& s : samples_) s.morton >>= shift;
    depth_ = d;
    SortSamples(&samples_);
  }
  kernel_depth_ = std::max(d0_, depth_ - 2);
}

// Splat depth of a sample of kernel density rho: samples per node at depth d ~ rho /
// 4^(d - kernel depth) on a surface, so d = kernel + log4(rho / samples_per_node)
// ([poisson] §4.3); unclamped.
double Solver::SplatDepth(double rho, int kernel_depth) const {
  return rho > 0 ? kernel_depth + std::log(rho / opt_.samples_per_node) / std::log(4.0)
                 : static_cast<double>(d0_);
}

// The finest depth the data support, at most the current one: the deepest depth at which a
// sample's normal is splatted (rounded up). PoissonRecon keeps a node only where splatted
// normal data reach it, so its tree stops refining where the samples are too sparse for the
// depth; here that is one depth for the whole tree. Leaves the density splat and the samples'
// densities of the current depth in density_ and sample_density_: those of the depth kept are
// EstimateDensity's.
int Solver::DataDepth() {
  const int kd = std::max(d0_, depth_ - 2);
  density_ = SplatDensity(samples_, depth_, kd, MakeBasis(kd, opt_.boundary));
  sample_density_.resize(samples_.size());
  core::ParallelFor(0, static_cast<std::int64_t>(samples_.size()), [&](std::int64_t t) {
    sample_density_[static_cast<std::size_t>(t)] = DensityOf(density_, samples_[static_cast<std::size_t>(t)].u);
  });
  double deepest = -std::numeric_limits<double>::infinity();
  for (double rho : sample_density_) deepest = std::max(deepest, SplatDepth(rho, kd));
  return std::clamp(static_cast<int>(std::ceil(deepest)), d0_, depth_);
}

// Cell key of sample s at depth d (from the finest-depth Morton code).
inline void SampleCell(const Sample& s, int d, int finest, int* x, int* y, int* z) {
  const int shift = finest - d;
  const std::uint64_t m = s.morton >> (3 * shift);
  int c[3] = {0, 0, 0};
  for (int b = 0; b < d; ++b) {
    c[0] |= static_cast<int>((m >> (3 * b + 2)) & 1) << b;
    c[1] |= static_cast<int>((m >> (3 * b + 1)) & 1) << b;
    c[2] |= static_cast<int>((m >> (3 * b)) & 1) << b;
  }
  *x = c[0];
  *y = c[1];
  *z = c[2];
}

// The kernel-depth density splat: every sample splatted with plain (unreflected) B-splines on
// the nodes within one cell of its cell (the only nodes it reaches), clipped to the basis range.
DensityGrid SplatDensity(const std::vector<Sample>& samples, int finest, int kd, const Basis1D& basis) {
  DensityGrid g;
  g.plain = basis;
  g.plain.sign = 0;
  // Per-cell sample ranges (Morton order keeps a cell's samples contiguous).
  const int shift = 3 * (finest - kd);
  std::vector<std::size_t> begin;
  std::vector<Key> cell_keys;
  for (std::size_t a = 0; a < samples.size(); ++a) {
    if (a == 0 || (samples[a].morton >> shift) != (samples[a - 1].morton >> shift)) {
      int x, y, z;
      SampleCell(samples[a], kd, finest, &x, &y, &z);
      begin.push_back(a);
      cell_keys.push_back(PackKey(x, y, z));
    }
  }
  begin.push_back(samples.size());
  KeyMap cells;
  cells.Reserve(cell_keys.size());
  for (std::size_t c = 0; c < cell_keys.size(); ++c) cells.Insert(cell_keys[c], static_cast<std::int32_t>(c));
  std::vector<Key> sorted = cell_keys;
  std::sort(sorted.begin(), sorted.end());
  const std::vector<Key> nodes = Dilate(sorted, 1, basis.lo, basis.hi);
  g.index.BuildFromSorted(nodes);
  g.values.assign(nodes.size(), 0.0);
  const Basis1D& plain = g.plain;
  core::ParallelFor(0, static_cast<std::int64_t>(nodes.size()), [&](std::int64_t t) {
    int x, y, z;
    UnpackKey(nodes[static_cast<std::size_t>(t)], &x, &y, &z);
    double sum = 0;
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          const int c = cells.Find(PackKey(x + dx, y + dy, z + dz));
          if (c < 0) continue;
          for (std::size_t s = begin[static_cast<std::size_t>(c)]; s < begin[static_cast<std::size_t>(c) + 1]; ++s) {
            const auto& u = samples[s].u;
            sum += plain.Value(x, u[0]) * plain.Value(y, u[1]) * plain.Value(z, u[2]);
          }
        }
    g.values[static_cast<std::size_t>(t)] = sum;
  });
  return g;
}

double DensityOf(const DensityGrid& g, const Eigen::Vector3d& u) {
  const Basis1D& plain = g.plain;
  int c[3];
  for (int a = 0; a < 3; ++a) c[a] = std::clamp(static_cast<int>(std::floor(u[a] * plain.n)), 0, plain.n - 1);
  double sum = 0;
  for (int dx = -1; dx <= 1; ++dx) {
    const double wx = Beta(u[0] * plain.n - (c[0] + dx) - 0.5);
    if (wx == 0) continue;
    for (int dy = -1; dy <= 1; ++dy) {
      const double wy = Beta(u[1] * plain.n - (c[1] + dy) - 0.5);
      if (wy == 0) continue;
      for (int dz = -1; dz <= 1; ++dz) {
        const int i = g.index.Find(PackKey(c[0] + dx, c[1] + dy, c[2] + dz));
        if (i < 0) continue;
        sum += wx * wy * Beta(u[2] * plain.n - (c[2] + dz) - 0.5) * g.values[static_cast<std::size_t>(i)];
      }
    }
  }
  return sum;
}

void Solver::BuildTables(Level* L, const Level* parent) {
  const Basis1D& b = L->basis;
  const bool whole = opt_.boundary == BoundaryType::kFree;
  const int count = b.hi - b.lo + 1;
  L->same.assign(static_cast<std::size_t>(count), {});
  L->cross.assign(static_cast<std::size_t>(count), {});
  core::ParallelFor(0, count, [&](std::int64_t t) {
    const int i = b.lo + static_cast<int>(t);
    for (int dlt = -2; dlt <= 2; ++dlt) {
      const int j = i + dlt;
      if (j < b.lo || j > b.hi) continue;
      L->same[static_cast<std::size_t>(t)][static_cast<std::size_t>(dlt + 2)] = Integrate(b, i, b, j, whole);
    }
    if (parent) {
      const int I0 = FloorHalf(i) - 2;
      for (int o = 0; o < 5; ++o) {
        const int I = I0 + o;
        if (I < parent->basis.lo || I > parent->basis.hi) continue;
        L->cross[static_cast<std::size_t>(t)][static_cast<std::size_t>(o)] =
            Integrate(b, i, parent->basis, I, whole);
      }
    }
  });
}

void FillInterior(Level* L) {
  const int mid = (L->basis.lo + L->basis.hi) / 2;
  for (int dx = -2; dx <= 2; ++dx)
    for (int dy = -2; dy <= 2; ++dy)
      for (int dz = -2; dz <= 2; ++dz)
        L->interior[static_cast<std::size_t>((dx + 2) * 25 + (dy + 2) * 5 + dz + 2)] =
            Stiffness(TablesAt(L->same, L->basis.lo, mid, mid, mid, dx + 2, dy + 2, dz + 2));
}

// The tree refines each sample down to the finest depth its normal is splatted at (the splat
// depth rounded up, see SplatNormals), as PoissonRecon's does: where the samples are sparser
// than the finest depth supports, the finer depths have no nodes, and the function there is the
// coarser depths' (EvaluateAt takes the finest depth complete around a point). On a uniformly
// sampled cloud whose splat depths straddle an integer, a few samples set the finest depth D and
// the rest stop at D - 1, so D holds nodes only around the few.
// Per sample s of finest depth f_s, the nodes of depth d are its cell dilated by 1 at d = f_s
// (every function it touches), by 2 at f_s - 1 and by 3 coarser: the rings that keep each depth
// complete on the support of the finer depth's functions around s (see the top of the file).
// The two points kNormalReach cells of depth f_s along the normal from s count as samples of
// s's depths too (their cells, mostly s's own or a neighbour, get the same rings).
void Solver::BuildLevels() {
  const int count = depth_ - d0_ + 1;
  levels_.resize(static_cast<std::size_t>(count));
  sample_splat_depth_.resize(samples_.size());
  sample_finest_.resize(samples_.size());
  for (std::size_t s = 0; s < samples_.size(); ++s) {
    const double ds = std::clamp(SplatDepth(sample_density_[s], kernel_depth_), static_cast<double>(d0_),
                                 static_cast<double>(depth_));
    sample_splat_depth_[s] = ds;
    sample_finest_[s] = static_cast<int>(std::ceil(ds));
  }
  for (int d = d0_; d <= depth_; ++d) {
    Level& L = levels_[static_cast<std::size_t>(d - d0_)];
    L.depth = d;
    L.basis = MakeBasis(d, opt_.boundary);
    // Cells of the samples whose finest depth is d, d + 1, and d + 2 or finer.
    std::vector<Key> cells[3];
    for (std::size_t s = 0; s < samples_.size(); ++s) {
      const int f = sample_finest_[s];
      if (f < d) continue;
      auto& c = cells[std::min(f - d, 2)];
      int x, y, z;
      SampleCell(samples_[s], d, depth_, &x, &y, &z);
      const Key k = PackKey(x, y, z);
      if (c.empty() || c.back() != k) c.push_back(k);
      // The points a share of a finest cell along the normal on either side: their cells join
      // the sample's (at every depth, with the same rings, so the coupling stays exact). See
      // kNormalReach.
      if (samples_[s].n.squaredNorm() > 0) {
        const double step = kNormalReach / (1 << f);
        for (int side = -1; side <= 1; side += 2) {
          const Eigen::Vector3d q = samples_[s].u + (side * step) * samples_[s].n;
          int cq[3];
          for (int ax = 0; ax < 3; ++ax)
            cq[ax] = std::clamp(static_cast<int>(std::floor(q[ax] * L.basis.n)), 0, L.basis.n - 1);
          const Key kq = PackKey(cq[0], cq[1], cq[2]);
          if (kq != k) c.push_back(kq);
        }
      }
    }
    for (auto& c : cells) {
      std::sort(c.begin(), c.end());
      c.erase(std::unique(c.begin(), c.end()), c.end());
    }
    if (d == d0_) {
      for (int r = 1; r < 3; ++r) cells[0].insert(cells[0].end(), cells[r].begin(), cells[r].end());
      std::sort(cells[0].begin(), cells[0].end());
      cells[0].erase(std::unique(cells[0].begin(), cells[0].end()), cells[0].end());
      L.keys = Dilate(cells[0], 1 << d, L.basis.lo, L.basis.hi);
    } else {
      std::vector<Key> keys;
      for (int r = 0; r < 3; ++r) {
        if (cells[r].empty()) continue;
        const auto dilated = Dilate(std::move(cells[r]), r + 1, L.basis.lo, L.basis.hi);
        keys.insert(keys.end(), dilated.begin(), dilated.end());
      }
      std::sort(keys.begin(), keys.end());
      keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
      L.keys = std::move(keys);
    }
    BuildRows(&L);
    BuildTables(&L, d == d0_ ? nullptr : &levels_[static_cast<std::size_t>(d - d0_ - 1)]);
    FillInterior(&L);
  }
}

void Solver::BuildReps(Level* L) {
  // Samples are in Morton order, so the samples of one cell at depth d are contiguous. Only the
  // samples refined down to d screen at d (the others have no nodes of d around them).
  const int d = L->depth;
  const int shift = 3 * (depth_ - d);
  L->reps.clear();
  std::size_t a = 0;
  while (a < samples_.size()) {
    std::size_t e = a;
    const std::uint64_t m = samples_[a].morton >> shift;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    std::size_t members = 0;
    for (; e < samples_.size() && (samples_[e].morton >> shift) == m; ++e) {
      if (sample_finest_[e] < d) continue;
      sum += samples_[e].u;
      ++members;
    }
    a = e;
    if (members == 0) continue;
    Rep rep{};
    rep.weight = static_cast<double>(members);
    rep.pos = sum / rep.weight;
    L->reps.push_back(rep);
  }
  core::ParallelFor(0, static_cast<std::int64_t>(L->reps.size()), [&](std::int64_t t) {
    Rep& rep = L->reps[static_cast<std::size_t>(t)];
    EvalPointBasis(L->basis, rep.pos, &rep.pb);
    int q = 0;
    for (int ox = 0; ox < 3; ++ox)
      for (int oy = 0; oy < 3; ++oy) {
        const int x = rep.pb.c[0] - 1 + ox, y = rep.pb.c[1] - 1 + oy;
        const Level::Range row = L->Row(x, y);
        for (int oz = 0; oz < 3; ++oz)
          rep.nodes[static_cast<std::size_t>(q++)] = L->FindIn(row, x, y, rep.pb.c[2] - 1 + oz);
      }
  });
  // Transpose: the reps touching each node, in rep order (deterministic gathers).
  std::vector<std::int32_t> count(L->size() + 1, 0);
  for (const auto& rep : L->reps)
    for (auto n : rep.nodes)
      if (n >= 0) ++count[static_cast<std::size_t>(n) + 1];
  for (std::size_t i = 1; i < count.size(); ++i) count[i] += count[i - 1];
  L->node_rep_begin = count;
  L->node_reps.assign(static_cast<std::size_t>(count.back()), 0);
  for (std::size_t r = 0; r < L->reps.size(); ++r)
    for (auto n : L->reps[r].nodes)
      if (n >= 0) L->node_reps[static_cast<std::size_t>(count[static_cast<std::size_t>(n)]++)] = static_cast<std::int32_t>(r);
}

// Value of node (x, y, z)'s function at a point from its PointBasis, or 0 when outside.
inline double NodeWeight(const PointBasis& pb, int x, int y, int z) {
  const int ox = x - pb.c[0] + 1, oy = y - pb.c[1] + 1, oz = z - pb.c[2] + 1;
  if (ox < 0 || ox > 2 || oy < 0 || oy > 2 || oz < 0 || oz > 2) return 0;
  return pb.v[0][ox] * pb.v[1][oy] * pb.v[2][oz];
}

void Solver::EstimateDensity() {
  // The samples splatted one each with the B-spline weights at the kernel depth, and the
  // splatted field at each sample (~samples per kernel node, [poisson] §4.3): DataDepth left
  // both for the depth kept. The two-step kernel sum_j B_j(p) B_j(q) integrates over a plane to
  // ~0.55 h^2 (between 0.5 and 0.59 by offset), so samples per unit area ~ density / (0.55 h^2).
  sample_area_.resize(samples_.size());
  const double hk = 1.0 / (1 << kernel_depth_);
  core::ParallelFor(0, static_cast<std::int64_t>(samples_.size()), [&](std::int64_t t) {
    const double rho = sample_density_[static_cast<std::size_t>(t)];
    sample_area_[static_cast<std::size_t>(t)] = rho > 0 ? 0.55 * hk * hk / rho : 0.0;
  });
  area_ = 0;
  for (double a : sample_area_) area_ += a;
  // Kernel sum -> samples per unit area of the input.
  density_scale_ = 1.0 / (0.55 * hk * hk * cube_side_ * cube_side_);
  std::vector<double> sorted = sample_density_;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2), sorted.end());
  median_density_ = sorted[sorted.size() / 2] * density_scale_;
}

double Solver::DensityAt(const Eigen::Vector3d& u) const { return DensityOf(density_, u); }

void Solver::SplatNormals() {
  // Splat depth per sample (BuildLevels): samples per node at depth d ~ density /
  // 4^(d - kernel depth) (a surface), so d = kernel + log4(density / samples_per_node), split
  // between the two neighbouring integer depths by its fractional part ([poisson] §4.3).
  std::vector<int> lo_depth(samples_.size());
  std::vector<double> frac(samples_.size());
  for (std::size_t s = 0; s < samples_.size(); ++s) {
    const double ds = sample_splat_depth_[s];
    lo_depth[s] = std::min(static_cast<int>(std::floor(ds)), depth_);
    frac[s] = lo_depth[s] == depth_ ? 0.0 : ds - lo_depth[s];
  }
  for (auto& L : levels_) {
    const int d = L.depth;
    // Samples splatting at d, grouped per cell (Morton order keeps cells contiguous).
    const int shift = 3 * (depth_ - d);
    std::vector<std::size_t> begin;
    std::vector<Key> keys;
    std::vector<std::size_t> members;
    for (std::size_t a = 0; a < samples_.size(); ++a) {
      const bool here = (lo_depth[a] == d && frac[a] < 1) || (lo_depth[a] + 1 == d && frac[a] > 0);
      if (!here) continue;
      if (members.empty() ||
          (samples_[members.back()].morton >> shift) != (samples_[a].morton >> shift)) {
        int x, y, z;
        SampleCell(samples_[a], d, depth_, &x, &y, &z);
        begin.push_back(members.size());
        keys.push_back(PackKey(x, y, z));
      }
      members.push_back(a);
    }
    L.splats = members.size();
    if (members.empty()) continue;
    begin.push_back(members.size());
    KeyMap cells;
    cells.Reserve(keys.size());
    for (std::size_t c = 0; c < keys.size(); ++c) cells.Insert(keys[c], static_cast<std::int32_t>(c));
    const double inv_h3 = std::pow(static_cast<double>(L.basis.n), 3);
    L.V.assign(L.size(), Eigen::Vector3d::Zero());
    core::ParallelFor(0, static_cast<std::int64_t>(L.size()), [&](std::int64_t t) {
      int x, y, z;
      UnpackKey(L.keys[static_cast<std::size_t>(t)], &x, &y, &z);
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      for (int dx = -1; dx <= 1; ++dx)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dz = -1; dz <= 1; ++dz) {
            const int c = cells.Find(PackKey(x + dx, y + dy, z + dz));
            if (c < 0) continue;
            for (std::size_t m = begin[static_cast<std::size_t>(c)]; m < begin[static_cast<std::size_t>(c) + 1]; ++m) {
              const std::size_t s = members[m];
              const auto& u = samples_[s].u;
              const double w = L.basis.Value(x, u[0]) * L.basis.Value(y, u[1]) * L.basis.Value(z, u[2]);
              if (w == 0) continue;
              const double part = lo_depth[s] == d ? 1.0 - frac[s] : frac[s];
              sum += (w * part * sample_area_[s] * inv_h3) * samples_[s].n;
            }
          }
      L.V[static_cast<std::size_t>(t)] = sum;
    });
  }
}

void Solver::Divergence() {
  const int count = static_cast<int>(levels_.size());
  for (auto& L : levels_) L.b.assign(L.size(), 0.0);
  // Fine to coarse: E_d = <grad B_d, V_{>= d}> on rings around the splatted samples.
  KeySet fine;  // the ring of the finer depth, and E on it
  std::vector<double> fine_E;
  int fine_depth = -1;
  int top = count - 1;  // the finest depth with splats
  while (top >= 0 && levels_[static_cast<std::size_t>(top)].splats == 0) --top;
  for (int li = top; li >= 0; --li) {
    Level& L = levels_[static_cast<std::size_t>(li)];
    // Ring: nodes within 3 of the cells of samples splatted at this depth or finer.
    std::vector<Key> cells;
    if (fine_depth >= 0) {
      for (Key k : fine.keys) {
        int x, y, z;
        UnpackKey(k, &x, &y, &z);
        cells.push_back(PackKey(std::clamp(FloorHalf(x), L.basis.lo, L.basis.hi),
                                std::clamp(FloorHalf(y), L.basis.lo, L.basis.hi),
                                std::clamp(FloorHalf(z), L.basis.lo, L.basis.hi)));
      }
      std::sort(cells.begin(), cells.end());
      cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
      // Restricted values are non-zero only within ~2 of the parents of the fine ring; the
      // parents of a ring of radius 3 already cover that, so no dilation is needed here.
    }
    if (!L.V.empty()) {
      std::vector<Key> vk;
      for (std::size_t t = 0; t < L.size(); ++t)
        if (L.V[t].squaredNorm() > 0) vk.push_back(L.keys[t]);
      vk = Dilate(vk, 2, L.basis.lo, L.basis.hi);
      cells.insert(cells.end(), vk.begin(), vk.end());
      std::sort(cells.begin(), cells.end());
      cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
    }
    if (fine_depth >= 0) cells = Dilate(cells, 1, L.basis.lo, L.basis.hi);
    KeySet ring;
    ring.keys.swap(cells);
    BuildRows(&ring);
    std::vector<double> E(ring.keys.size(), 0.0);
    if (!L.V.empty()) {
      SweepStencil(ring, L, [&](int a, int q, int dx, int dy, int dz, int x, int y, int z) {
        E[static_cast<std::size_t>(a)] += DivergenceOf(
            TablesAt(L.same, L.basis.lo, x, y, z, dx + 2, dy + 2, dz + 2), L.V[static_cast<std::size_t>(q)]);
      });
    }
    core::ParallelFor(0, static_cast<std::int64_t>(ring.keys.size()), [&](std::int64_t t) {
      int x, y, z;
      UnpackKey(ring.keys[static_cast<std::size_t>(t)], &x, &y, &z);
      double sum = E[static_cast<std::size_t>(t)];
      if (fine_depth >= 0) {
        // Restriction: B_{d,I} = sum_k w_k B_{d+1, 2I-1+k} (children outside the range are
        // folded back by the reflection, as the basis itself).
        const Level& F = levels_[static_cast<std::size_t>(li + 1)];
        int cx[4], cy[4], cz[4];
        double wx[4], wy[4], wz[4];
        auto child = [&](int I, int k, int* c, double* w) {
          int ci = 2 * I - 1 + k;
          double s = kChildW[k];
          if (F.basis.sign != 0) {
            if (ci < 0) {
              ci = -1 - ci;
              s *= F.basis.sign;
            } else if (ci >= F.basis.n) {
              ci = 2 * F.basis.n - 1 - ci;
              s *= F.basis.sign;
            }
          } else if (ci < F.basis.lo || ci > F.basis.hi) {
            s = 0;
          }
          *c = ci;
          *w = s;
        };
        for (int k = 0; k < 4; ++k) {
          child(x, k, &cx[k], &wx[k]);
          child(y, k, &cy[k], &wy[k]);
          child(z, k, &cz[k], &wz[k]);
        }
        for (int a = 0; a < 4; ++a) {
          if (wx[a] == 0) continue;
          for (int bb = 0; bb < 4; ++bb) {
            if (wy[bb] == 0) continue;
            for (int c = 0; c < 4; ++c) {
              if (wz[c] == 0) continue;
              const int f = FindInRows(fine, PackKey(cx[a], cy[bb], cz[c]));
              if (f < 0) continue;
              sum += wx[a] * wy[bb] * wz[c] * fine_E[static_cast<std::size_t>(f)];
            }
          }
        }
      }
      E[static_cast<std::size_t>(t)] = sum;
    });
    fine = std::move(ring);
    fine_E.swap(E);
    fine_depth = L.depth;
    core::ParallelFor(0, static_cast<std::int64_t>(L.size()), [&](std::int64_t t) {
      const int f = FindInRows(fine, L.keys[static_cast<std::size_t>(t)]);
      if (f >= 0) L.b[static_cast<std::size_t>(t)] = fine_E[static_cast<std::size_t>(f)];
    });
  }
  // Coarse to fine: <grad B_d, V_{<d}> through U_d = P (U_{d-1} + V_{d-1}).
  for (int li = 1; li < count; ++li) {
    Level& C = levels_[static_cast<std::size_t>(li - 1)];
    Level& L = levels_[static_cast<std::size_t>(li)];
    if (C.U.empty() && C.V.empty()) continue;
    std::vector<Eigen::Vector3d> W(C.size(), Eigen::Vector3d::Zero());
    for (std::size_t t = 0; t < C.size(); ++t) {
      if (!C.U.empty()) W[t] += C.U[t];
      if (!C.V.empty()) W[t] += C.V[t];
    }
    L.U.assign(L.size(), Eigen::Vector3d::Zero());
    SweepStencil<true>(L, C, [&](int a, int q, int dx, int dy, int dz, int x, int y, int z) {
      L.b[static_cast<std::size_t>(a)] += DivergenceOf(
          TablesAt(L.cross, L.basis.lo, x, y, z, dx + 2, dy + 2, dz + 2), W[static_cast<std::size_t>(q)]);
    });
    Prolongate(C, W, &L, &L.U, Eigen::Vector3d(Eigen::Vector3d::Zero()));
    if (li > 1) {
      std::vector<Eigen::Vector3d>().swap(C.U);
    }
  }
  for (auto& L : levels_) {
    std::vector<Eigen::Vector3d>().swap(L.U);
    std::vector<Eigen::Vector3d>().swap(L.V);
  }
}


// out[t] += scale * sum of B_t(p_r) phi[r] over the merged points r whose functions include node
// t (the transpose of evaluating at the merged points; gathered per node, so deterministic).
void GatherScreening(const Level& L, const std::vector<double>& phi, double scale,
                     std::vector<double>* out) {
  core::ParallelFor(0, static_cast<std::int64_t>(L.size()), [&](std::int64_t t) {
    int x, y, z;
    UnpackKey(L.keys[static_cast<std::size_t>(t)], &x, &y, &z);
    double s = 0;
    for (int k = L.node_rep_begin[static_cast<std::size_t>(t)]; k < L.node_rep_begin[static_cast<std::size_t>(t) + 1]; ++k) {
      const int r = L.node_reps[static_cast<std::size_t>(k)];
      s += NodeWeight(L.reps[static_cast<std::size_t>(r)].pb, x, y, z) * phi[static_cast<std::size_t>(r)];
    }
    (*out)[static_cast<std::size_t>(t)] += scale * s;
  });
}

// out = the stiffness matrix of L times u. The terms of each node come in SweepStencil's order
// (neighbour rows by dx, dy, then z), summed in a register: the same sums as a sweep into out,
// without a store per term; the 25 neighbour rows are found once per row.
void Solver::ApplyStiffness(const Level& L, const std::vector<double>& u,
                            std::vector<double>* out) const {
  out->assign(L.size(), 0.0);
  const int ilo = L.basis.lo + 2, ihi = L.basis.hi - 2;
  auto key_z = [&](int i) { return static_cast<int>(L.keys[static_cast<std::size_t>(i)] & 0x1FFFFF) - kOff; };
  core::ParallelFor(0, static_cast<std::int64_t>(L.row_keys.size()), [&](std::int64_t r) {
    const Key rk = L.row_keys[static_cast<std::size_t>(r)];
    const int x = static_cast<int>((rk >> 21) & 0x1FFFFF) - kOff;
    const int y = static_cast<int>(rk & 0x1FFFFF) - kOff;
    int p[25], end[25];
    for (int j = 0; j < 25; ++j) {
      const int dx = j / 5 - 2, dy = j % 5 - 2;
      p[j] = end[j] = 0;
      if (x + dx + kOff < 0 || y + dy + kOff < 0) continue;
      const int nr = L.row_index.Find((static_cast<Key>(x + dx + kOff) << 21) | static_cast<Key>(y + dy + kOff));
      if (nr < 0) continue;
      p[j] = L.row_begin[static_cast<std::size_t>(nr)];
      end[j] = L.row_begin[static_cast<std::size_t>(nr) + 1];
    }
    const bool row_inner = x >= ilo && x <= ihi && y >= ilo && y <= ihi;
    const int b1 = L.row_begin[static_cast<std::size_t>(r) + 1];
    // The row in segments of nodes less than 5 apart in z, spanning less than kSpan. Per segment,
    // the neighbour rows' values on a dense band of z (zero where a row has no node), so that its
    // inner nodes take their 125 terms without searching: the same terms in the same order (the
    // missing nodes add exact zeros); the nodes near the cube's faces take the per-node kernels.
    // The band lives on the stack (no allocation in the worker threads).
    constexpr int kSpan = 64;
    std::array<double, 25 * (kSpan + 4)> band;
    for (int s0 = L.row_begin[static_cast<std::size_t>(r)]; s0 < b1;) {
      int s1 = s0 + 1;
      while (s1 < b1 && key_z(s1) - key_z(s1 - 1) <= 4 && key_z(s1) - key_z(s0) < kSpan) ++s1;
      const int zlo = key_z(s0) - 2, len = key_z(s1 - 1) + 2 - zlo + 1;
      if (row_inner) {
        std::fill(band.begin(), band.begin() + 25 * len, 0.0);
        for (int j = 0; j < 25; ++j) {
          int q = p[j];
          while (q < end[j] && key_z(q) < zlo) ++q;
          p[j] = q;
          for (; q < end[j]; ++q) {
            const int zq = key_z(q);
            if (zq >= zlo + len) break;
            band[static_cast<std::size_t>(j * len + zq - zlo)] = u[static_cast<std::size_t>(q)];
          }
        }
      }
      for (int a = s0; a < s1; ++a) {
        const int z = key_z(a);
        double acc = 0;
        if (row_inner && z >= ilo && z <= ihi) {
          const double* w = band.data() + (z - 2 - zlo);
          for (int j = 0; j < 25; ++j, w += len)
            for (int t = 0; t < 5; ++t) acc += L.interior[static_cast<std::size_t>(j * 5 + t)] * w[t];
        } else {
          for (int j = 0; j < 25; ++j) {
            int q = p[j];
            while (q < end[j] && key_z(q) < z - 2) ++q;
            p[j] = q;
            for (; q < end[j]; ++q) {
              const int dz = key_z(q) - z;
              if (dz > 2) break;
              acc += Kernel3(L, x, y, z, j / 5 - 2, j % 5 - 2, dz) * u[static_cast<std::size_t>(q)];
            }
          }
        }
        (*out)[static_cast<std::size_t>(a)] = acc;
      }
      s0 = s1;
    }
  });
}

void Solver::ApplyOperator(const Level& L, const std::vector<double>& u,
                           std::vector<double>* out) const {
  ApplyStiffness(L, u, out);
  if (L.alpha <= 0 || L.reps.empty()) return;
  std::vector<double> phi(L.reps.size());
  core::ParallelFor(0, static_cast<std::int64_t>(L.reps.size()), [&](std::int64_t r) {
    const Rep& rep = L.reps[static_cast<std::size_t>(r)];
    double v = 0;
    int q = 0;
    for (int ox = 0; ox < 3; ++ox)
      for (int oy = 0; oy < 3; ++oy)
        for (int oz = 0; oz < 3; ++oz, ++q) {
          const int n = rep.nodes[static_cast<std::size_t>(q)];
          if (n >= 0) v += rep.pb.v[0][ox] * rep.pb.v[1][oy] * rep.pb.v[2][oz] * u[static_cast<std::size_t>(n)];
        }
    phi[static_cast<std::size_t>(r)] = v * rep.weight;
  });
  GatherScreening(L, phi, L.alpha, out);
}

void Solver::SolveLevel(int li, PoissonLevelStats* stats) {
  Level& L = levels_[static_cast<std::size_t>(li)];
  BuildReps(&L);
  L.alpha = opt_.point_weight * static_cast<double>(L.basis.n) * area_ /
            static_cast<double>(samples_.size());
  std::vector<double> rhs = L.b;
  std::vector<double>().swap(L.b);
  if (li > 0) {
    const Level& C = levels_[static_cast<std::size_t>(li - 1)];
    // Coupling to the coarser solution: stiffness through the parent-depth tables, screening
    // through chi_{<d} at this depth's sample positions.
    SweepStencil<true>(L, C, [&](int a, int q, int dx, int dy, int dz, int x, int y, int z) {
      rhs[static_cast<std::size_t>(a)] -=
          Stiffness(TablesAt(L.cross, L.basis.lo, x, y, z, dx + 2, dy + 2, dz + 2)) * C.T[static_cast<std::size_t>(q)];
    });
    if (L.alpha > 0) {
      std::vector<double> phi(L.reps.size());
      core::ParallelFor(0, static_cast<std::int64_t>(L.reps.size()), [&](std::int64_t r) {
        const Rep& rep = L.reps[static_cast<std::size_t>(r)];
        PointBasis pb;
        EvalPointBasis(C.basis, rep.pos, &pb);
        double v = 0;
        for (int ox = 0; ox < 3; ++ox)
          for (int oy = 0; oy < 3; ++oy) {
            const int x = pb.c[0] - 1 + ox, y = pb.c[1] - 1 + oy;
            const Level::Range row = C.Row(x, y);
            if (row.b == row.e) continue;
            for (int oz = 0; oz < 3; ++oz) {
              const int j = C.FindIn(row, x, y, pb.c[2] - 1 + oz);
              if (j >= 0) v += pb.v[0][ox] * pb.v[1][oy] * pb.v[2][oz] * C.T[static_cast<std::size_t>(j)];
            }
          }
        phi[static_cast<std::size_t>(r)] = v * rep.weight;
      });
      GatherScreening(L, phi, -L.alpha, &rhs);
    }
  }
  const std::int64_t n = static_cast<std::int64_t>(L.size());
  auto dot = [&](const std::vector<double>& a, const std::vector<double>& b) {
    return OrderedSum(n, [&](std::int64_t i) {
      return a[static_cast<std::size_t>(i)] * b[static_cast<std::size_t>(i)];
    });
  };
  L.x.assign(L.size(), 0.0);
  std::vector<double> r = std::move(rhs), p = r, ap;
  double rr = dot(r, r);
  const double r0 = std::sqrt(rr);
  stats->initial_residual = r0;
  int it = 0;
  // Iterations: the coarse depths are small, so they get solved tightly; the finest depths
  // start from the prolongated coarse solution and need few iterations.
  const int max_it = opt_.max_iterations;
  while (it < max_it && std::sqrt(rr) > opt_.tolerance * r0 && rr > 0) {
    ApplyOperator(L, p, &ap);
    const double pap = dot(p, ap);
    if (!(pap > 0)) break;
    const double a = rr / pap;
    core::ParallelFor(0, n, [&](std::int64_t i) {
      const auto k = static_cast<std::size_t>(i);
      L.x[k] += a * p[k];
      r[k] -= a * ap[k];
    });
    const double rr_new = dot(r, r);
    const double beta = rr_new / rr;
    rr = rr_new;
    core::ParallelFor(0, n, [&](std::int64_t i) {
      const auto k = static_cast<std::size_t>(i);
      p[k] = r[k] + beta * p[k];
    });
    ++it;
  }
  stats->iterations = it;
  stats->final_residual = std::sqrt(rr);
  // The CG vectors and this depth's merged points are not needed any more: freed before T is
  // built (the peak memory is the finest depth's solve).
  std::vector<double>().swap(r);
  std::vector<double>().swap(p);
  std::vector<double>().swap(ap);
  std::vector<Rep>().swap(L.reps);
  std::vector<std::int32_t>().swap(L.node_rep_begin);
  std::vector<std::int32_t>().swap(L.node_reps);
  if (li > 0) {
    Level& C = levels_[static_cast<std::size_t>(li - 1)];
    Prolongate(C, C.T, &L, &L.T, 0.0);
    for (std::size_t i = 0; i < L.size(); ++i) L.T[i] += L.x[i];
  } else {
    L.T = L.x;
  }
}

double Solver::EvaluateAt(const Eigen::Vector3d& u) const {
  const int top = static_cast<int>(levels_.size()) - 1;
  for (int li = top; li >= 0; --li) {
    const Level& L = levels_[static_cast<std::size_t>(li)];
    PointBasis pb;
    EvalPointBasis(L.basis, u, &pb);
    double v = 0;
    bool complete = true;
    for (int ox = 0; ox < 3 && complete; ++ox)
      for (int oy = 0; oy < 3 && complete; ++oy) {
        const int x = pb.c[0] - 1 + ox, y = pb.c[1] - 1 + oy;
        if (x < L.basis.lo || x > L.basis.hi || y < L.basis.lo || y > L.basis.hi) continue;
        const Level::Range row = L.Row(x, y);
        for (int oz = 0; oz < 3; ++oz) {
          const double w = pb.v[0][ox] * pb.v[1][oy] * pb.v[2][oz];
          const int z = pb.c[2] - 1 + oz;
          if (z < L.basis.lo || z > L.basis.hi) continue;
          const int j = L.FindIn(row, x, y, z);
          if (j < 0) {
            if (w != 0) {
              complete = false;
              break;
            }
            continue;
          }
          v += w * L.T[static_cast<std::size_t>(j)];
        }
      }
    if (!complete) continue;
    // Finer depths whose functions reach u but are not complete around it add their corrections.
    for (int lf = li + 1; lf <= top; ++lf) {
      const Level& F = levels_[static_cast<std::size_t>(lf)];
      EvalPointBasis(F.basis, u, &pb);
      for (int ox = 0; ox < 3; ++ox)
        for (int oy = 0; oy < 3; ++oy) {
          const int x = pb.c[0] - 1 + ox, y = pb.c[1] - 1 + oy;
          const Level::Range row = F.Row(x, y);
          if (row.b == row.e) continue;
          for (int oz = 0; oz < 3; ++oz) {
            const int j = F.FindIn(row, x, y, pb.c[2] - 1 + oz);
            if (j >= 0) v += pb.v[0][ox] * pb.v[1][oy] * pb.v[2][oz] * F.x[static_cast<std::size_t>(j)];
          }
        }
    }
    return v;
  }
  return 0;
}

// Marching cubes. Corners bit 0 = x, 1 = y, 2 = z. Faces with their corners counter-clockwise
// seen from outside the cube, and the neighbour across each.
constexpr int kFaceCorners[6][4] = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4},
                                    {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};
constexpr int kFaceDir[6][3] = {{-1, 0, 0}, {1, 0, 0}, {0, -1, 0}, {0, 1, 0}, {0, 0, -1}, {0, 0, 1}};

inline int LocalEdge(int a, int b) {
  const int lo = std::min(a, b), diff = a ^ b;
  const int axis = diff == 1 ? 0 : (diff == 2 ? 1 : 2);
  return lo * 3 + axis;
}
inline std::uint64_t EdgeKey(int gx, int gy, int gz, int axis) {
  return ((((static_cast<std::uint64_t>(gx) << 20) | static_cast<std::uint64_t>(gy)) << 20 |
           static_cast<std::uint64_t>(gz))
          << 2) |
         static_cast<std::uint64_t>(axis);
}

// Loops of the iso-surface in one cube, as global edge keys; each loop ends with kNoKey. On each
// face, every run of inside corners (counter-clockwise) is cut off by one segment from the edge
// where the run starts to the edge where it ends: a rule that depends on the face's corners only,
// so the two cubes sharing a face agree (watertight) and traverse the segment in opposite
// directions (consistently oriented). Ambiguous faces separate their inside corners.
void CubeLoops(int cx, int cy, int cz, const double v[8], double iso, std::vector<std::uint64_t>* out) {
  bool in[8];
  for (int c = 0; c < 8; ++c) in[c] = v[c] < iso;
  int succ[24];
  std::fill(succ, succ + 24, -1);
  for (const auto& f : kFaceCorners) {
    for (int k = 0; k < 4; ++k) {
      const int nk = (k + 1) & 3;
      if (in[f[k]] || !in[f[nk]]) continue;  // entry: outside -> inside
      int j = nk;
      while (in[f[(j + 1) & 3]]) j = (j + 1) & 3;
      succ[LocalEdge(f[k], f[nk])] = LocalEdge(f[j], f[(j + 1) & 3]);
    }
  }
  bool seen[24] = {};
  for (int e = 0; e < 24; ++e) {
    if (succ[e] < 0 || seen[e]) continue;
    int cur = e;
    while (!seen[cur]) {
      seen[cur] = true;
      const int corner = cur / 3, axis = cur % 3;
      out->push_back(EdgeKey(cx + (corner & 1), cy + ((corner >> 1) & 1), cz + ((corner >> 2) & 1), axis));
      cur = succ[cur];
    }
    out->push_back(kNoKey);
  }
}

// Where chi crosses iso on a finest-depth edge, as a share of the edge from its first corner.
// Every function of every depth is a quadratic polynomial between two neighbouring corners of
// the finest grid (the B-splines' knots are cell boundaries), so chi on the edge is the quadratic
// through its values at the two corners and the midpoint, and its root is exact; linear
// interpolation between the corners instead errs by up to a quarter of the quadratic term.
double EdgeRoot(double va, double vm, double vb, double iso) {
  const double c = va - iso;
  const double b = -3 * va + 4 * vm - vb;
  const double a = 2 * va - 4 * vm + 2 * vb;
  const double linear = vb != va ? (iso - va) / (vb - va) : 0.5;
  if (std::abs(a) <= 1e-12 * (std::abs(b) + std::abs(c))) return std::clamp(linear, 0.0, 1.0);
  const double disc = b * b - 4 * a * c;
  if (disc < 0) return std::clamp(linear, 0.0, 1.0);
  // The numerically stable pair of roots; the one in [0, 1] (the corners differ in sign, so
  // exactly one is, up to rounding).
  const double sq = std::sqrt(disc);
  const double qq = -0.5 * (b + (b >= 0 ? sq : -sq));
  const double r1 = qq / a, r2 = qq != 0 ? c / qq : r1;
  auto dist = [](double t) { return t < 0 ? -t : (t > 1 ? t - 1 : 0.0); };
  return std::clamp(dist(r1) <= dist(r2) ? r1 : r2, 0.0, 1.0);
}

void Solver::Extract(PoissonResult* result) {
  const int n = 1 << depth_;
  const double inv_n = 1.0 / n;
  std::vector<double> values;
  KeyMap corner_index;
  auto corner_key = [](int x, int y, int z) { return PackKey(x, y, z); };
  auto ensure_corners = [&](const std::vector<Key>& cells) {
    std::vector<Key> need;
    for (Key c : cells) {
      int x, y, z;
      UnpackKey(c, &x, &y, &z);
      for (int k = 0; k < 8; ++k) {
        const Key ck = corner_key(x + (k & 1), y + ((k >> 1) & 1), z + ((k >> 2) & 1));
        if (corner_index.Find(ck) < 0) need.push_back(ck);
      }
    }
    std::sort(need.begin(), need.end());
    need.erase(std::unique(need.begin(), need.end()), need.end());
    std::vector<double> vals(need.size());
    core::ParallelFor(0, static_cast<std::int64_t>(need.size()), [&](std::int64_t t) {
      int x, y, z;
      UnpackKey(need[static_cast<std::size_t>(t)], &x, &y, &z);
      vals[static_cast<std::size_t>(t)] = EvaluateAt(Eigen::Vector3d(x, y, z) * inv_n);
    });
    for (std::size_t t = 0; t < need.size(); ++t) {
      corner_index.Insert(need[t], static_cast<std::int32_t>(values.size()));
      values.push_back(vals[t]);
    }
  };
  auto cube_values = [&](Key c, double v[8]) {
    int x, y, z;
    UnpackKey(c, &x, &y, &z);
    for (int k = 0; k < 8; ++k)
      v[k] = values[static_cast<std::size_t>(
          corner_index.Find(corner_key(x + (k & 1), y + ((k >> 1) & 1), z + ((k >> 2) & 1))))];
  };
  const double iso = result->iso_value;
  std::vector<Key> wave;
  for (const auto& s : samples_) {
    int x, y, z;
    SampleCell(s, depth_, depth_, &x, &y, &z);
    wave.push_back(PackKey(x, y, z));
  }
  std::sort(wave.begin(), wave.end());
  wave.erase(std::unique(wave.begin(), wave.end()), wave.end());
  KeyMap visited;
  visited.Reserve(wave.size() * 4);
  for (Key c : wave) visited.Insert(c, 0);
  std::vector<Key> crossing;
  bool first = true;
  while (!wave.empty()) {
    ensure_corners(wave);
    std::vector<Key> next;
    for (Key c : wave) {
      double v[8];
      cube_values(c, v);
      int mask = 0;
      for (int k = 0; k < 8; ++k) mask |= (v[k] < iso ? 1 : 0) << k;
      const bool cross = mask != 0 && mask != 255;
      if (cross) crossing.push_back(c);
      int x, y, z;
      UnpackKey(c, &x, &y, &z);
      for (int f = 0; f < 6; ++f) {
        if (cross) {
          int m = 0;
          for (int k = 0; k < 4; ++k) m |= (mask >> kFaceCorners[f][k]) & 1 ? 1 << k : 0;
          if (m == 0 || m == 15) continue;
        } else if (!first) {
          continue;
        }
        const int nx = x + kFaceDir[f][0], ny = y + kFaceDir[f][1], nz = z + kFaceDir[f][2];
        if (nx < 0 || ny < 0 || nz < 0 || nx >= n || ny >= n || nz >= n) continue;
        const Key nk = PackKey(nx, ny, nz);
        if (visited.Find(nk) >= 0) continue;
        visited.Insert(nk, 0);
        next.push_back(nk);
      }
    }
    first = false;
    wave.swap(next);
  }
  visited = KeyMap();  // what follows holds the mesh: free what it no longer needs
  std::sort(crossing.begin(), crossing.end());
  // Loops per cube in cube order, in parallel chunks.
  constexpr std::int64_t kChunk = 4096;
  const std::int64_t chunks = (static_cast<std::int64_t>(crossing.size()) + kChunk - 1) / kChunk;
  std::vector<std::vector<std::uint64_t>> loops(static_cast<std::size_t>(chunks));
  core::ParallelFor(0, chunks, [&](std::int64_t ch) {
    auto& out = loops[static_cast<std::size_t>(ch)];
    const std::int64_t e = std::min<std::int64_t>(static_cast<std::int64_t>(crossing.size()), (ch + 1) * kChunk);
    for (std::int64_t i = ch * kChunk; i < e; ++i) {
      double v[8];
      cube_values(crossing[static_cast<std::size_t>(i)], v);
      int x, y, z;
      UnpackKey(crossing[static_cast<std::size_t>(i)], &x, &y, &z);
      CubeLoops(x, y, z, v, iso, &out);
    }
  });
  std::vector<Key>().swap(crossing);
  std::vector<std::uint64_t> edges;
  for (const auto& l : loops)
    for (auto e : l)
      if (e != kNoKey) edges.push_back(e);
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  KeyMap edge_index;
  edge_index.BuildFromSorted(edges);
  auto& mesh = result->mesh;
  mesh.vertices.positions.resize(edges.size());
  auto& density = mesh.vertices.AddField("density", io::ScalarType::kFloat32);
  density.values.resize(edges.size());
  core::ParallelFor(0, static_cast<std::int64_t>(edges.size()), [&](std::int64_t t) {
    const std::uint64_t e = edges[static_cast<std::size_t>(t)];
    const int axis = static_cast<int>(e & 3);
    const int gz = static_cast<int>((e >> 2) & 0xFFFFF), gy = static_cast<int>((e >> 22) & 0xFFFFF),
              gx = static_cast<int>((e >> 42) & 0xFFFFF);
    int g1[3] = {gx, gy, gz};
    g1[axis] += 1;
    const double va = values[static_cast<std::size_t>(corner_index.Find(corner_key(gx, gy, gz)))];
    const double vb = values[static_cast<std::size_t>(corner_index.Find(corner_key(g1[0], g1[1], g1[2])))];
    Eigen::Vector3d u(gx, gy, gz);
    Eigen::Vector3d mid = u;
    mid[axis] += 0.5;
    const double vm = EvaluateAt(mid * inv_n);
    u[axis] += EdgeRoot(va, vm, vb, iso);
    u *= inv_n;
    mesh.vertices.positions[static_cast<std::size_t>(t)] = cube_min_ + cube_side_ * u;
    density.values[static_cast<std::size_t>(t)] = DensityAt(u) * density_scale_;
  });
  corner_index = KeyMap();
  std::vector<double>().swap(values);
  std::vector<std::uint64_t>().swap(edges);
  std::size_t triangles = 0;
  for (const auto& l : loops) {
    std::size_t start = 0;
    for (std::size_t i = 0; i < l.size(); ++i) {
      if (l[i] != kNoKey) continue;
      triangles += i - start - 2;
      start = i + 1;
    }
  }
  mesh.faces.reserve(triangles);
  for (const auto& l : loops) {
    std::size_t start = 0;
    for (std::size_t i = 0; i < l.size(); ++i) {
      if (l[i] != kNoKey) continue;
      const int v0 = edge_index.Find(l[start]);
      for (std::size_t k = start + 1; k + 1 < i; ++k) {
        // The loops run counter-clockwise seen from outside (chi > iso): outward faces.
        mesh.faces.emplace_back(v0, edge_index.Find(l[k]), edge_index.Find(l[k + 1]));
      }
      start = i + 1;
    }
  }
}

PoissonResult Solver::Run() {
  using Clock = std::chrono::steady_clock;
  auto seconds = [](Clock::time_point a) {
    return std::chrono::duration<double>(Clock::now() - a).count();
  };
  PoissonResult result;
  auto t0 = Clock::now();
  if (progress_) progress_->Start("octree", 4);
  BuildLevels();
  if (progress_) progress_->Advance();
  EstimateDensity();
  if (progress_) progress_->Advance();
  SplatNormals();
  if (progress_) progress_->Advance();
  Divergence();
  if (progress_) {
    progress_->Advance();
    progress_->Finish();
  }
  result.seconds_setup = seconds(t0);
  t0 = Clock::now();
  if (progress_) progress_->Start("solve", levels_.size());
  for (std::size_t li = 0; li < levels_.size(); ++li) {
    PoissonLevelStats st;
    st.depth = levels_[li].depth;
    st.nodes = levels_[li].size();
    st.splats = levels_[li].splats;
    SolveLevel(static_cast<int>(li), &st);
    result.levels.push_back(st);
    if (progress_) progress_->Advance();
  }
  if (progress_) progress_->Finish();
  // Iso-value: mean of chi over the samples ([poisson] §4.3), summed in a fixed order.
  std::vector<double> at(samples_.size());
  core::ParallelFor(0, static_cast<std::int64_t>(samples_.size()), [&](std::int64_t i) {
    at[static_cast<std::size_t>(i)] = EvaluateAt(samples_[static_cast<std::size_t>(i)].u);
  });
  double sum = 0;
  for (double v : at) sum += v;
  result.iso_value = sum / static_cast<double>(samples_.size());
  result.seconds_solve = seconds(t0);
  t0 = Clock::now();
  if (progress_) progress_->Start("extract", 1);
  Extract(&result);
  if (progress_) {
    progress_->Advance();
    progress_->Finish();
  }
  result.seconds_extract = seconds(t0);
  result.cube_side = cube_side_;
  result.cube_min = cube_min_;
  result.finest_cell = cube_side_ / (1 << depth_);
  result.depth = depth_;
  result.kernel_depth = kernel_depth_;
  result.sample_density_median = median_density_;
  return result;
}

}  // namespace

PoissonResult ReconstructPoisson(const std::vector<Eigen::Vector3d>& points,
                                 const std::vector<Eigen::Vector3f>& normals,
                                 const PoissonOptions& options, core::Progress* progress) {
  std::string why;
  if (!options.Check(&why)) throw UsageError(why);
  Solver solver(points, normals, options, progress);
  return solver.Run();
}

namespace {
// The component root of every vertex, over the faces with keep[f] (every face when keep is
// empty) joined where they share a vertex (union-find); unused vertices are their own roots.
std::vector<std::int32_t> FaceComponents(const io::TriangleMesh& mesh, const std::vector<char>& keep) {
  std::vector<std::int32_t> parent(mesh.vertices.size());
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](std::int32_t a) {
    while (parent[static_cast<std::size_t>(a)] != a) {
      parent[static_cast<std::size_t>(a)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(a)])];
      a = parent[static_cast<std::size_t>(a)];
    }
    return a;
  };
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    if (!keep.empty() && !keep[f]) continue;
    const auto& t = mesh.faces[f];
    const auto a = find(t[0]);
    parent[static_cast<std::size_t>(find(t[1]))] = a;
    parent[static_cast<std::size_t>(find(t[2]))] = a;
  }
  for (std::size_t v = 0; v < parent.size(); ++v) parent[v] = find(static_cast<std::int32_t>(v));
  return parent;
}
}  // namespace

MeshCheck CheckMesh(const io::TriangleMesh& mesh) {
  MeshCheck check;
  struct HalfEdge {
    std::uint64_t key;  // min << 32 | max
    bool forward;       // a < b in the face's order
  };
  std::vector<HalfEdge> half;
  half.reserve(mesh.faces.size() * 3);
  for (const auto& f : mesh.faces) {
    for (int k = 0; k < 3; ++k) {
      const auto a = static_cast<std::uint32_t>(f[k]), b = static_cast<std::uint32_t>(f[(k + 1) % 3]);
      half.push_back({(static_cast<std::uint64_t>(std::min(a, b)) << 32) | std::max(a, b), a < b});
    }
  }
  std::sort(half.begin(), half.end(), [](const HalfEdge& x, const HalfEdge& y) {
    return x.key != y.key ? x.key < y.key : x.forward < y.forward;
  });
  std::size_t edges = 0;
  bool oriented = true;
  for (std::size_t i = 0; i < half.size();) {
    std::size_t j = i;
    while (j < half.size() && half[j].key == half[i].key) ++j;
    ++edges;
    const std::size_t c = j - i;
    if (c == 1) ++check.boundary_edges;
    if (c > 2) ++check.nonmanifold_edges;
    if (c == 2 && half[i].forward == half[i + 1].forward) oriented = false;
    i = j;
  }
  // Vertex fans: the link edges (next -> prev) around each vertex must form one cycle.
  std::vector<std::array<std::int32_t, 3>> link;  // vertex, from, to
  link.reserve(mesh.faces.size() * 3);
  for (const auto& f : mesh.faces)
    for (int k = 0; k < 3; ++k) link.push_back({f[k], f[(k + 1) % 3], f[(k + 2) % 3]});
  std::sort(link.begin(), link.end());
  bool fans = true;
  for (std::size_t i = 0; i < link.size() && fans;) {
    std::size_t j = i;
    while (j < link.size() && link[j][0] == link[i][0]) ++j;
    // Follow from -> to inside [i, j).
    std::size_t steps = 0;
    std::int32_t cur = link[i][1];
    const std::int32_t start = cur;
    do {
      auto it = std::lower_bound(link.begin() + static_cast<std::ptrdiff_t>(i),
                                 link.begin() + static_cast<std::ptrdiff_t>(j),
                                 std::array<std::int32_t, 3>{link[i][0], cur, std::numeric_limits<std::int32_t>::min()});
      if (it == link.begin() + static_cast<std::ptrdiff_t>(j) || (*it)[1] != cur) break;  // open fan
      cur = (*it)[2];
      ++steps;
    } while (cur != start && steps <= j - i);
    if (steps != j - i && check.boundary_edges == 0) fans = false;
    if (steps > j - i) fans = false;
    i = j;
  }
  check.manifold = check.nonmanifold_edges == 0 && oriented && fans;
  check.watertight = check.boundary_edges == 0 && check.nonmanifold_edges == 0;
  check.euler_characteristic = static_cast<std::int64_t>(mesh.vertices.size()) -
                               static_cast<std::int64_t>(edges) +
                               static_cast<std::int64_t>(mesh.faces.size());
  // Components: faces sharing a vertex.
  const std::vector<std::int32_t> root = FaceComponents(mesh, {});
  std::vector<char> used(mesh.vertices.size(), 0);
  for (const auto& f : mesh.faces)
    for (int k = 0; k < 3; ++k) used[static_cast<std::size_t>(f[k])] = 1;
  for (std::size_t v = 0; v < root.size(); ++v)
    if (used[v] && root[v] == static_cast<std::int32_t>(v)) ++check.components;
  return check;
}

TrimStats TrimMesh(const TrimOptions& options, io::TriangleMesh* mesh) {
  TrimStats stats;
  const io::ScalarField* density = mesh->vertices.FindField("density");
  std::vector<char> keep(mesh->faces.size(), 1);
  if (options.min_density > 0) {
    if (!density) throw Error("trimming needs a per-vertex `density` field");
    for (std::size_t f = 0; f < mesh->faces.size(); ++f) {
      for (int k = 0; k < 3; ++k)
        if (density->values[static_cast<std::size_t>(mesh->faces[f][k])] < options.min_density) keep[f] = 0;
      if (!keep[f]) ++stats.faces_removed_density;
    }
  }
  // Components of the kept faces (sharing an edge or a vertex) and their areas.
  const auto& P = mesh->vertices.positions;
  const std::vector<std::int32_t> root = FaceComponents(*mesh, keep);
  auto find = [&](std::int32_t a) { return root[static_cast<std::size_t>(a)]; };
  std::vector<double> area(P.size(), 0.0);
  for (std::size_t f = 0; f < mesh->faces.size(); ++f) {
    if (!keep[f]) continue;
    const auto& t = mesh->faces[f];
    area[static_cast<std::size_t>(find(t[0]))] +=
        0.5 * (P[static_cast<std::size_t>(t[1])] - P[static_cast<std::size_t>(t[0])])
                  .cross(P[static_cast<std::size_t>(t[2])] - P[static_cast<std::size_t>(t[0])])
                  .norm();
  }
  const double largest = area.empty() ? 0.0 : *std::max_element(area.begin(), area.end());
  if (options.min_island_ratio > 0) {
    for (std::size_t f = 0; f < mesh->faces.size(); ++f) {
      if (!keep[f]) continue;
      if (area[static_cast<std::size_t>(find(mesh->faces[f][0]))] < options.min_island_ratio * largest) {
        keep[f] = 0;
        ++stats.faces_removed_islands;
      }
    }
  }
  std::vector<char> root_kept(P.size(), 0);
  for (std::size_t f = 0; f < mesh->faces.size(); ++f)
    if (keep[f]) root_kept[static_cast<std::size_t>(find(mesh->faces[f][0]))] = 1;
  for (char c : root_kept) stats.components_kept += c != 0;
  // Compact.
  std::vector<std::int32_t> remap(P.size(), -1);
  for (std::size_t f = 0; f < mesh->faces.size(); ++f)
    if (keep[f])
      for (int k = 0; k < 3; ++k) remap[static_cast<std::size_t>(mesh->faces[f][k])] = 0;
  io::PointCloud out;
  out.origin = mesh->vertices.origin;
  out.coordinate_type = mesh->vertices.coordinate_type;
  for (const auto& fld : mesh->vertices.fields) out.fields.push_back({fld.name, fld.type, {}});
  std::int32_t next = 0;
  for (std::size_t v = 0; v < P.size(); ++v) {
    if (remap[v] < 0) continue;
    remap[v] = next++;
    out.positions.push_back(P[v]);
    if (mesh->vertices.has_normals()) out.normals.push_back(mesh->vertices.normals[v]);
    if (mesh->vertices.has_colors()) out.colors.push_back(mesh->vertices.colors[v]);
    for (std::size_t k = 0; k < out.fields.size(); ++k) out.fields[k].values.push_back(mesh->vertices.fields[k].values[v]);
  }
  std::vector<Eigen::Vector3i> faces;
  std::vector<io::ScalarField> ff;
  for (const auto& fld : mesh->face_fields) ff.push_back({fld.name, fld.type, {}});
  for (std::size_t f = 0; f < mesh->faces.size(); ++f) {
    if (!keep[f]) continue;
    const auto& t = mesh->faces[f];
    faces.emplace_back(remap[static_cast<std::size_t>(t[0])], remap[static_cast<std::size_t>(t[1])],
                       remap[static_cast<std::size_t>(t[2])]);
    for (std::size_t k = 0; k < ff.size(); ++k) ff[k].values.push_back(mesh->face_fields[k].values[f]);
  }
  mesh->vertices = std::move(out);
  mesh->faces = std::move(faces);
  mesh->face_fields = std::move(ff);
  return stats;
}

}  // namespace tk::surface
