// LAS public header block, point record layouts and the Extra Bytes VLR, shared by the reader and
// the writers (ASPRS LAS 1.4 R15, tables 3, 7-16 and 24). Private to tk_io.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "tk/io/point_cloud.hpp"

namespace tk::io::detail {

inline constexpr std::size_t kLasHeaderBytes12 = 227;  // LAS 1.0-1.2
inline constexpr std::size_t kLasHeaderBytes13 = 235;
inline constexpr std::size_t kLasHeaderBytes14 = 375;
inline constexpr std::size_t kLasVlrHeaderBytes = 54;
inline constexpr std::size_t kLasExtraBytesDescriptorBytes = 192;
inline constexpr std::uint16_t kLasExtraBytesRecordId = 4;
inline constexpr double kLasScanAngleStepDeg = 0.006;  // formats 6-10
inline constexpr std::uint16_t kLasWktEncodingBit = 16;

struct LasPointFormat {
  int id = 0;
  std::size_t bytes = 0;  // record bytes without extra bytes
  bool extended = false;  // formats 6-10: 4-bit returns, 8-bit classes, 16-bit scan angle
  int gps_offset = -1;    // byte offset in the record, -1 when absent
  int rgb_offset = -1;
  int nir_offset = -1;
};

// The per-point fields of the LAS record, by their PointCloud names. `drop_if_zero`: the reader
// leaves the field out when every point has 0 (auxiliary fields most files leave unset).
namespace las_fields {
enum LasStandardField : int {
  kIntensity,
  kReturnNumber,
  kNumberOfReturns,
  kClassification,
  kGpsTime,
  kNir,
  kScanAngle,
  kUserData,
  kPointSourceId,
  kScanDirection,
  kEdgeOfFlightLine,
  kClassificationFlags,
  kScannerChannel,
  kStandardCount
};
}  // namespace las_fields

struct LasStandardSpec {
  const char* name;
  ScalarType type;
  bool drop_if_zero;
};

inline constexpr LasStandardSpec kLasStandard[las_fields::kStandardCount] = {
    {"intensity", ScalarType::kUInt16, false},
    {"return_number", ScalarType::kUInt8, false},
    {"number_of_returns", ScalarType::kUInt8, false},
    {"classification", ScalarType::kUInt8, false},
    {"gps_time", ScalarType::kFloat64, false},
    {"nir", ScalarType::kUInt16, false},
    {"scan_angle_deg", ScalarType::kFloat32, true},
    {"user_data", ScalarType::kUInt8, true},
    {"point_source_id", ScalarType::kUInt16, true},
    {"scan_direction_flag", ScalarType::kUInt8, true},
    {"edge_of_flight_line", ScalarType::kUInt8, true},
    {"classification_flags", ScalarType::kUInt8, true},
    {"scanner_channel", ScalarType::kUInt8, true},
};

// Whether point format `f` has a slot for standard field `s`.
struct LasPointFormat;
bool LasFormatHas(const LasPointFormat& f, int s);

// Formats 0-10; false for other ids.
bool LasPointFormatInfo(int id, LasPointFormat* format);

struct LasHeader {
  std::uint8_t version_minor = 2;
  std::uint16_t file_source_id = 0;
  std::uint16_t global_encoding = 0;
  std::uint16_t header_bytes = kLasHeaderBytes12;
  std::uint32_t point_data_offset = kLasHeaderBytes12;
  std::uint32_t vlr_count = 0;
  std::uint8_t point_format_byte = 0;  // with the compression bits as stored
  std::uint16_t record_bytes = 20;
  std::uint64_t point_count = 0;
  std::array<std::uint64_t, 15> points_by_return{};
  Eigen::Vector3d scale = Eigen::Vector3d::Constant(0.001);
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  Eigen::Vector3d min = Eigen::Vector3d::Zero();
  Eigen::Vector3d max = Eigen::Vector3d::Zero();
  std::string system_id = "tunnelkit";
  std::string software = "tunnelkit";
};

// Parses the fixed header fields from `bytes` (at least 227 bytes; 375 for 1.4). The caller
// checks the signature and version first.
LasHeader ParseLasHeader(const unsigned char* bytes, std::size_t size);
// The header block as written: header_bytes long (227 for 1.2, 375 for 1.4).
std::vector<unsigned char> SerializeLasHeader(const LasHeader& header);

// One Extra Bytes descriptor. Data types 1-10 (uchar char ushort short ulong long ulonglong
// longlong float double); 64-bit integers are read as double.
struct LasExtraBytes {
  std::string name;
  std::uint8_t data_type = 0;  // 0: undocumented bytes (`bytes` of them)
  std::size_t bytes = 0;
  bool scaled = false;  // options bits 3/4: value = raw * scale + offset
  double scale = 1.0;
  double offset = 0.0;
};

// Type code of a ScalarType in the Extra Bytes VLR, and back (false for 64-bit integers, which
// the PointCloud cannot hold exactly: the reader keeps them as double).
std::uint8_t LasExtraBytesTypeOf(ScalarType type);
bool LasExtraBytesScalarType(std::uint8_t data_type, ScalarType* type);
std::size_t LasExtraBytesTypeSize(std::uint8_t data_type);  // 0 for unknown codes

std::vector<LasExtraBytes> ParseLasExtraBytes(const unsigned char* data, std::size_t size);
std::vector<unsigned char> SerializeLasExtraBytesVlr(const std::vector<LasExtraBytes>& fields);

}  // namespace tk::io::detail
