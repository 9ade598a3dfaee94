// PCD reading (pcd.hpp): header, then ascii lines, binary records (column by column per block) or
// an LZF-compressed block of columns.
#include <algorithm>
#include <charconv>
#include <cstring>
#include <functional>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "cloud_decode.hpp"
#include "cloud_memory.hpp"
#include "input_file.hpp"
#include "lzf.hpp"
#include "text_number.hpp"
#include "tk/core/error.hpp"
#include "tk/io/pcd.hpp"

namespace tk::io {
namespace {

using detail::Binding;
using detail::BlockReader;
using detail::InputFile;
using detail::Target;

constexpr std::size_t kMaxHeaderBytes = std::size_t{1} << 16;
constexpr std::size_t kMaxCount = 1 << 16;  // components of one field (FPFH has 33)
// LZF expands at most 264 bytes from a 3-byte back reference: a declared size beyond this ratio
// cannot come from the compressed bytes that are there.
constexpr std::uint64_t kMaxLzfRatio = 90;

enum class PcdData { kAscii, kBinary, kCompressed };

struct PcdField {
  std::string name;
  char kind = 'F';  // I U F
  std::size_t size = 4;
  std::size_t count = 1;
  ScalarType type = ScalarType::kFloat32;
  std::size_t offset = 0;     // in a binary record
  bool wide_integer = false;  // I8/U8: read as double
};

struct PcdHeader {
  std::vector<PcdField> fields;
  std::uint64_t points = 0;
  PcdData data = PcdData::kAscii;
  std::uint64_t body_offset = 0;
  std::size_t record_bytes = 0;
  int lines = 0;
};

bool TypeOf(char kind, std::size_t size, ScalarType* type, bool* wide) {
  *wide = false;
  if (kind == 'F') {
    if (size == 4) *type = ScalarType::kFloat32;
    if (size == 8) *type = ScalarType::kFloat64;
    return size == 4 || size == 8;
  }
  if (kind != 'I' && kind != 'U') return false;
  const bool s = kind == 'I';
  switch (size) {
    case 1:
      *type = s ? ScalarType::kInt8 : ScalarType::kUInt8;
      return true;
    case 2:
      *type = s ? ScalarType::kInt16 : ScalarType::kUInt16;
      return true;
    case 4:
      *type = s ? ScalarType::kInt32 : ScalarType::kUInt32;
      return true;
    case 8:
      *type = ScalarType::kFloat64;
      *wide = true;
      return true;
    default:
      return false;
  }
}

PcdHeader ReadHeader(const InputFile& file) {
  if (file.size() == 0) file.Fail("empty file (expected a PCD header)");
  std::string text(std::min<std::uint64_t>(file.size(), kMaxHeaderBytes), '\0');
  text.resize(file.ReadAt(0, text.data(), text.size()));
  PcdHeader h;
  std::vector<std::string> names;
  std::vector<std::string_view> words;
  std::vector<std::size_t> sizes, counts;
  std::string kinds;
  bool have_points = false, have_data = false;
  std::uint64_t width = 0, height = 1;
  std::size_t pos = 0;
  int line_no = 0;
  auto fail = [&](const std::string& m) {
    file.Fail("PCD header line " + std::to_string(line_no) + ": " + m);
  };
  auto number = [&](std::string_view w, auto* out) {
    const auto r = std::from_chars(w.data(), w.data() + w.size(), *out);
    if (r.ec != std::errc() || r.ptr != w.data() + w.size()) {
      fail("bad number '" + std::string(w) + "'");
    }
  };
  while (!have_data) {
    const std::size_t nl = text.find('\n', pos);
    if (nl == std::string::npos) {
      if (line_no == 0 && text.find("FIELDS") == std::string::npos) {
        file.Fail("not a PCD file (no FIELDS line)");
      }
      file.Fail("truncated PCD header (no DATA line in the first " + std::to_string(text.size()) +
                " bytes)");
    }
    std::string_view line(text.data() + pos, nl - pos);
    pos = nl + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    words.clear();
    std::string_view rest = line, token;
    while (detail::NextToken(&rest, &token)) words.push_back(token);
    if (words.empty() || words[0].front() == '#') continue;
    const std::string_view key = words[0];
    const std::size_t args = words.size() - 1;
    if (key == "VERSION" || key == "VIEWPOINT") continue;
    if (key == "FIELDS" || key == "COLUMNS") {
      for (std::size_t i = 1; i < words.size(); ++i) names.emplace_back(words[i]);
    } else if (key == "SIZE") {
      sizes.resize(args);
      for (std::size_t i = 0; i < args; ++i) number(words[i + 1], &sizes[i]);
    } else if (key == "TYPE") {
      for (std::size_t i = 1; i < words.size(); ++i) {
        if (words[i].size() != 1) fail("bad TYPE '" + std::string(words[i]) + "'");
        kinds += words[i][0];
      }
    } else if (key == "COUNT") {
      counts.resize(args);
      for (std::size_t i = 0; i < args; ++i) number(words[i + 1], &counts[i]);
    } else if (key == "WIDTH" && args == 1) {
      number(words[1], &width);
    } else if (key == "HEIGHT" && args == 1) {
      number(words[1], &height);
    } else if (key == "POINTS" && args == 1) {
      number(words[1], &h.points);
      have_points = true;
    } else if (key == "DATA" && args == 1) {
      if (words[1] == "ascii") {
        h.data = PcdData::kAscii;
      } else if (words[1] == "binary") {
        h.data = PcdData::kBinary;
      } else if (words[1] == "binary_compressed") {
        h.data = PcdData::kCompressed;
      } else {
        fail("unknown DATA '" + std::string(words[1]) + "'");
      }
      have_data = true;
    } else {
      if (line_no == 1) file.Fail("not a PCD file (it starts with '" + std::string(key) + "')");
      fail("unexpected '" + std::string(line.substr(0, 40)) + "'");
    }
  }
  h.body_offset = pos;
  h.lines = line_no;
  if (names.empty()) fail("no FIELDS before DATA");
  if (sizes.size() != names.size() || kinds.size() != names.size()) {
    fail("FIELDS, SIZE and TYPE list " + std::to_string(names.size()) + ", " +
         std::to_string(sizes.size()) + " and " + std::to_string(kinds.size()) + " entries");
  }
  if (counts.empty()) counts.assign(names.size(), 1);
  if (counts.size() != names.size()) fail("COUNT does not list one entry per field");
  if (!have_points) {
    if (height != 0 && width > std::numeric_limits<std::uint64_t>::max() / height) {
      fail("WIDTH * HEIGHT overflows");
    }
    h.points = width * height;
  }
  for (std::size_t i = 0; i < names.size(); ++i) {
    PcdField f;
    f.name = names[i];
    f.kind = kinds[i];
    f.size = sizes[i];
    f.count = counts[i];
    if (!TypeOf(f.kind, f.size, &f.type, &f.wide_integer)) {
      fail("field '" + f.name + "' has an unsupported TYPE " + std::string(1, f.kind) + " SIZE " +
           std::to_string(f.size));
    }
    if (f.count == 0 || f.count > kMaxCount) {
      fail("field '" + f.name + "' has COUNT " + std::to_string(f.count));
    }
    f.offset = h.record_bytes;
    h.record_bytes += f.size * f.count;
    h.fields.push_back(f);
  }
  return h;
}

// One stored value of a record and where it goes.
struct Component {
  Binding binding;
  const PcdField* field = nullptr;
  std::size_t index = 0;  // within the field (COUNT > 1)
  bool rgb = false;
};

// Binds the header's fields to a cloud of `n` points. `preflight`: check first that the whole
// cloud fits in the memory available (a chunked read checks nothing: its chunks are small).
std::vector<Component> Bind(const PcdHeader& h, std::size_t n, PointCloud* cloud,
                            const InputFile& file, bool preflight) {
  std::vector<Component> comps;
  auto find = [&](const char* name) -> const PcdField* {
    for (const auto& f : h.fields) {
      if (f.name == name && f.count == 1) return &f;
    }
    return nullptr;
  };
  const PcdField* xyz[3] = {find("x"), find("y"), find("z")};
  if (!xyz[0] || !xyz[1] || !xyz[2]) file.Fail("the PCD file has no x, y and z fields");
  const PcdField* nrm[3] = {find("normal_x"), find("normal_y"), find("normal_z")};
  const bool normals = nrm[0] && nrm[1] && nrm[2];
  const PcdField* rgb = find("rgb");
  if (!rgb) rgb = find("rgba");
  if (rgb && rgb->size != 4) rgb = nullptr;
  if (preflight) {
    std::uint64_t fields = 0;  // every component not bound to x y z, normals or rgb (at most)
    for (const auto& f : h.fields) fields += f.name == "_" ? 0 : f.count;
    fields -= 3 + (normals ? 3 : 0) + (rgb ? 1 : 0);
    // A compressed body is held unpacked beside the cloud.
    const std::uint64_t scratch = h.data == PcdData::kCompressed ? h.record_bytes : 0;
    detail::CheckCloudMemory(file, h.points,
                             detail::CloudBytes(h.points, fields, normals, rgb != nullptr, scratch));
  }
  cloud->positions.resize(n);
  cloud->coordinate_type =
      xyz[0]->type == ScalarType::kFloat64 ? ScalarType::kFloat64 : ScalarType::kFloat32;
  if (normals) cloud->normals.resize(n);
  if (rgb) cloud->colors.resize(n);
  for (const auto& f : h.fields) {
    for (std::size_t k = 0; k < f.count; ++k) {
      Component c;
      c.field = &f;
      c.index = k;
      for (int a = 0; a < 3; ++a) {
        if (&f == xyz[a]) c.binding = Binding{Target::kPosition, a};
        if (normals && &f == nrm[a]) c.binding = Binding{Target::kNormal, a};
      }
      if (&f == rgb) c.rgb = true;
      if (c.binding.target == Target::kSkip && !c.rgb && f.name != "_") {
        const std::string name = f.count == 1 ? f.name : f.name + "_" + std::to_string(k);
        if (cloud->FindField(name) == nullptr) {
          cloud->AddField(name, f.type);
          c.binding = Binding{Target::kField, static_cast<int>(cloud->fields.size() - 1)};
        }
      }
      comps.push_back(c);
    }
  }
  return comps;
}

void UnpackRgb(std::uint32_t packed, Rgb8* rgb) {
  (*rgb)[0] = static_cast<std::uint8_t>((packed >> 16) & 0xFF);
  (*rgb)[1] = static_cast<std::uint8_t>((packed >> 8) & 0xFF);
  (*rgb)[2] = static_cast<std::uint8_t>(packed & 0xFF);
}

// Columns: every component `stride` bytes apart, the first at `base(c)`.
template <typename Base>
void DecodeColumns(const std::vector<Component>& comps, std::size_t stride, std::size_t n,
                   std::size_t begin, const Base& base, PointCloud* cloud) {
  std::vector<std::uint32_t> packed;
  for (const auto& c : comps) {
    const unsigned char* src = base(c);
    if (c.rgb) {
      packed.resize(n);
      detail::DecodeColumn<std::uint32_t, false>(src, stride, n, packed.data(), 1);
      for (std::size_t i = 0; i < n; ++i) UnpackRgb(packed[i], &cloud->colors[begin + i]);
    } else if (c.field->wide_integer && c.binding.target == Target::kField) {
      double* dst = cloud->fields[c.binding.index].values.data() + begin;
      if (c.field->kind == 'I') {
        detail::DecodeColumn<std::int64_t, false>(src, stride, n, dst, 1);
      } else {
        detail::DecodeColumn<std::uint64_t, false>(src, stride, n, dst, 1);
      }
    } else if (!c.field->wide_integer) {
      detail::DecodeBound(c.binding, c.field->type, false, src, stride, n, begin, cloud);
    }
  }
}

// The next cloud->size() points of the text body; `first` is the index of the first of them in
// the file and `line_no` the last line read (for the messages).
void ReadAscii(BlockReader& reader, const PcdHeader& h, const std::vector<Component>& comps,
               std::size_t first, int* line_no_io, PointCloud* cloud, const InputFile& file) {
  int& line_no = *line_no_io;
  std::string_view line, token;
  for (std::size_t i = 0; i < cloud->size(); ++i) {
    do {
      if (!reader.NextLine(&line)) {
        file.Fail("truncated: " + std::to_string(first + i) + " of " + std::to_string(h.points) +
                  " points (line " + std::to_string(line_no) + ")");
      }
      ++line_no;
    } while (line.find_first_not_of(" \t") == std::string_view::npos);
    auto fail = [&](const std::string& m) {
      file.Fail("line " + std::to_string(line_no) + ": " + m);
    };
    for (const auto& c : comps) {
      if (!detail::NextToken(&line, &token)) fail("too few values");
      double v = 0;
      if (c.rgb) {
        std::uint32_t packed = 0;
        const auto r = std::from_chars(token.data(), token.data() + token.size(), packed);
        if (r.ec != std::errc() || r.ptr != token.data() + token.size()) {
          // PCL writes a float whose bits hold the colour.
          if (!detail::ParseStored(token, ScalarType::kFloat32, &v)) {
            fail("'" + std::string(token) + "' is not a colour");
          }
          const float f = static_cast<float>(v);
          std::memcpy(&packed, &f, 4);
        }
        UnpackRgb(packed, &cloud->colors[i]);
        continue;
      }
      if (!detail::ParseStored(token, c.field->type, &v)) {
        fail("'" + std::string(token) + "' is not a number (field '" + c.field->name + "')");
      }
      switch (c.binding.target) {
        case Target::kPosition:
          cloud->positions[i][c.binding.index] = v;
          break;
        case Target::kNormal:
          cloud->normals[i][c.binding.index] = static_cast<float>(v);
          break;
        case Target::kField: {
          auto& f = cloud->fields[c.binding.index];
          if (!c.field->wide_integer && !detail::FitsScalarType(v, f.type)) {
            fail("value " + std::string(token) + " does not fit field '" + f.name + "'");
          }
          f.values[i] = v;
          break;
        }
        default:
          break;
      }
    }
    if (detail::NextToken(&line, &token))
      fail("unexpected extra value '" + std::string(token) + "'");
    if (!cloud->positions[i].allFinite()) {
      fail("point " + std::to_string(first + i) + " has a NaN or infinite coordinate");
    }
  }
}

// The header, with its point count checked against the bytes that follow.
PcdHeader ReadCheckedHeader(const InputFile& file) {
  const PcdHeader h = ReadHeader(file);
  const std::uint64_t remaining = file.size() - std::min(file.size(), h.body_offset);
  const std::uint64_t min_record = h.data == PcdData::kAscii ? 2 * h.fields.size() : h.record_bytes;
  if (h.data != PcdData::kCompressed &&
      h.points > (remaining + 1) / std::max<std::uint64_t>(1, min_record)) {
    file.Fail("the header declares " + std::to_string(h.points) + " points (at least " +
              std::to_string(min_record) + " bytes each) but only " + std::to_string(remaining) +
              " bytes follow the header (truncated or corrupt file)");
  }
  return h;
}

// Decodes the next cloud->size() binary records (`first`: the index of the first in the file).
void ReadBinary(BlockReader& reader, const PcdHeader& h, const std::vector<Component>& comps,
                std::size_t first, PointCloud* cloud, const InputFile& file) {
  const std::size_t n = cloud->size();
  const std::size_t stride = h.record_bytes;
  const std::size_t per_block = std::max<std::size_t>(1, BlockReader::kDefaultBlockBytes / stride);
  for (std::size_t begin = 0; begin < n; begin += per_block) {
    const std::size_t k = std::min(per_block, n - begin);
    const unsigned char* block = reader.Need(k * stride, "point data");
    detail::ForEachSlice(block, stride, k, begin,
                         [&](const unsigned char* records, std::size_t m, std::size_t at) {
                           DecodeColumns(
                               comps, stride, m, at,
                               [&](const Component& c) {
                                 return records + c.field->offset + c.index * c.field->size;
                               },
                               cloud);
                           detail::CheckFinite(*cloud, at, m, file, "point", first);
                         });
    reader.Consume(k * stride);
  }
}

}  // namespace

PointCloud ReadPcd(const std::filesystem::path& path) {
  const InputFile file(path);
  const PcdHeader h = ReadCheckedHeader(file);
  const std::uint64_t remaining = file.size() - std::min(file.size(), h.body_offset);
  std::vector<unsigned char> unpacked;
  if (h.data == PcdData::kCompressed) {
    unsigned char sizes[8];
    file.ReadExactly(h.body_offset, sizes, 8, "compressed block sizes");
    const std::uint64_t packed = detail::Load<std::uint32_t>(sizes);
    const std::uint64_t declared = detail::Load<std::uint32_t>(sizes + 4);
    if (packed > remaining - std::min<std::uint64_t>(remaining, 8)) {
      file.Fail("the compressed block of " + std::to_string(packed) +
                " bytes runs past the end of the file");
    }
    if (h.record_bytes != 0 && declared / h.record_bytes != h.points) {
      file.Fail("the compressed block holds " + std::to_string(declared) + " bytes, not " +
                std::to_string(h.points) + " points of " + std::to_string(h.record_bytes) +
                " bytes");
    }
    if (declared > kMaxLzfRatio * packed + 64) {
      file.Fail("the compressed block claims " + std::to_string(declared) + " bytes from " +
                std::to_string(packed) + " (corrupt file)");
    }
    std::vector<unsigned char> in(static_cast<std::size_t>(packed));
    file.ReadExactly(h.body_offset + 8, in.data(), in.size(), "compressed data");
    unpacked.resize(static_cast<std::size_t>(declared));
    const std::string why =
        detail::LzfDecompress(in.data(), in.size(), unpacked.data(), unpacked.size());
    if (!why.empty()) file.Fail("bad compressed data: " + why);
  }
  PointCloud cloud;
  const std::size_t n = static_cast<std::size_t>(h.points);
  const auto comps = Bind(h, n, &cloud, file, true);
  if (h.data == PcdData::kAscii) {
    BlockReader reader(file, h.body_offset);
    int line_no = h.lines;
    ReadAscii(reader, h, comps, 0, &line_no, &cloud, file);
  } else if (h.data == PcdData::kBinary) {
    BlockReader reader(file, h.body_offset);
    ReadBinary(reader, h, comps, 0, &cloud, file);
  } else {
    // Column-major: all points' values of field 0, then of field 1, ...
    for (const auto& c : comps) {
      const std::size_t stride = c.field->size * c.field->count;
      DecodeColumns(
          {c}, stride, n, 0,
          [&](const Component& cc) {
            return unpacked.data() + c.field->offset * n + cc.index * cc.field->size;
          },
          &cloud);
    }
    if (n > 0) detail::CheckFinite(cloud, 0, n, file, "point");
  }
  detail::ShiftOriginToFirstPoint(&cloud);
  return cloud;
}

std::uint64_t ReadPcdChunks(const std::filesystem::path& path, std::size_t chunk_points,
                            const std::function<void(const PointCloud& chunk)>& on_chunk) {
  const InputFile file(path);
  const PcdHeader h = ReadCheckedHeader(file);
  if (h.data == PcdData::kCompressed) {  // one LZF block: read whole
    const PointCloud all = ReadPcd(path);
    on_chunk(all);
    return all.size();
  }
  const std::size_t n = static_cast<std::size_t>(h.points);
  const std::size_t step = std::max<std::size_t>(1, chunk_points);
  BlockReader reader(file, h.body_offset);
  int line_no = h.lines;
  detail::ChunkOrigin origin;
  for (std::size_t begin = 0; begin < n || begin == 0; begin += step) {
    PointCloud chunk;
    const auto comps = Bind(h, std::min(step, n - begin), &chunk, file, false);
    if (h.data == PcdData::kAscii) {
      ReadAscii(reader, h, comps, begin, &line_no, &chunk, file);
    } else {
      ReadBinary(reader, h, comps, begin, &chunk, file);
    }
    origin.Apply(&chunk);
    on_chunk(chunk);
    if (n == 0) break;
  }
  return n;
}

}  // namespace tk::io
