// Locale-independent number formatting and parsing for the text formats (ascii PLY, PCD, XYZ).
// Private to tk_io.
#pragma once

#include <charconv>
#include <cmath>
#include <cstdint>
#include <string_view>

#include "tk/io/point_cloud.hpp"

namespace tk::io::detail {

// Longest text FormatScalar writes.
inline constexpr std::size_t kMaxNumberChars = 32;

// Writes `value` as `type` would store it: integers as integers (rounded), float with the
// shortest text that reads back to the same float, double likewise. Returns the end pointer.
inline char* FormatScalar(char* p, double value, ScalarType type) {
  char* const end = p + kMaxNumberChars;
  std::to_chars_result r{};
  switch (type) {
    case ScalarType::kFloat32:
      r = std::to_chars(p, end, static_cast<float>(value));
      break;
    case ScalarType::kFloat64:
      r = std::to_chars(p, end, value);
      break;
    case ScalarType::kUInt32:
      r = std::to_chars(p, end, static_cast<std::uint64_t>(std::nearbyint(value)));
      break;
    default:
      r = std::to_chars(p, end, static_cast<std::int64_t>(std::nearbyint(value)));
      break;
  }
  return r.ptr;
}

// Parses a whole token as a double (also "nan", "inf"); false on any trailing garbage.
inline bool ParseDouble(std::string_view token, double* value) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  const auto r = std::from_chars(token.data(), token.data() + token.size(), *value);
  return r.ec == std::errc() && r.ptr == token.data() + token.size();
}

// Parses a token stored as `type`: float tokens are parsed as float (so the shortest float text
// gives back the very same float), everything else as double.
inline bool ParseStored(std::string_view token, ScalarType type, double* value) {
  if (type != ScalarType::kFloat32) return ParseDouble(token, value);
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  float f = 0;
  const auto r = std::from_chars(token.data(), token.data() + token.size(), f);
  if (r.ec == std::errc::result_out_of_range) return ParseDouble(token, value);  // denormal/huge
  *value = f;
  return r.ec == std::errc() && r.ptr == token.data() + token.size();
}

// Splits off the next token separated by any of `delims` (runs of spaces/tabs collapse when
// `collapse`); returns false when nothing is left.
inline bool NextToken(std::string_view* rest, std::string_view* token,
                      std::string_view delims = " \t", bool collapse = true) {
  std::string_view s = *rest;
  if (collapse) {
    const auto start = s.find_first_not_of(delims);
    if (start == std::string_view::npos) {
      *rest = {};
      return false;
    }
    s.remove_prefix(start);
  } else if (s.empty()) {
    return false;
  }
  const auto stop = s.find_first_of(delims);
  *token = s.substr(0, stop);
  *rest = stop == std::string_view::npos ? std::string_view() : s.substr(stop + 1);
  if (!collapse && stop == std::string_view::npos && token->empty()) return false;
  return true;
}

}  // namespace tk::io::detail
