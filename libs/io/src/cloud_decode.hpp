// Decoding fixed-stride binary records into a PointCloud column by column, shared by the PLY and
// PCD readers, and the origin rule every reader of large coordinates applies. Private to tk_io.
#pragma once

#include <sys/mman.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#include "byte_order.hpp"
#include "input_file.hpp"
#include "tk/io/ply.hpp"
#include "tk/io/point_cloud.hpp"

namespace tk::io::detail {

// Where one stored property goes.
enum class Target : std::uint8_t { kSkip, kPosition, kNormal, kColor, kField, kFaceIndices };

struct Binding {
  Target target = Target::kSkip;
  int index = 0;  // axis, channel or field index
};

template <typename T, bool kSwap, typename D>
void DecodeColumn(const unsigned char* src, std::size_t stride, std::size_t n, D* dst,
                  std::size_t dst_stride) {
  for (std::size_t i = 0; i < n; ++i) {
    T v;
    std::memcpy(&v, src + i * stride, sizeof(T));
    if constexpr (kSwap) v = ByteSwap(v);
    dst[i * dst_stride] = static_cast<D>(v);
  }
}

template <typename D>
void DecodeInto(ScalarType type, bool swap, const unsigned char* src, std::size_t stride,
                std::size_t n, D* dst, std::size_t dst_stride) {
  VisitScalarType(type, [&](auto tag) {
    using T = decltype(tag);
    if (swap) {
      DecodeColumn<T, true>(src, stride, n, dst, dst_stride);
    } else {
      DecodeColumn<T, false>(src, stride, n, dst, dst_stride);
    }
  });
}

// Decodes `n` values of one property (stored as `type`, `stride` bytes apart from `src`) into
// points [begin, begin + n) of `cloud`, wherever the binding says.
inline void DecodeBound(const Binding& b, ScalarType type, bool swap, const unsigned char* src,
                        std::size_t stride, std::size_t n, std::size_t begin, PointCloud* cloud) {
  switch (b.target) {
    case Target::kPosition:
      DecodeInto(type, swap, src, stride, n, cloud->positions[begin].data() + b.index, 3);
      break;
    case Target::kNormal:
      DecodeInto(type, swap, src, stride, n, cloud->normals[begin].data() + b.index, 3);
      break;
    case Target::kColor:
      DecodeInto(type, swap, src, stride, n, cloud->colors[begin].data() + b.index, 3);
      break;
    case Target::kField:
      DecodeInto(type, swap, src, stride, n, cloud->fields[b.index].values.data() + begin, 1);
      break;
    case Target::kSkip:
    case Target::kFaceIndices:
      break;
  }
}

// Sizes `v` to `n` elements, first asking the kernel for transparent huge pages on the new
// storage (THP is often in "madvise" mode): a reader's output arrays are written once, and with
// 4 KiB pages the page faults cost more than decoding (10 M points: ~100 k faults).
template <typename V>
void ResizeForOutput(V* v, std::size_t n) {
  v->reserve(n);
#ifdef MADV_HUGEPAGE
  constexpr std::size_t kHuge = std::size_t{2} << 20;
  const std::size_t bytes = n * sizeof(typename V::value_type);
  if (bytes >= 2 * kHuge) {
    const auto begin = reinterpret_cast<std::uintptr_t>(v->data());
    const std::uintptr_t page = 4096;
    const std::uintptr_t start = (begin + page - 1) & ~(page - 1);
    const std::uintptr_t end = (begin + bytes) & ~(page - 1);
    if (end > start) ::madvise(reinterpret_cast<void*>(start), end - start, MADV_HUGEPAGE);
  }
#endif
  v->resize(n);
}

// Column passes over a large read block would each stream it from memory again; slices of this
// size stay in the L2 cache for all the passes.
inline constexpr std::size_t kDecodeSliceBytes = std::size_t{128} << 10;

// Calls decode(records, count, first_point) for consecutive slices of the `k` records of `stride`
// bytes at `block`, whose first record is point `begin`.
template <typename F>
void ForEachSlice(const unsigned char* block, std::size_t stride, std::size_t k, std::size_t begin,
                  F&& decode) {
  const std::size_t per_slice = std::max<std::size_t>(1, kDecodeSliceBytes / stride);
  for (std::size_t at = 0; at < k; at += per_slice) {
    decode(block + at * stride, std::min(per_slice, k - at), begin + at);
  }
}

// Throws "<file>: point i has a NaN or infinite coordinate" for the first such point in
// [begin, begin + n). `what` names the element ("vertex", "point").
// `index_base`: the file index of cloud point 0 (a chunk of a streamed read starts later).
inline void CheckFinite(const PointCloud& cloud, std::size_t begin, std::size_t n,
                        const InputFile& file, const char* what, std::uint64_t index_base = 0) {
  const double* v = cloud.positions[begin].data();
  bool ok = true;
  for (std::size_t i = 0; i < 3 * n; ++i)
    ok &= std::fabs(v[i]) <= std::numeric_limits<double>::max();
  if (ok) return;
  for (std::size_t i = begin; i < begin + n; ++i) {
    if (!cloud.positions[i].allFinite()) {
      file.Fail(std::string(what) + " " + std::to_string(index_base + i) +
                " has a NaN or infinite coordinate");
    }
  }
}

// When the first point has a coordinate of magnitude >= 1e5, moves the origin to that point rounded
// to whole metres (exact in double: the global coordinates do not change).
inline void ShiftOriginToFirstPoint(PointCloud* cloud) {
  if (cloud->empty()) return;
  const Eigen::Vector3d first = cloud->origin + cloud->positions.front();
  if (first.cwiseAbs().maxCoeff() < kDoubleCoordinatesFrom) return;
  const Eigen::Vector3d origin(std::round(first.x()), std::round(first.y()), std::round(first.z()));
  const Eigen::Vector3d shift = origin - cloud->origin;
  for (auto& p : cloud->positions) p -= shift;
  cloud->origin = origin;
}

// One origin for every chunk of a streamed read: the first chunk's (ShiftOriginToFirstPoint), to
// which the later chunks, read about a zero origin, are moved.
class ChunkOrigin {
 public:
  void Apply(PointCloud* chunk) {
    if (first_) {
      ShiftOriginToFirstPoint(chunk);
      origin_ = chunk->origin;
      first_ = false;
    } else if (origin_ != Eigen::Vector3d::Zero()) {
      for (auto& p : chunk->positions) p -= origin_;
      chunk->origin = origin_;
    }
  }

 private:
  bool first_ = true;
  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();
};

}  // namespace tk::io::detail
