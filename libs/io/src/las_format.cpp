#include "las_format.hpp"

#include <algorithm>
#include <cstring>

#include "byte_order.hpp"

namespace tk::io::detail {
namespace {

void PutText(unsigned char* p, const std::string& text, std::size_t width) {
  std::memset(p, 0, width);
  std::memcpy(p, text.data(), std::min(text.size(), width));
}

std::string GetText(const unsigned char* p, std::size_t width) {
  const auto* end = static_cast<const unsigned char*>(std::memchr(p, 0, width));
  return std::string(reinterpret_cast<const char*>(p), end ? end - p : width);
}

}  // namespace

bool LasPointFormatInfo(int id, LasPointFormat* f) {
  // bytes, gps, rgb, nir per format (spec tables 7-16); 4/5/9/10 add a 29-byte wave packet.
  static constexpr int kTable[11][4] = {
      {20, -1, -1, -1}, {28, 20, -1, -1}, {26, -1, 20, -1}, {34, 20, 28, -1},
      {57, 20, -1, -1}, {63, 20, 28, -1}, {30, 22, -1, -1}, {36, 22, 30, -1},
      {38, 22, 30, 36}, {59, 22, -1, -1}, {67, 22, 30, 36},
  };
  if (id < 0 || id > 10) return false;
  f->id = id;
  f->bytes = static_cast<std::size_t>(kTable[id][0]);
  f->gps_offset = kTable[id][1];
  f->rgb_offset = kTable[id][2];
  f->nir_offset = kTable[id][3];
  f->extended = id >= 6;
  return true;
}

bool LasFormatHas(const LasPointFormat& f, int s) {
  switch (s) {
    case las_fields::kGpsTime:
      return f.gps_offset >= 0;
    case las_fields::kNir:
      return f.nir_offset >= 0;
    case las_fields::kScannerChannel:
      return f.extended;
    default:
      return true;
  }
}

LasHeader ParseLasHeader(const unsigned char* b, std::size_t size) {
  LasHeader h;
  h.file_source_id = Load<std::uint16_t>(b + 4);
  h.global_encoding = Load<std::uint16_t>(b + 6);
  h.version_minor = b[25];
  h.system_id = GetText(b + 26, 32);
  h.software = GetText(b + 58, 32);
  h.header_bytes = Load<std::uint16_t>(b + 94);
  h.point_data_offset = Load<std::uint32_t>(b + 96);
  h.vlr_count = Load<std::uint32_t>(b + 100);
  h.point_format_byte = b[104];
  h.record_bytes = Load<std::uint16_t>(b + 105);
  h.point_count = Load<std::uint32_t>(b + 107);
  for (int r = 0; r < 5; ++r) h.points_by_return[r] = Load<std::uint32_t>(b + 111 + 4 * r);
  for (int k = 0; k < 3; ++k) {
    h.scale[k] = Load<double>(b + 131 + 8 * k);
    h.offset[k] = Load<double>(b + 155 + 8 * k);
    h.max[k] = Load<double>(b + 179 + 16 * k);
    h.min[k] = Load<double>(b + 187 + 16 * k);
  }
  if (h.version_minor >= 4 && size >= kLasHeaderBytes14 && h.header_bytes >= kLasHeaderBytes14) {
    const std::uint64_t count = Load<std::uint64_t>(b + 247);
    if (count != 0 || h.point_count == 0) {
      h.point_count = count;
      for (int r = 0; r < 15; ++r) h.points_by_return[r] = Load<std::uint64_t>(b + 255 + 8 * r);
    }
  }
  return h;
}

std::vector<unsigned char> SerializeLasHeader(const LasHeader& h) {
  std::vector<unsigned char> out(h.header_bytes, 0);
  unsigned char* b = out.data();
  std::memcpy(b, "LASF", 4);
  Store<std::uint16_t>(b + 4, h.file_source_id);
  Store<std::uint16_t>(b + 6, h.global_encoding);
  b[24] = 1;
  b[25] = h.version_minor;
  PutText(b + 26, h.system_id, 32);
  PutText(b + 58, h.software, 32);
  // Creation day/year stay 0 (unknown): the same input gives the same bytes.
  Store<std::uint16_t>(b + 94, h.header_bytes);
  Store<std::uint32_t>(b + 96, h.point_data_offset);
  Store<std::uint32_t>(b + 100, h.vlr_count);
  b[104] = h.point_format_byte;
  Store<std::uint16_t>(b + 105, h.record_bytes);
  // Legacy 32-bit counts: 0 for formats 6-10 and for counts they cannot hold (spec 1.4).
  const bool legacy = (h.point_format_byte & 0x3F) < 6 && h.point_count <= 0xFFFFFFFFu;
  Store<std::uint32_t>(b + 107, legacy ? static_cast<std::uint32_t>(h.point_count) : 0);
  for (int r = 0; r < 5; ++r) {
    const std::uint64_t n = h.points_by_return[r];
    Store<std::uint32_t>(b + 111 + 4 * r,
                         legacy && n <= 0xFFFFFFFFu ? static_cast<std::uint32_t>(n) : 0);
  }
  for (int k = 0; k < 3; ++k) {
    Store<double>(b + 131 + 8 * k, h.scale[k]);
    Store<double>(b + 155 + 8 * k, h.offset[k]);
    Store<double>(b + 179 + 16 * k, h.max[k]);
    Store<double>(b + 187 + 16 * k, h.min[k]);
  }
  if (h.header_bytes >= kLasHeaderBytes14) {
    // 227: waveform start, 235: first EVLR start, 243: EVLR count: all 0.
    Store<std::uint64_t>(b + 247, h.point_count);
    for (int r = 0; r < 15; ++r) Store<std::uint64_t>(b + 255 + 8 * r, h.points_by_return[r]);
  }
  return out;
}

std::uint8_t LasExtraBytesTypeOf(ScalarType type) {
  switch (type) {
    case ScalarType::kUInt8:
      return 1;
    case ScalarType::kInt8:
      return 2;
    case ScalarType::kUInt16:
      return 3;
    case ScalarType::kInt16:
      return 4;
    case ScalarType::kUInt32:
      return 5;
    case ScalarType::kInt32:
      return 6;
    case ScalarType::kFloat32:
      return 9;
    case ScalarType::kFloat64:
      break;
  }
  return 10;
}

bool LasExtraBytesScalarType(std::uint8_t data_type, ScalarType* type) {
  static constexpr ScalarType kTypes[] = {
      ScalarType::kUInt8,   ScalarType::kInt8,   ScalarType::kUInt16,  ScalarType::kInt16,
      ScalarType::kUInt32,  ScalarType::kInt32,  ScalarType::kFloat64, ScalarType::kFloat64,
      ScalarType::kFloat32, ScalarType::kFloat64};
  if (data_type < 1 || data_type > 10) return false;
  *type = kTypes[data_type - 1];
  return data_type != 7 && data_type != 8;
}

std::size_t LasExtraBytesTypeSize(std::uint8_t data_type) {
  static constexpr std::size_t kSizes[] = {1, 1, 2, 2, 4, 4, 8, 8, 4, 8};
  return data_type >= 1 && data_type <= 10 ? kSizes[data_type - 1] : 0;
}

std::vector<LasExtraBytes> ParseLasExtraBytes(const unsigned char* data, std::size_t size) {
  std::vector<LasExtraBytes> fields;
  for (std::size_t at = 0; at + kLasExtraBytesDescriptorBytes <= size;
       at += kLasExtraBytesDescriptorBytes) {
    const unsigned char* d = data + at;
    LasExtraBytes f;
    f.data_type = d[2];
    const std::uint8_t options = d[3];
    f.name = GetText(d + 4, 32);
    f.bytes = f.data_type == 0 ? options : LasExtraBytesTypeSize(f.data_type);
    // Deprecated array types (11-30) are kept as undocumented bytes of their size.
    if (f.data_type > 10 && f.data_type <= 30) {
      const std::size_t item =
          LasExtraBytesTypeSize(static_cast<std::uint8_t>((f.data_type - 1) % 10 + 1));
      f.bytes = item * static_cast<std::size_t>((f.data_type - 1) / 10 + 1);
      f.data_type = 0;
    }
    if ((options & 8) != 0) {
      f.scaled = true;
      f.scale = Load<double>(d + 112);
    }
    if ((options & 16) != 0) {
      f.scaled = true;
      f.offset = Load<double>(d + 136);
    }
    fields.push_back(f);
  }
  return fields;
}

std::vector<unsigned char> SerializeLasExtraBytesVlr(const std::vector<LasExtraBytes>& fields) {
  const std::size_t payload = fields.size() * kLasExtraBytesDescriptorBytes;
  std::vector<unsigned char> out(kLasVlrHeaderBytes + payload, 0);
  unsigned char* v = out.data();
  PutText(v + 2, "LASF_Spec", 16);
  Store<std::uint16_t>(v + 18, kLasExtraBytesRecordId);
  Store<std::uint16_t>(v + 20, static_cast<std::uint16_t>(payload));
  PutText(v + 22, "tunnelkit fields", 32);
  for (std::size_t i = 0; i < fields.size(); ++i) {
    unsigned char* d = v + kLasVlrHeaderBytes + i * kLasExtraBytesDescriptorBytes;
    d[2] = fields[i].data_type;
    PutText(d + 4, fields[i].name, 32);
  }
  return out;
}

}  // namespace tk::io::detail
