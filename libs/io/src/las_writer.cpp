// LAS writing (las.hpp): one stream sink used both by WriteLas and by PointCloudStreamWriter. The
// header (counts, bounds, points by return) is patched on Close().
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "byte_order.hpp"
#include "las_format.hpp"
#include "stream_sink.hpp"
#include "tk/core/atomic_file.hpp"
#include "tk/core/error.hpp"
#include "tk/io/las.hpp"

namespace tk::io {

bool LasWriteOptions::Check(std::string* why) const {
  auto fail = [&](const std::string& message) {
    if (why) *why = message;
    return false;
  };
  if (!(scale_m > 0) || !std::isfinite(scale_m)) return fail("the LAS scale must be > 0 metres");
  if (offset && !offset->allFinite()) return fail("the LAS offset must be finite");
  if (point_format != -1 && !(point_format >= 0 && point_format <= 3) &&
      !(point_format >= 6 && point_format <= 8)) {
    return fail("LAS point format " + std::to_string(point_format) + " is not written (0-3, 6-8)");
  }
  return true;
}

namespace detail {
namespace {

using namespace las_fields;  // NOLINT: the standard field enum

constexpr std::size_t kPointsPerBlock = 1 << 16;
constexpr std::size_t kMaxExtraBytesName = 32;

int FindField(const PointCloudSchema& schema, const std::string& name) {
  for (std::size_t i = 0; i < schema.fields.size(); ++i) {
    if (schema.fields[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

struct ExtraOut {
  int field = -1;        // schema field, or
  int normal_axis = -1;  // normal component
  ScalarType type = ScalarType::kFloat32;
  std::size_t offset = 0;
  std::string name;
};

struct LasLayout {
  LasPointFormat format;
  int standard[kStandardCount];
  std::vector<ExtraOut> extra;
  std::size_t record_bytes = 0;
};

LasLayout MakeLayout(const PointCloudSchema& schema, int format_id, bool extra_bytes,
                     std::vector<std::string>* notes) {
  LasLayout layout;
  LasPointFormatInfo(format_id, &layout.format);
  std::vector<bool> used(schema.fields.size(), false);
  for (int s = 0; s < kStandardCount; ++s) {
    layout.standard[s] = -1;
    if (!LasFormatHas(layout.format, s)) continue;
    int f = FindField(schema, kLasStandard[s].name);
    if (f < 0 && s == kClassification) {
      f = FindField(schema, "label");
      if (f >= 0) notes->push_back("field 'label' is written as the LAS classification");
    }
    if (f >= 0) {
      layout.standard[s] = f;
      used[f] = true;
    }
  }
  layout.record_bytes = layout.format.bytes;
  auto add_extra = [&](ExtraOut e) {
    if (!extra_bytes) {
      notes->push_back("LAS drops " + e.name + " (extra bytes are off)");
      return;
    }
    if (e.name.size() > kMaxExtraBytesName) {
      notes->push_back("LAS drops field '" + e.name + "': names are limited to 32 characters");
      return;
    }
    e.offset = layout.record_bytes;
    layout.record_bytes += ScalarTypeSize(e.type);
    layout.extra.push_back(std::move(e));
  };
  if (schema.normals) {
    const char* axes[] = {"nx", "ny", "nz"};
    for (int k = 0; k < 3; ++k) add_extra(ExtraOut{-1, k, ScalarType::kFloat32, 0, axes[k]});
  }
  for (std::size_t f = 0; f < schema.fields.size(); ++f) {
    if (used[f]) continue;
    add_extra(ExtraOut{static_cast<int>(f), -1, schema.fields[f].type, 0, schema.fields[f].name});
  }
  if (layout.record_bytes > std::numeric_limits<std::uint16_t>::max()) {
    throw Error("too many fields for a LAS point record (" + std::to_string(layout.record_bytes) +
                " bytes)");
  }
  return layout;
}

class LasStreamSink : public PointCloudStreamWriter::Sink {
 public:
  LasStreamSink(const std::filesystem::path& path, const PointCloudSchema& schema,
                const LasWriteOptions& options, int format_id, const Eigen::Vector3d& offset)
      : file_(path), source_(path.string()), origin_(schema.origin) {
    layout_ = MakeLayout(schema, format_id, options.extra_bytes, &notes);
    header_.version_minor = layout_.format.extended ? 4 : 2;
    header_.header_bytes =
        static_cast<std::uint16_t>(layout_.format.extended ? kLasHeaderBytes14 : kLasHeaderBytes12);
    header_.global_encoding = layout_.format.extended ? kLasWktEncodingBit : 0;
    header_.point_format_byte = static_cast<std::uint8_t>(format_id);
    header_.record_bytes = static_cast<std::uint16_t>(layout_.record_bytes);
    header_.scale = Eigen::Vector3d::Constant(options.scale_m);
    header_.offset = offset;
    if (!layout_.extra.empty()) {
      std::vector<LasExtraBytes> described;
      for (const auto& e : layout_.extra) {
        LasExtraBytes d;
        d.name = e.name;
        d.data_type = LasExtraBytesTypeOf(e.type);
        described.push_back(d);
      }
      vlr_ = SerializeLasExtraBytesVlr(described);
      header_.vlr_count = 1;
    }
    header_.point_data_offset = static_cast<std::uint32_t>(header_.header_bytes + vlr_.size());
    min_ = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
    max_ = -min_;
    WriteHeader();
    Write(vlr_.data(), vlr_.size());
  }

  void Append(const PointCloud& chunk) override {
    std::vector<unsigned char> block;
    for (std::size_t begin = 0; begin < chunk.size(); begin += kPointsPerBlock) {
      const std::size_t end = std::min(chunk.size(), begin + kPointsPerBlock);
      block.assign((end - begin) * layout_.record_bytes, 0);
      for (std::size_t i = begin; i < end; ++i) {
        Encode(chunk, i, block.data() + (i - begin) * layout_.record_bytes);
      }
      Write(block.data(), block.size());
    }
  }

  void Close() override {
    header_.point_count = count;
    header_.points_by_return = by_return_;
    if (count > 0) {
      header_.min = min_;
      header_.max = max_;
    }
    if (!layout_.format.extended && count > std::numeric_limits<std::uint32_t>::max()) {
      throw Error(source_ + ": more than 2^32 points need LAS point format 6-8");
    }
    file_.stream().seekp(0);
    WriteHeader();
    file_.Commit();
  }

 private:
  void Write(const unsigned char* data, std::size_t n) {
    file_.stream().write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(n));
  }

  void WriteHeader() {
    const auto bytes = SerializeLasHeader(header_);
    Write(bytes.data(), bytes.size());
  }

  [[noreturn]] void DoesNotFit(const std::string& what, double v, std::uint64_t point) const {
    throw Error(source_ + ": cannot write " + what + " = " + std::to_string(v) + " of point " +
                std::to_string(point) + " in LAS point format " +
                std::to_string(layout_.format.id) +
                (layout_.format.extended ? "" : " (formats 6-8 allow more)"));
  }

  // The standard field value (or `fallback` when the cloud has no such field), checked against
  // 0..max and rounded.
  unsigned Unsigned(const PointCloud& chunk, int s, std::size_t i, unsigned max,
                    unsigned fallback = 0) const {
    const int f = layout_.standard[s];
    if (f < 0) return fallback;
    const double v = chunk.fields[f].values[i];
    const double r = std::nearbyint(v);
    if (!(r >= 0 && r <= max))
      DoesNotFit(std::string("field '") + chunk.fields[f].name + "'", v, count + i);
    return static_cast<unsigned>(r);
  }

  void Encode(const PointCloud& chunk, std::size_t i, unsigned char* r) {
    const std::uint64_t point = count + i;
    for (int a = 0; a < 3; ++a) {
      const double global = origin_[a] + chunk.positions[i][a];
      const double q = std::nearbyint((global - header_.offset[a]) / header_.scale[a]);
      if (!(q >= std::numeric_limits<std::int32_t>::min() &&
            q <= std::numeric_limits<std::int32_t>::max())) {
        throw Error(source_ + ": coordinate " + std::to_string(global) + " of point " +
                    std::to_string(point) + " is too far from the LAS offset " +
                    std::to_string(header_.offset[a]) + " for the scale " +
                    std::to_string(header_.scale[a]) + " m (choose a coarser scale)");
      }
      Store<std::int32_t>(r + 4 * a, static_cast<std::int32_t>(q));
      const double written = q * header_.scale[a] + header_.offset[a];
      min_[a] = std::min(min_[a], written);
      max_[a] = std::max(max_[a], written);
    }
    Store<std::uint16_t>(r + 12, static_cast<std::uint16_t>(Unsigned(chunk, kIntensity, i, 65535)));
    const bool ext = layout_.format.extended;
    const unsigned return_max = ext ? 15 : 7;
    const unsigned rn = Unsigned(chunk, kReturnNumber, i, return_max, 1);
    const unsigned nr = Unsigned(chunk, kNumberOfReturns, i, return_max, 1);
    if (rn >= 1 && rn <= (ext ? 15u : 5u)) ++by_return_[rn - 1];
    const unsigned dir = Unsigned(chunk, kScanDirection, i, 1);
    const unsigned edge = Unsigned(chunk, kEdgeOfFlightLine, i, 1);
    const unsigned cls = Unsigned(chunk, kClassification, i, ext ? 255 : 31);
    const unsigned flags = Unsigned(chunk, kClassificationFlags, i, ext ? 15 : 7);
    const int angle_field = layout_.standard[kScanAngle];
    const double angle_deg = angle_field >= 0 ? chunk.fields[angle_field].values[i] : 0.0;
    if (ext) {
      r[14] = static_cast<unsigned char>(rn | (nr << 4));
      const unsigned channel = Unsigned(chunk, kScannerChannel, i, 3);
      r[15] = static_cast<unsigned char>(flags | (channel << 4) | (dir << 6) | (edge << 7));
      r[16] = static_cast<unsigned char>(cls);
      r[17] = static_cast<unsigned char>(Unsigned(chunk, kUserData, i, 255));
      const double steps = std::nearbyint(angle_deg / kLasScanAngleStepDeg);
      if (!(steps >= -30000 && steps <= 30000))
        DoesNotFit("field 'scan_angle_deg'", angle_deg, point);
      Store<std::int16_t>(r + 18, static_cast<std::int16_t>(steps));
      Store<std::uint16_t>(r + 20,
                           static_cast<std::uint16_t>(Unsigned(chunk, kPointSourceId, i, 65535)));
    } else {
      r[14] = static_cast<unsigned char>(rn | (nr << 3) | (dir << 6) | (edge << 7));
      r[15] = static_cast<unsigned char>(cls | (flags << 5));
      const double rank = std::nearbyint(angle_deg);
      if (!(rank >= -90 && rank <= 90)) DoesNotFit("field 'scan_angle_deg'", angle_deg, point);
      r[16] = static_cast<unsigned char>(static_cast<std::int8_t>(rank));
      r[17] = static_cast<unsigned char>(Unsigned(chunk, kUserData, i, 255));
      Store<std::uint16_t>(r + 18,
                           static_cast<std::uint16_t>(Unsigned(chunk, kPointSourceId, i, 65535)));
    }
    if (layout_.format.gps_offset >= 0) {
      const int f = layout_.standard[kGpsTime];
      Store<double>(r + layout_.format.gps_offset, f >= 0 ? chunk.fields[f].values[i] : 0.0);
    }
    if (layout_.format.rgb_offset >= 0) {
      for (int c = 0; c < 3; ++c) {
        const unsigned v = chunk.has_colors() ? chunk.colors[i][c] * 257u : 0u;  // 255 -> 65535
        Store<std::uint16_t>(r + layout_.format.rgb_offset + 2 * c, static_cast<std::uint16_t>(v));
      }
    }
    if (layout_.format.nir_offset >= 0) {
      Store<std::uint16_t>(r + layout_.format.nir_offset,
                           static_cast<std::uint16_t>(Unsigned(chunk, kNir, i, 65535)));
    }
    for (const auto& e : layout_.extra) {
      const double v = e.normal_axis >= 0 ? static_cast<double>(chunk.normals[i][e.normal_axis])
                                          : chunk.fields[e.field].values[i];
      if (!FitsScalarType(v, e.type)) DoesNotFit("field '" + e.name + "'", v, point);
      StoreScalar(r + e.offset, e.type, v, ByteOrder::kLittle);
    }
  }

  tk::core::AtomicFile file_;
  std::string source_;
  Eigen::Vector3d origin_;
  LasLayout layout_;
  LasHeader header_;
  std::vector<unsigned char> vlr_;
  Eigen::Vector3d min_, max_;
  std::array<std::uint64_t, 15> by_return_{};
};

Eigen::Vector3d RoundToKm(const Eigen::Vector3d& v) {
  return (v / 1000.0).array().round() * 1000.0;
}

int FormatFromSchema(const PointCloudSchema& schema) {
  if (FindField(schema, "nir") >= 0) return 8;
  const bool gps = FindField(schema, "gps_time") >= 0;
  if (schema.colors) return gps ? 3 : 2;
  return gps ? 1 : 0;
}

void CheckOptions(const LasWriteOptions& options, const std::filesystem::path& path) {
  std::string why;
  if (!options.Check(&why)) throw UsageError(path.string() + ": " + why);
}

}  // namespace

std::unique_ptr<PointCloudStreamWriter::Sink> MakeLasStreamSink(const std::filesystem::path& path,
                                                                const PointCloudSchema& schema,
                                                                const LasWriteOptions& options) {
  CheckOptions(options, path);
  const int format = options.point_format >= 0 ? options.point_format : FormatFromSchema(schema);
  const Eigen::Vector3d offset = options.offset ? *options.offset : RoundToKm(schema.origin);
  return std::make_unique<LasStreamSink>(path, schema, options, format, offset);
}

}  // namespace detail

void WriteLas(const std::filesystem::path& path, const PointCloud& cloud,
              const LasWriteOptions& options, std::vector<std::string>* notes) {
  cloud.Validate(path.string());
  detail::CheckOptions(options, path);
  const auto schema = PointCloudSchema::Like(cloud);
  int format = options.point_format;
  if (format < 0) {
    format = detail::FormatFromSchema(schema);
    auto max_of = [&](const char* name) {
      const ScalarField* f = cloud.FindField(name);
      double m = 0;
      if (f != nullptr) {
        for (double v : f->values) m = std::max(m, v);
      }
      return m;
    };
    const ScalarField* cls = cloud.FindField("classification");
    const double max_class = cls ? max_of("classification") : max_of("label");
    const bool extended = max_class > 31 || max_of("return_number") > 7 ||
                          max_of("number_of_returns") > 7 || max_of("scanner_channel") > 0 ||
                          max_of("classification_flags") > 7;
    if (extended && format < 6) format = schema.colors ? 7 : 6;
  }
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  if (options.offset) {
    offset = *options.offset;
  } else if (!cloud.empty()) {
    Eigen::Vector3d lo = cloud.positions[0], hi = cloud.positions[0];
    for (const auto& p : cloud.positions) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    offset = detail::RoundToKm(cloud.origin + 0.5 * (lo + hi));
  }
  std::vector<std::string> local_notes;
  detail::LasStreamSink sink(path, schema, options, format, offset);
  sink.Append(cloud);
  sink.count = cloud.size();
  sink.Close();
  if (notes != nullptr) notes->insert(notes->end(), sink.notes.begin(), sink.notes.end());
}

}  // namespace tk::io
