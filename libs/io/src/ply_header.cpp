#include "ply_header.hpp"

#include <algorithm>
#include <charconv>
#include <string_view>

#include "byte_order.hpp"
#include "text_number.hpp"

namespace tk::io::detail {
namespace {

constexpr std::size_t kMaxHeaderBytes = std::size_t{1} << 20;

std::vector<std::string_view> Words(std::string_view line) {
  std::vector<std::string_view> words;
  std::string_view token;
  while (NextToken(&line, &token)) words.push_back(token);
  return words;
}

}  // namespace

bool ParsePlyTypeName(const std::string& name, ScalarType* type) {
  static const std::pair<const char*, ScalarType> kNames[] = {
      {"char", ScalarType::kInt8},      {"int8", ScalarType::kInt8},
      {"uchar", ScalarType::kUInt8},    {"uint8", ScalarType::kUInt8},
      {"short", ScalarType::kInt16},    {"int16", ScalarType::kInt16},
      {"ushort", ScalarType::kUInt16},  {"uint16", ScalarType::kUInt16},
      {"int", ScalarType::kInt32},      {"int32", ScalarType::kInt32},
      {"uint", ScalarType::kUInt32},    {"uint32", ScalarType::kUInt32},
      {"float", ScalarType::kFloat32},  {"float32", ScalarType::kFloat32},
      {"double", ScalarType::kFloat64}, {"float64", ScalarType::kFloat64},
  };
  for (const auto& [n, t] : kNames) {
    if (name == n) {
      *type = t;
      return true;
    }
  }
  return false;
}

PlyHeader ReadPlyHeader(const InputFile& file) {
  if (file.size() == 0) file.Fail("empty file (expected a PLY header)");
  std::string text(std::min<std::uint64_t>(file.size(), kMaxHeaderBytes), '\0');
  text.resize(file.ReadAt(0, text.data(), text.size()));
  if (text.compare(0, 3, "ply") != 0 || (text.size() > 3 && text[3] != '\n' && text[3] != '\r')) {
    file.Fail("not a PLY file (it does not start with \"ply\")");
  }
  PlyHeader header;
  bool have_format = false;
  std::size_t pos = 0;
  int line_no = 0;
  auto fail = [&](const std::string& message) {
    file.Fail("PLY header line " + std::to_string(line_no) + ": " + message);
  };
  for (;;) {
    const std::size_t nl = text.find('\n', pos);
    if (nl == std::string::npos) {
      if (text.size() >= kMaxHeaderBytes) {
        file.Fail("no end_header in the first " + std::to_string(kMaxHeaderBytes) + " bytes");
      }
      file.Fail("truncated PLY header (no end_header line)");
    }
    std::string_view line(text.data() + pos, nl - pos);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    pos = nl + 1;
    ++line_no;
    if (line_no == 1) continue;  // "ply"
    const auto words = Words(line);
    if (words.empty()) continue;
    const std::string_view key = words[0];
    if (key == "end_header") {
      if (!have_format) fail("end_header before a format line");
      header.body_offset = pos;
      header.lines = line_no;
      break;
    }
    if (key == "comment" || key == "obj_info") {
      const auto start = line.find(key) + key.size();
      std::string_view rest = line.substr(std::min(line.size(), start));
      while (!rest.empty() && (rest.front() == ' ' || rest.front() == '\t')) rest.remove_prefix(1);
      while (!rest.empty() && (rest.back() == ' ' || rest.back() == '\t')) rest.remove_suffix(1);
      if (key == "comment" && !rest.empty()) header.comments.emplace_back(rest);
      continue;
    }
    if (key == "format") {
      if (words.size() != 3) fail("expected 'format <encoding> 1.0'");
      if (words[1] == "ascii") {
        header.encoding = PlyEncoding::kAscii;
      } else if (words[1] == "binary_little_endian") {
        header.encoding = PlyEncoding::kBinaryLittleEndian;
      } else if (words[1] == "binary_big_endian") {
        header.encoding = PlyEncoding::kBinaryBigEndian;
      } else {
        fail("unknown format '" + std::string(words[1]) + "'");
      }
      if (words[2] != "1.0" && words[2] != "1") {
        fail("unsupported PLY version '" + std::string(words[2]) + "'");
      }
      have_format = true;
      continue;
    }
    if (key == "element") {
      if (words.size() != 3) fail("expected 'element <name> <count>'");
      PlyElement element;
      element.name = std::string(words[1]);
      element.line = line_no;
      const auto r =
          std::from_chars(words[2].data(), words[2].data() + words[2].size(), element.count);
      if (r.ec != std::errc() || r.ptr != words[2].data() + words[2].size()) {
        fail("bad element count '" + std::string(words[2]) + "'");
      }
      header.elements.push_back(std::move(element));
      continue;
    }
    if (key == "property") {
      if (header.elements.empty()) fail("property before any element");
      PlyProperty property;
      const bool is_list = words.size() >= 2 && words[1] == "list";
      if (is_list ? words.size() != 5 : words.size() != 3) {
        fail(is_list ? "expected 'property list <count type> <item type> <name>'"
                     : "expected 'property <type> <name>'");
      }
      const std::string type_name(words[is_list ? 3 : 1]);
      if (!ParsePlyTypeName(type_name, &property.type)) {
        fail("unknown property type '" + type_name + "'");
      }
      if (is_list) {
        const std::string count_name(words[2]);
        if (!ParsePlyTypeName(count_name, &property.count_type) ||
            !IsIntegerType(property.count_type)) {
          fail("bad list count type '" + count_name + "'");
        }
      }
      property.is_list = is_list;
      property.name = std::string(words.back());
      header.elements.back().properties.push_back(std::move(property));
      continue;
    }
    fail("unexpected '" + std::string(key) + "'");
  }
  for (auto& e : header.elements) {
    std::size_t bytes = 0;
    for (const auto& p : e.properties) {
      if (p.is_list) {
        bytes = 0;
        break;
      }
      bytes += ScalarTypeSize(p.type);
    }
    e.fixed_bytes = bytes;
  }
  return header;
}

}  // namespace tk::io::detail
