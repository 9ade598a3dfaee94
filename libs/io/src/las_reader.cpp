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
  ScalarType type = ScalarType::kUInt8;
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
    if (e.data_type != 0 && detail::LasExtraBytesTypeSize(e.data_type) == 0) {
      file.Fail("the extra bytes field '" + e.name + "' has the reserved data type " +
                std::to_string(e.data_type) + " (1-30 are defined), so its size is unknown");
    }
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

// An opened, checked LAS file and how its records map onto a PointCloud. One decoder serves the
// whole-file read and the chunked one, so both give the same points and fields.
class LasPoints {
 public:
  explicit LasPoints(const std::filesystem::path& path) : file_(path) {
    if (file_.size() == 0) file_.Fail("empty file (expected a LAS header)");
    unsigned char bytes[detail::kLasHeaderBytes14] = {};
    const std::size_t got = file_.ReadAt(0, bytes, sizeof(bytes));
    if (got < 4 || std::memcmp(bytes, "LASF", 4) != 0) {
      file_.Fail("not a LAS file (it does not start with \"LASF\")");
    }
    if (got < detail::kLasHeaderBytes12) {
      file_.Fail("truncated LAS header (" + std::to_string(got) + " of at least " +
                 std::to_string(detail::kLasHeaderBytes12) + " bytes)");
    }
    if (bytes[24] != 1 || bytes[25] > 4) {
      file_.Fail("unsupported LAS version " + std::to_string(bytes[24]) + "." +
                 std::to_string(bytes[25]) + " (1.0-1.4 are read)");
    }
    h_ = detail::ParseLasHeader(bytes, got);
    if (h_.header_bytes < detail::kLasHeaderBytes12 || h_.header_bytes > h_.point_data_offset) {
      file_.Fail("bad header size " + std::to_string(h_.header_bytes) + " (point data at byte " +
                 std::to_string(h_.point_data_offset) + ")");
    }
    if (h_.version_minor >= 4 && h_.header_bytes >= detail::kLasHeaderBytes14 &&
        got < detail::kLasHeaderBytes14) {
      file_.Fail("truncated LAS 1.4 header (" + std::to_string(got) + " bytes)");
    }
    vlrs_ = ReadVlrs(file_, h_);
    if ((h_.point_format_byte & 0xC0) != 0 || vlrs_.laszip) file_.Fail(kLazMessage);
    if (!detail::LasPointFormatInfo(h_.point_format_byte, &format_)) {
      file_.Fail("unknown point data record format " + std::to_string(h_.point_format_byte));
    }
    if (h_.record_bytes < format_.bytes) {
      file_.Fail("point record length " + std::to_string(h_.record_bytes) +
                 " is shorter than format " + std::to_string(format_.id) + " needs (" +
                 std::to_string(format_.bytes) + ")");
    }
    for (int k = 0; k < 3; ++k) {
      if (!std::isfinite(h_.scale[k]) || h_.scale[k] == 0 || !std::isfinite(h_.offset[k])) {
        file_.Fail("bad scale or offset in the header (axis " + std::to_string(k) + ")");
      }
    }
    const std::uint64_t available =
        file_.size() - std::min<std::uint64_t>(file_.size(), h_.point_data_offset);
    if (h_.point_count > available / h_.record_bytes) {
      file_.Fail("the header declares " + std::to_string(h_.point_count) + " points of " +
                 std::to_string(h_.record_bytes) + " bytes but only " + std::to_string(available) +
                 " bytes follow byte " + std::to_string(h_.point_data_offset) +
                 " (truncated or corrupt file)");
    }
    origin_ = ChooseOrigin(h_);
  }

  std::size_t count() const { return static_cast<std::size_t>(h_.point_count); }
  // Throws when the whole cloud would not fit in the memory available: every standard field of
  // the format is filled before the empty ones are dropped, the extra bytes (normals among them)
  // count as one double each, and the 16-bit colours are held until scaled.
  void CheckWholeCloudFits() const {
    std::uint64_t fields = 0;
    for (int s = 0; s < kStandardCount; ++s) fields += detail::LasFormatHas(format_, s) ? 1 : 0;
    for (const auto& e : vlrs_.extra) fields += e.data_type != 0 ? 1 : 0;
    const bool rgb = has_rgb();
    detail::CheckCloudMemory(file_, h_.point_count,
                             detail::CloudBytes(h_.point_count, fields, false, rgb, rgb ? 6 : 0));
  }
  bool has_rgb() const { return format_.rgb_offset >= 0; }
  BlockReader Records() const { return BlockReader(file_, h_.point_data_offset); }
  std::size_t RecordsPerBlock() const {
    return std::max<std::size_t>(1, BlockReader::kDefaultBlockBytes / h_.record_bytes);
  }

