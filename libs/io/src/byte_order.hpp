// Byte-order aware loads and stores of the PointCloud scalar types, shared by every binary format
// (PLY, LAS, PCD). Private to tk_io.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <type_traits>

#include "tk/io/point_cloud.hpp"

namespace tk::io::detail {

enum class ByteOrder : std::uint8_t { kLittle, kBig };

#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
inline constexpr ByteOrder kHostOrder = ByteOrder::kBig;
#else
inline constexpr ByteOrder kHostOrder = ByteOrder::kLittle;
#endif

template <typename T>
inline T ByteSwap(T value) {
  static_assert(std::is_trivially_copyable_v<T>);
  if constexpr (sizeof(T) == 2) {
    std::uint16_t u;
    std::memcpy(&u, &value, 2);
    u = __builtin_bswap16(u);
    std::memcpy(&value, &u, 2);
  } else if constexpr (sizeof(T) == 4) {
    std::uint32_t u;
    std::memcpy(&u, &value, 4);
    u = __builtin_bswap32(u);
    std::memcpy(&value, &u, 4);
  } else if constexpr (sizeof(T) == 8) {
    std::uint64_t u;
    std::memcpy(&u, &value, 8);
    u = __builtin_bswap64(u);
    std::memcpy(&value, &u, 8);
  } else {
    static_assert(sizeof(T) == 1, "unsupported size");
  }
  return value;
}

template <typename T>
inline T Load(const unsigned char* p, ByteOrder order = ByteOrder::kLittle) {
  T value;
  std::memcpy(&value, p, sizeof(T));
  if constexpr (sizeof(T) > 1) {
    if (order != kHostOrder) value = ByteSwap(value);
  }
  return value;
}

template <typename T>
inline void Store(unsigned char* p, T value, ByteOrder order = ByteOrder::kLittle) {
  if constexpr (sizeof(T) > 1) {
    if (order != kHostOrder) value = ByteSwap(value);
  }
  std::memcpy(p, &value, sizeof(T));
}

// Calls f(T{}) with the C++ type of `type`.
template <typename F>
inline decltype(auto) VisitScalarType(ScalarType type, F&& f) {
  switch (type) {
    case ScalarType::kInt8:
      return f(std::int8_t{});
    case ScalarType::kUInt8:
      return f(std::uint8_t{});
    case ScalarType::kInt16:
      return f(std::int16_t{});
    case ScalarType::kUInt16:
      return f(std::uint16_t{});
    case ScalarType::kInt32:
      return f(std::int32_t{});
    case ScalarType::kUInt32:
      return f(std::uint32_t{});
    case ScalarType::kFloat32:
      return f(float{});
    case ScalarType::kFloat64:
      break;
  }
  return f(double{});
}

inline double LoadScalar(const unsigned char* p, ScalarType type, ByteOrder order) {
  return VisitScalarType(
      type, [&](auto tag) { return static_cast<double>(Load<decltype(tag)>(p, order)); });
}

inline bool IsIntegerType(ScalarType type) {
  return type != ScalarType::kFloat32 && type != ScalarType::kFloat64;
}

// Whether `value` is representable in `type` after rounding to the nearest integer (integer
// types) or at all (float: finite values within float range, and NaN/Inf are kept as such).
inline bool FitsScalarType(double value, ScalarType type) {
  return VisitScalarType(type, [&](auto tag) {
    using T = decltype(tag);
    if constexpr (std::is_floating_point_v<T>) {
      return !std::isfinite(value) ||
             std::fabs(value) <= static_cast<double>(std::numeric_limits<T>::max());
    } else {
      if (!std::isfinite(value)) return false;
      const double r = std::nearbyint(value);
      return r >= static_cast<double>(std::numeric_limits<T>::min()) &&
             r <= static_cast<double>(std::numeric_limits<T>::max());
    }
  });
}

// Stores `value` as `type`; integers are rounded to nearest. The caller checks FitsScalarType.
inline void StoreScalar(unsigned char* p, ScalarType type, double value, ByteOrder order) {
  VisitScalarType(type, [&](auto tag) {
    using T = decltype(tag);
    if constexpr (std::is_floating_point_v<T>) {
      Store<T>(p, static_cast<T>(value), order);
    } else {
      Store<T>(p, static_cast<T>(std::nearbyint(value)), order);
    }
  });
}

}  // namespace tk::io::detail
