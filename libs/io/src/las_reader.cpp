// LAS reading (las.hpp): header and VLR checks, then the point records in large blocks.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include "byte_order.hpp"
#include "cloud_memory.hpp"
#include "input_file.hpp"
#include "las_format.hpp"
#include "tk/core/error.hpp"
#include "tk/io/las.hpp"
#include "tk/io/ply.hpp"

namespace tk::io {
namespace {

using detail::BlockReader;
using detail::InputFile;
using detail::LasExtraBytes;
using detail::LasHeader;
using detail::LasPointFormat;
using detail::Load;
using namespace detail::las_fields;  // NOLINT: the standard field enum

constexpr const char* kLazMessage =
    "compressed LAS (LAZ) is not supported; decompress with `laszip` or `pdal translate` first";

struct Vlrs {
  std::vector<LasExtraBytes> extra;
  bool laszip = false;
};

Vlrs ReadVlrs(const InputFile& file, const LasHeader& h) {
  Vlrs vlrs;
  std::uint64_t at = h.header_bytes;
  unsigned char head[detail::kLasVlrHeaderBytes];
  for (std::uint32_t i = 0; i < h.vlr_count; ++i) {
    if (at + detail::kLasVlrHeaderBytes > h.point_data_offset) {
      file.Fail("variable length record " + std::to_string(i) + " at byte " + std::to_string(at) +
                " runs into the point data (offset " + std::to_string(h.point_data_offset) + ")");
    }
    file.ReadExactly(at, head, sizeof(head), "variable length record header");
    const std::string user(reinterpret_cast<const char*>(head + 2),
                           strnlen(reinterpret_cast<const char*>(head + 2), 16));
    const auto record_id = Load<std::uint16_t>(head + 18);
    const auto length = Load<std::uint16_t>(head + 20);
    at += detail::kLasVlrHeaderBytes;
    if (at + length > h.point_data_offset) {
      file.Fail("variable length record " + std::to_string(i) + " (" + user + " " +
                std::to_string(record_id) + ") of " + std::to_string(length) +
                " bytes runs into the point data");
    }
    if (user == "laszip encoded") vlrs.laszip = true;
    if (user == "LASF_Spec" && record_id == detail::kLasExtraBytesRecordId) {
      std::vector<unsigned char> payload(length);
      file.ReadExactly(at, payload.data(), length, "extra bytes record");
      vlrs.extra = detail::ParseLasExtraBytes(payload.data(), payload.size());
    }
    at += length;
  }
  return vlrs;
}

// Where each extra-bytes value goes.
struct ExtraTarget {
  std::size_t offset = 0;  // in the record
  ScalarType stored = ScalarType::kUInt8;
  std::uint8_t data_type = 0;
  double scale = 1, shift = 0;
  int normal_axis = -1;
  int field = -1;
};

double LoadExtra(const unsigned char* p, std::uint8_t data_type) {
  switch (data_type) {
    case 7:
      return static_cast<double>(Load<std::uint64_t>(p));
    case 8:
      return static_cast<double>(Load<std::int64_t>(p));
    default:
      break;
  }
  ScalarType type;
  detail::LasExtraBytesScalarType(data_type, &type);
  return detail::LoadScalar(p, type, detail::ByteOrder::kLittle);
}

std::string FieldName(std::string name) {
  for (char& c : name) {
    if (c == ' ' || c == '\t' || c == '\n' || c == '\r') c = '_';
  }
  return name.empty() ? "extra" : name;
}

std::vector<ExtraTarget> BindExtraBytes(const InputFile& file,
                                        const std::vector<LasExtraBytes>& extra,
                                        std::size_t base_bytes, std::size_t record_bytes,
                                        PointCloud* cloud) {
  std::vector<ExtraTarget> targets;
  std::size_t at = base_bytes;
  int normal_slots[3] = {-1, -1, -1};
  for (const auto& e : extra) {
    if (at + e.bytes > record_bytes) {
      file.Fail("the extra bytes descriptions (" + e.name + ") do not fit the " +
                std::to_string(record_bytes) + "-byte point record");
    }
    if (e.data_type != 0) {
      ExtraTarget t;
      t.offset = at;
      t.data_type = e.data_type;
      detail::LasExtraBytesScalarType(e.data_type, &t.stored);
      if (e.scaled) {
        t.stored = ScalarType::kFloat64;
        t.scale = e.scale;
        t.shift = e.offset;
      }
      const char* axes[] = {"nx", "ny", "nz"};
      for (int k = 0; k < 3; ++k) {
        if (e.name == axes[k] && t.stored == ScalarType::kFloat32 && normal_slots[k] < 0) {
          normal_slots[k] = static_cast<int>(targets.size());
        }
      }
      targets.push_back(t);
    }
    at += e.bytes;
  }
  const bool normals = normal_slots[0] >= 0 && normal_slots[1] >= 0 && normal_slots[2] >= 0;
  std::size_t ti = 0;
  for (const auto& e : extra) {
    if (e.data_type == 0) continue;
    ExtraTarget& t = targets[ti];
    bool is_normal = false;
    for (int k = 0; k < 3; ++k) {
      if (normals && normal_slots[k] == static_cast<int>(ti)) {
        t.normal_axis = k;
        is_normal = true;
      }
    }
    if (!is_normal) {
      const std::string name = FieldName(e.name);
      if (cloud->FindField(name) == nullptr) {
        cloud->AddField(name, t.stored);
        t.field = static_cast<int>(cloud->fields.size() - 1);
      }
    }
    ++ti;
  }
  if (normals) cloud->normals.resize(cloud->size());
  return targets;
}

Eigen::Vector3d ChooseOrigin(const LasHeader& h) {
  const double magnitude = std::max(h.min.cwiseAbs().maxCoeff(), h.max.cwiseAbs().maxCoeff());
  if (!(magnitude >= kDoubleCoordinatesFrom)) return Eigen::Vector3d::Zero();
  const Eigen::Vector3d centre = 0.5 * (h.min + h.max);
  if ((h.offset - centre).cwiseAbs().maxCoeff() < kDoubleCoordinatesFrom) return h.offset;
  return (centre / 1000.0).array().round() * 1000.0;
}

// A LAS file whose header and VLRs passed every check.
struct LasSource {
  LasHeader h;
  LasPointFormat format;
  Vlrs vlrs;
};

LasSource OpenLas(const InputFile& file) {
  if (file.size() == 0) file.Fail("empty file (expected a LAS header)");
  unsigned char bytes[detail::kLasHeaderBytes14] = {};
  const std::size_t got = file.ReadAt(0, bytes, sizeof(bytes));
  if (got < 4 || std::memcmp(bytes, "LASF", 4) != 0) {
    file.Fail("not a LAS file (it does not start with \"LASF\")");
  }
  if (got < detail::kLasHeaderBytes12) {
    file.Fail("truncated LAS header (" + std::to_string(got) + " of at least " +
              std::to_string(detail::kLasHeaderBytes12) + " bytes)");
  }
  if (bytes[24] != 1 || bytes[25] > 4) {
    file.Fail("unsupported LAS version " + std::to_string(bytes[24]) + "." +
              std::to_string(bytes[25]) + " (1.0-1.4 are read)");
  }
  LasSource src;
  src.h = detail::ParseLasHeader(bytes, got);
  const LasHeader& h = src.h;
  if (h.header_bytes < detail::kLasHeaderBytes12 || h.header_bytes > h.point_data_offset) {
    file.Fail("bad header size " + std::to_string(h.header_bytes) + " (point data at byte " +
              std::to_string(h.point_data_offset) + ")");
  }
  if (h.version_minor >= 4 && h.header_bytes >= detail::kLasHeaderBytes14 &&
      got < detail::kLasHeaderBytes14) {
    file.Fail("truncated LAS 1.4 header (" + std::to_string(got) + " bytes)");
  }
  src.vlrs = ReadVlrs(file, h);
  if ((h.point_format_byte & 0xC0) != 0 || src.vlrs.laszip) file.Fail(kLazMessage);
  if (!detail::LasPointFormatInfo(h.point_format_byte, &src.format)) {
    file.Fail("unknown point data record format " + std::to_string(h.point_format_byte));
  }
  if (h.record_bytes < src.format.bytes) {
    file.Fail("point record length " + std::to_string(h.record_bytes) + " is shorter than format " +
              std::to_string(src.format.id) + " needs (" + std::to_string(src.format.bytes) + ")");
  }
  for (int k = 0; k < 3; ++k) {
    if (!std::isfinite(h.scale[k]) || h.scale[k] == 0 || !std::isfinite(h.offset[k])) {
      file.Fail("bad scale or offset in the header (axis " + std::to_string(k) + ")");
    }
  }
  const std::uint64_t available =
      file.size() - std::min<std::uint64_t>(file.size(), h.point_data_offset);
  if (h.point_count > available / h.record_bytes) {
    file.Fail("the header declares " + std::to_string(h.point_count) + " points of " +
              std::to_string(h.record_bytes) + " bytes but only " + std::to_string(available) +
              " bytes follow byte " + std::to_string(h.point_data_offset) +
              " (truncated or corrupt file)");
  }
  return src;
}

// Where the records' values go in a cloud of the file's layout.
struct LasLayout {
  int standard_index[kStandardCount];
  std::vector<ExtraTarget> extra;
};

// Sizes `cloud` to `n` points of the file's layout: positions, colours, every standard field of the
// point format (in a fixed order), then the extra bytes.
LasLayout PrepareCloud(const InputFile& file, const LasSource& src, std::size_t n,
                       PointCloud* cloud) {
  LasLayout layout;
  cloud->coordinate_type = ScalarType::kFloat64;
  cloud->origin = ChooseOrigin(src.h);
  cloud->positions.resize(n);
  if (src.format.rgb_offset >= 0) cloud->colors.resize(n);
  for (int s = 0; s < kStandardCount; ++s) {
    layout.standard_index[s] = -1;
    if (detail::LasFormatHas(src.format, s)) {
      cloud->AddField(detail::kLasStandard[s].name, detail::kLasStandard[s].type);
      layout.standard_index[s] = static_cast<int>(cloud->fields.size() - 1);
    }
  }
  layout.extra = BindExtraBytes(file, src.vlrs.extra, src.format.bytes, src.h.record_bytes, cloud);
  return layout;
}

// Decodes the next `n` records of `reader` into points [0, n) of `cloud` (prepared for at least n
// points); 16-bit colours go to `rgb16` (3 per point) for ScaleColours.
void DecodeRecords(BlockReader& reader, const LasSource& src, const LasLayout& layout,
                   std::size_t n, PointCloud* cloud, std::vector<std::uint16_t>* rgb16) {
  const LasHeader& h = src.h;
  const LasPointFormat& format = src.format;
  std::vector<double*> values(kStandardCount, nullptr);
  for (int s = 0; s < kStandardCount; ++s) {
    if (layout.standard_index[s] >= 0) {
      values[s] = cloud->fields[layout.standard_index[s]].values.data();
    }
  }
  const Eigen::Vector3d shift = h.offset - cloud->origin;
  const std::size_t stride = h.record_bytes;
  const std::size_t per_block = std::max<std::size_t>(1, BlockReader::kDefaultBlockBytes / stride);
  for (std::size_t begin = 0; begin < n; begin += per_block) {
    const std::size_t k = std::min(per_block, n - begin);
    const unsigned char* block = reader.Need(k * stride, "point records");
    for (std::size_t j = 0; j < k; ++j) {
      const unsigned char* r = block + j * stride;
      const std::size_t i = begin + j;
      for (int a = 0; a < 3; ++a) {
        cloud->positions[i][a] = Load<std::int32_t>(r + 4 * a) * h.scale[a] + shift[a];
      }
      values[kIntensity][i] = Load<std::uint16_t>(r + 12);
      if (format.extended) {
        values[kReturnNumber][i] = r[14] & 15;
        values[kNumberOfReturns][i] = r[14] >> 4;
        values[kClassificationFlags][i] = r[15] & 15;
        values[kScannerChannel][i] = (r[15] >> 4) & 3;
        values[kScanDirection][i] = (r[15] >> 6) & 1;
        values[kEdgeOfFlightLine][i] = r[15] >> 7;
        values[kClassification][i] = r[16];
        values[kUserData][i] = r[17];
        values[kScanAngle][i] =
            static_cast<float>(Load<std::int16_t>(r + 18) * detail::kLasScanAngleStepDeg);
        values[kPointSourceId][i] = Load<std::uint16_t>(r + 20);
      } else {
        values[kReturnNumber][i] = r[14] & 7;
        values[kNumberOfReturns][i] = (r[14] >> 3) & 7;
        values[kScanDirection][i] = (r[14] >> 6) & 1;
        values[kEdgeOfFlightLine][i] = r[14] >> 7;
        values[kClassification][i] = r[15] & 31;
        values[kClassificationFlags][i] = r[15] >> 5;
        values[kScanAngle][i] = static_cast<std::int8_t>(r[16]);
        values[kUserData][i] = r[17];
        values[kPointSourceId][i] = Load<std::uint16_t>(r + 18);
      }
      if (format.gps_offset >= 0) values[kGpsTime][i] = Load<double>(r + format.gps_offset);
      if (format.rgb_offset >= 0) {
        for (int c = 0; c < 3; ++c)
          (*rgb16)[3 * i + c] = Load<std::uint16_t>(r + format.rgb_offset + 2 * c);
      }
      if (format.nir_offset >= 0) values[kNir][i] = Load<std::uint16_t>(r + format.nir_offset);
      for (const auto& t : layout.extra) {
        const double v = LoadExtra(r + t.offset, t.data_type) * t.scale + t.shift;
        if (t.normal_axis >= 0) {
          cloud->normals[i][t.normal_axis] = static_cast<float>(v);
        } else if (t.field >= 0) {
          cloud->fields[t.field].values[i] = v;
        }
      }
    }
    reader.Consume(k * stride);
  }
}

// 16-bit colours to 8 bits: round(v / 257), or as they are when none exceeds 255.
void ScaleColours(const std::vector<std::uint16_t>& rgb16, PointCloud* cloud) {
  if (rgb16.empty()) return;
  const bool eight_bit = *std::max_element(rgb16.begin(), rgb16.end()) <= 255;
  for (std::size_t i = 0; i < cloud->size(); ++i) {
    for (int c = 0; c < 3; ++c) {
      const std::uint16_t v = rgb16[3 * i + c];
      cloud->colors[i][c] = static_cast<std::uint8_t>(eight_bit ? v : std::lround(v / 257.0));
    }
  }
}

}  // namespace

PointCloud ReadLas(const std::filesystem::path& path) {
  const InputFile file(path);
  const LasSource src = OpenLas(file);
  {
    // Every standard field of the format is filled before the empty ones are dropped; extra
    // bytes (normals among them) count as one double each; 16-bit colours are held until scaled.
    std::uint64_t fields = 0;
    for (int s = 0; s < kStandardCount; ++s) fields += detail::LasFormatHas(src.format, s) ? 1 : 0;
    for (const auto& e : src.vlrs.extra) fields += e.data_type != 0 ? 1 : 0;
    const bool rgb = src.format.rgb_offset >= 0;
    detail::CheckCloudMemory(file, src.h.point_count,
                             detail::CloudBytes(src.h.point_count, fields, false, rgb, rgb ? 6 : 0));
  }
  PointCloud cloud;
  const std::size_t n = static_cast<std::size_t>(src.h.point_count);
  const LasLayout layout = PrepareCloud(file, src, n, &cloud);
  std::vector<std::uint16_t> rgb16(src.format.rgb_offset >= 0 ? 3 * n : 0);
  BlockReader reader(file, src.h.point_data_offset);
  DecodeRecords(reader, src, layout, n, &cloud, &rgb16);
  ScaleColours(rgb16, &cloud);
  // Drop the auxiliary standard fields that carry nothing.
  std::vector<ScalarField> kept;
  for (auto& f : cloud.fields) {
    bool drop = false;
    for (const auto& s : detail::kLasStandard) {
      if (s.drop_if_zero && f.name == s.name) {
        drop = std::all_of(f.values.begin(), f.values.end(), [](double v) { return v == 0; });
      }
    }
    if (!drop) kept.push_back(std::move(f));
  }
  cloud.fields = std::move(kept);
  return cloud;
}

std::uint64_t ReadLasChunks(const std::filesystem::path& path, std::size_t chunk_points,
                            const std::function<void(const PointCloud& chunk)>& on_chunk) {
  const InputFile file(path);
  const LasSource src = OpenLas(file);
  const std::uint64_t n = src.h.point_count;
  const std::size_t step = std::max<std::size_t>(1, chunk_points);
  BlockReader reader(file, src.h.point_data_offset);
  PointCloud chunk;
  std::vector<std::uint16_t> rgb16;
  for (std::uint64_t begin = 0; begin < n || begin == 0; begin += step) {
    const std::size_t k = static_cast<std::size_t>(std::min<std::uint64_t>(step, n - begin));
    chunk = PointCloud();
    const LasLayout layout = PrepareCloud(file, src, k, &chunk);
    rgb16.assign(src.format.rgb_offset >= 0 ? 3 * k : 0, 0);
    DecodeRecords(reader, src, layout, k, &chunk, &rgb16);
    ScaleColours(rgb16, &chunk);
    on_chunk(chunk);
    if (n == 0) break;
  }
  return n;
}

}  // namespace tk::io