  // A cloud of `n` points with this file's origin and every field the format and the extra bytes
  // give (standard fields first, in a fixed order); `rgb16` sized for the colours.
  PointCloud Empty(std::size_t n, std::vector<std::uint16_t>* rgb16) {
    PointCloud cloud;
    cloud.coordinate_type = ScalarType::kFloat64;
    cloud.origin = origin_;
    cloud.positions.resize(n);
    if (has_rgb()) cloud.colors.resize(n);
    for (int s = 0; s < kStandardCount; ++s) {
      standard_index_[s] = -1;
      if (detail::LasFormatHas(format_, s)) {
        cloud.AddField(detail::kLasStandard[s].name, detail::kLasStandard[s].type);
        standard_index_[s] = static_cast<int>(cloud.fields.size() - 1);
      }
    }
    extra_ = BindExtraBytes(file_, vlrs_.extra, format_.bytes, h_.record_bytes, &cloud);
    rgb16->assign(has_rgb() ? 3 * n : 0, 0);
    return cloud;
  }

  // Decodes the next `n` records of `reader` (from Records()) into points [0, n) of `cloud` (made
  // by Empty), a block at a time.
  void DecodeNext(BlockReader& reader, std::size_t n, PointCloud* cloud,
                  std::vector<std::uint16_t>* rgb16) const {
    const std::size_t per_block = RecordsPerBlock();
    for (std::size_t begin = 0; begin < n; begin += per_block) {
      const std::size_t k = std::min(per_block, n - begin);
      Decode(reader.Need(h_.record_bytes * k, "point records"), k, begin, cloud, rgb16);
      reader.Consume(h_.record_bytes * k);
    }
  }

 private:
  // Decodes `k` records at `block` into points first..first+k-1 of `cloud`.
  void Decode(const unsigned char* block, std::size_t k, std::size_t first, PointCloud* cloud,
              std::vector<std::uint16_t>* rgb16) const {
    double* values[kStandardCount];
    for (int s = 0; s < kStandardCount; ++s) {
      values[s] = standard_index_[s] >= 0 ? cloud->fields[standard_index_[s]].values.data() : nullptr;
    }
    const Eigen::Vector3d shift = h_.offset - cloud->origin;
    const std::size_t stride = h_.record_bytes;
    for (std::size_t j = 0; j < k; ++j) {
      const unsigned char* r = block + j * stride;
      const std::size_t i = first + j;
      for (int a = 0; a < 3; ++a) {
        cloud->positions[i][a] = Load<std::int32_t>(r + 4 * a) * h_.scale[a] + shift[a];
      }
      values[kIntensity][i] = Load<std::uint16_t>(r + 12);
      if (format_.extended) {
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
      if (format_.gps_offset >= 0) values[kGpsTime][i] = Load<double>(r + format_.gps_offset);
      if (format_.rgb_offset >= 0) {
        for (int c = 0; c < 3; ++c)
          (*rgb16)[3 * i + c] = Load<std::uint16_t>(r + format_.rgb_offset + 2 * c);
      }
      if (format_.nir_offset >= 0) values[kNir][i] = Load<std::uint16_t>(r + format_.nir_offset);
      for (const auto& t : extra_) {
        const double v = LoadExtra(r + t.offset, t.data_type) * t.scale + t.shift;
        if (t.normal_axis >= 0) {
          cloud->normals[i][t.normal_axis] = static_cast<float>(v);
        } else if (t.field >= 0) {
          cloud->fields[t.field].values[i] = v;
        }
      }
    }
  }

  InputFile file_;
  LasHeader h_;
  LasPointFormat format_;
  Vlrs vlrs_;
  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();
  int standard_index_[kStandardCount] = {};
  std::vector<ExtraTarget> extra_;
};

// What the whole file decides for every point: whether colours are stored in 8 bits, and which
// auxiliary standard fields are all zero (left out).
struct LasFileTraits {
  bool eight_bit_rgb = true;
  std::vector<std::string> dropped;
};

// Updates `nonzero` (one flag per field of `cloud`) and `rgb_max` with the points of `cloud`.
void ScanTraits(const PointCloud& cloud, const std::vector<std::uint16_t>& rgb16,
                std::vector<bool>* nonzero, std::uint16_t* rgb_max) {
  for (std::size_t f = 0; f < cloud.fields.size(); ++f) {
    if ((*nonzero)[f]) continue;
    const auto& v = cloud.fields[f].values;
    (*nonzero)[f] = std::any_of(v.begin(), v.end(), [](double x) { return x != 0; });
  }
  if (!rgb16.empty()) *rgb_max = std::max(*rgb_max, *std::max_element(rgb16.begin(), rgb16.end()));
}

LasFileTraits TraitsFrom(const PointCloud& layout, const std::vector<bool>& nonzero,
                         std::uint16_t rgb_max) {
  LasFileTraits traits;
  traits.eight_bit_rgb = rgb_max <= 255;
  for (std::size_t f = 0; f < layout.fields.size(); ++f) {
    for (const auto& s : detail::kLasStandard) {
      if (s.drop_if_zero && layout.fields[f].name == s.name && !nonzero[f]) {
        traits.dropped.push_back(s.name);
      }
    }
  }
  return traits;
}

// Colours from the 16-bit values, and the dropped fields removed.
void Finish(const LasFileTraits& traits, const std::vector<std::uint16_t>& rgb16, PointCloud* cloud) {
  for (std::size_t i = 0; i < cloud->colors.size(); ++i) {
    for (int c = 0; c < 3; ++c) {
      const std::uint16_t v = rgb16[3 * i + c];
      cloud->colors[i][c] =
          static_cast<std::uint8_t>(traits.eight_bit_rgb ? v : std::lround(v / 257.0));
    }
  }
  std::vector<ScalarField> kept;
  for (auto& f : cloud->fields) {
    if (std::find(traits.dropped.begin(), traits.dropped.end(), f.name) == traits.dropped.end()) {
      kept.push_back(std::move(f));
    }
  }
  cloud->fields = std::move(kept);
}

}  // namespace

