// Parsing a PLY header. Private to tk_io.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "input_file.hpp"
#include "tk/io/ply.hpp"

namespace tk::io::detail {

struct PlyProperty {
  std::string name;
  ScalarType type = ScalarType::kFloat32;  // item type for lists
  bool is_list = false;
  ScalarType count_type = ScalarType::kUInt8;  // lists only
};

struct PlyElement {
  std::string name;
  std::uint64_t count = 0;
  std::vector<PlyProperty> properties;
  std::size_t fixed_bytes = 0;  // binary record size; 0 when the element has a list
  int line = 0;                 // header line of "element ..."
};

struct PlyHeader {
  PlyEncoding encoding = PlyEncoding::kBinaryLittleEndian;
  std::vector<PlyElement> elements;
  std::vector<std::string> comments;
  std::uint64_t body_offset = 0;
  int lines = 0;  // header lines, for ascii line numbers
};

// PLY type names: char uchar short ushort int uint float double and int8 uint8 int16 uint16
// int32 uint32 float32 float64.
bool ParsePlyTypeName(const std::string& name, ScalarType* type);

// Throws tk::Error naming the file and the header line for every problem (empty file, no "ply"
// magic, unknown format or type, property outside an element, no end_header).
PlyHeader ReadPlyHeader(const InputFile& file);

}  // namespace tk::io::detail