PointCloud ReadLas(const std::filesystem::path& path) {
  LasPoints las(path);
  las.CheckWholeCloudFits();
  const std::size_t n = las.count();
  std::vector<std::uint16_t> rgb16;
  PointCloud cloud = las.Empty(n, &rgb16);
  BlockReader reader = las.Records();
  las.DecodeNext(reader, n, &cloud, &rgb16);
  std::vector<bool> nonzero(cloud.fields.size(), false);
  std::uint16_t rgb_max = 0;
  ScanTraits(cloud, rgb16, &nonzero, &rgb_max);
  Finish(TraitsFrom(cloud, nonzero, rgb_max), rgb16, &cloud);
  return cloud;
}

std::uint64_t ReadLasChunks(const std::filesystem::path& path, std::size_t chunk_points,
                            const std::function<void(const PointCloud& chunk)>& on_chunk) {
  LasPoints las(path);
  const std::size_t n = las.count();
  const std::size_t per_chunk = std::max<std::size_t>(1, chunk_points);
  // Pass over the records for what the whole file decides (8-bit colours, all-zero fields), so
  // that every chunk has the same fields and colours as ReadLas gives.
  const auto for_each_chunk = [&](const std::function<void(PointCloud&, std::vector<std::uint16_t>&)>& fn) {
    BlockReader reader = las.Records();
    std::vector<std::uint16_t> rgb16;
    for (std::size_t begin = 0; begin < n; begin += per_chunk) {
      const std::size_t k = std::min(per_chunk, n - begin);
      PointCloud chunk = las.Empty(k, &rgb16);
      las.DecodeNext(reader, k, &chunk, &rgb16);
      fn(chunk, rgb16);
    }
  };
  std::vector<std::uint16_t> none;
  const PointCloud layout = las.Empty(0, &none);
  std::vector<bool> nonzero(layout.fields.size(), false);
  std::uint16_t rgb_max = 0;
  for_each_chunk([&](PointCloud& chunk, std::vector<std::uint16_t>& rgb16) {
    ScanTraits(chunk, rgb16, &nonzero, &rgb_max);
  });
  const LasFileTraits traits = TraitsFrom(layout, nonzero, rgb_max);
  if (n == 0) {
    PointCloud empty = layout;
    Finish(traits, none, &empty);
    on_chunk(empty);
    return 0;
  }
  for_each_chunk([&](PointCloud& chunk, std::vector<std::uint16_t>& rgb16) {
    Finish(traits, rgb16, &chunk);
    on_chunk(chunk);
  });
  return n;
}

}  // namespace tk::io
