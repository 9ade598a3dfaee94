// LAS: conformance on PDAL-written fixtures (shared datasets), round trips in every written point
// format, large coordinates, the stream writer, LAZ refusal and bad input.
#include "tk/io/las.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <map>
#include <string>

#include "expect_io_error.hpp"
#include "tk/core/error.hpp"
#include "tk/io/point_cloud_io.hpp"
#include "tk/io/point_cloud_stream.hpp"
#include "tk/testing/run_tool.hpp"
#include "tk/testing/temp_dir.hpp"

namespace tk::io {
namespace {

using tk::testing::ReadBytes;
using tk::testing::TempDir;
using tk::testing::WriteBytes;

// Quantisation: a coordinate is stored as the nearest multiple of the scale.
constexpr double kScale = 0.001;
constexpr double kQuantisation = 0.5 * kScale + 1e-9;

std::filesystem::path FixtureDir() {
  const auto shared = tk::testing::SharedDatasetsDir();
  if (shared.empty()) return {};
  const auto dir = shared / "las-pdal-fixtures" / "las";
  return std::filesystem::is_directory(dir) ? dir : std::filesystem::path();
}

std::vector<double> Values(const PointCloud& cloud, const std::string& name) {
  const ScalarField* f = cloud.FindField(name);
  return f ? f->values : std::vector<double>{};
}

// What the fixtures hold (read with a separate byte-level script when they were added): the same
// 10 points in every file, scale 0.01, offset 0, class ids below, intensity 0, one return each,
// gps_time and colours 0. v1dN is LAS 1.1, v2dN 1.2, v3dN 1.3, v4dN 1.4; N = point format.
TEST(LasFixtures, EveryPdalFileReadsWithTheSamePoints) {
  const auto dir = FixtureDir();
  if (dir.empty()) GTEST_SKIP() << "shared datasets not present";
  const std::vector<double> kClasses = {8, 0, 8, 6, 2, 0, 0, 9, 4, 3};
  const Eigen::Vector3d kMin(150.34, 90.73, 7.7), kMax(999.12, 802.41, 947.76);
  constexpr double kHeaderBoundsTolerance = 1e-9;  // header doubles vs X*0.01 products
  PointCloud first;
  int files = 0;
  for (const char* name :
       {"v1d0", "v1d1", "v1d2", "v1d3", "v2d0", "v2d1", "v2d2", "v2d3", "v3d0", "v3d1", "v3d2",
        "v3d3", "v4d0", "v4d1", "v4d2", "v4d3", "v4d6", "v4d7", "v4d8"}) {
    SCOPED_TRACE(name);
    const PointCloud cloud = ReadLas(dir / (std::string(name) + ".las"));
    const int format = name[3] - '0';
    ASSERT_EQ(cloud.size(), 10u);
    EXPECT_EQ(cloud.origin, Eigen::Vector3d::Zero());
    Eigen::Vector3d lo = cloud.positions[0], hi = lo;
    for (const auto& p : cloud.positions) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    EXPECT_LT((lo - kMin).cwiseAbs().maxCoeff(), kHeaderBoundsTolerance);
    EXPECT_LT((hi - kMax).cwiseAbs().maxCoeff(), kHeaderBoundsTolerance);
    EXPECT_NEAR(cloud.positions[0].x(), 999.12, kHeaderBoundsTolerance);
    EXPECT_NEAR(cloud.positions[1].z(), 7.7, kHeaderBoundsTolerance);
    EXPECT_EQ(Values(cloud, "classification"), kClasses);
    EXPECT_EQ(Values(cloud, "intensity"), std::vector<double>(10, 0));
    EXPECT_EQ(Values(cloud, "return_number"), std::vector<double>(10, 1));
    EXPECT_EQ(Values(cloud, "number_of_returns"), std::vector<double>(10, 1));
    const bool gps = format == 1 || format == 3 || format >= 6;
    const bool rgb = format == 2 || format == 3 || format == 7 || format == 8;
    EXPECT_EQ(cloud.FindField("gps_time") != nullptr, gps);
    EXPECT_EQ(cloud.has_colors(), rgb);
    EXPECT_EQ(cloud.FindField("nir") != nullptr, format == 8);
    EXPECT_EQ(cloud.FindField("user_data"), nullptr);  // all zero: left out
    if (files++ == 0) {
      first = cloud;
    } else {
      EXPECT_EQ(cloud.positions, first.positions);  // same integers, same scale
    }
  }
}

TEST(LasFixtures, LazIsRefusedWithAHint) {
  const auto dir = FixtureDir();
  if (dir.empty()) GTEST_SKIP() << "shared datasets not present";
  TempDir tmp;
  std::string bytes = ReadBytes(dir / "v2d1.las");
  bytes[104] = static_cast<char>(bytes[104] | 0x80);  // the LAZ compression bit
  WriteBytes(tmp / "c.las", bytes);
  try {
    ReadLas(tmp / "c.las");
    FAIL();
  } catch (const tk::Error& e) {
    EXPECT_NE(std::string(e.what()).find("compressed LAS (LAZ) is not supported; decompress with "
                                         "`laszip` or `pdal translate` first"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(ReadPointCloud(tmp / "c.laz"), tk::Error);
}

PointCloud Survey(std::size_t n, const Eigen::Vector3d& origin) {
  PointCloud cloud;
  cloud.origin = origin;
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i);
    cloud.positions.emplace_back(0.0137 * t, -0.021 * t, 3.0 + 0.5 * std::sin(t));
    cloud.colors.push_back({{static_cast<std::uint8_t>(i % 256), 0, 255}});
    cloud.normals.emplace_back(
        Eigen::Vector3f(0.1f * static_cast<float>(i % 5), 0, 1).normalized());
  }
  auto set = [&](const char* name, ScalarType type, auto f) {
    auto& field = cloud.AddField(name, type);
    for (std::size_t i = 0; i < n; ++i) field.values[i] = f(static_cast<double>(i));
  };
  set("intensity", ScalarType::kUInt16, [](double t) { return std::fmod(t * 397, 65536); });
  set("classification", ScalarType::kUInt8, [](double t) { return std::fmod(t, 19); });
  set("return_number", ScalarType::kUInt8, [](double t) { return 1 + std::fmod(t, 3); });
  set("number_of_returns", ScalarType::kUInt8, [](double) { return 3; });
  set("gps_time", ScalarType::kFloat64, [](double t) { return 3.5e8 + t * 1e-5; });
  set("curvature", ScalarType::kFloat32, [](double t) { return static_cast<float>(1 / (1 + t)); });
  set("region", ScalarType::kInt32, [](double t) { return -t; });
  return cloud;
}

void ExpectLasRoundTrip(const PointCloud& in, const PointCloud& out, bool colors) {
  ASSERT_EQ(out.size(), in.size());
  for (std::size_t i = 0; i < in.size(); ++i) {
    const Eigen::Vector3d d = (out.origin + out.positions[i]) - (in.origin + in.positions[i]);
    ASSERT_LT(d.cwiseAbs().maxCoeff(), kQuantisation) << "point " << i;
  }
  for (const char* name : {"intensity", "classification", "return_number", "number_of_returns",
                           "gps_time", "curvature", "region"}) {
    EXPECT_EQ(Values(out, name), Values(in, name)) << name;
  }
  EXPECT_EQ(out.FindField("curvature")->type, ScalarType::kFloat32);
  EXPECT_EQ(out.FindField("region")->type, ScalarType::kInt32);
  EXPECT_EQ(out.normals, in.normals);  // as nx ny nz extra bytes
  if (colors) {
    EXPECT_EQ(out.colors, in.colors);
  }
}

TEST(LasRoundTrip, EveryWrittenFormatKeepsFieldsColoursAndNormals) {
  TempDir dir;
  const PointCloud cloud = Survey(200, Eigen::Vector3d::Zero());
  for (int format : {1, 3, 6, 7, 8}) {
    SCOPED_TRACE(format);
    LasWriteOptions options;
    options.point_format = format;
    const auto path = dir / ("f" + std::to_string(format) + ".las");
    WriteLas(path, cloud, options);
    const std::string bytes = ReadBytes(path);
    EXPECT_EQ(static_cast<int>(bytes[104]), format);
    EXPECT_EQ(static_cast<int>(bytes[25]), format >= 6 ? 4 : 2);  // LAS 1.4 / 1.2
    ExpectLasRoundTrip(cloud, ReadLas(path), format == 3 || format >= 7);
  }
}

TEST(LasRoundTrip, ColoursAre16BitTimes257) {
  TempDir dir;
  PointCloud cloud;
  cloud.positions = {{0, 0, 0}, {1, 1, 1}};
  cloud.colors = {{{255, 1, 0}}, {{128, 64, 2}}};
  WriteLas(dir / "c.las", cloud);
  const std::string bytes = ReadBytes(dir / "c.las");
  EXPECT_EQ(static_cast<int>(bytes[104]), 2);  // colours without gps_time
  std::uint16_t red;
  std::memcpy(&red, bytes.data() + 227 + 20, 2);
  EXPECT_EQ(red, 65535);
  EXPECT_EQ(ReadLas(dir / "c.las").colors, cloud.colors);
}

TEST(LasRoundTrip, AutomaticFormatFollowsTheFields) {
  TempDir dir;
  PointCloud cloud;
  cloud.positions = {{0, 0, 0}};
  cloud.AddField("classification", ScalarType::kUInt8, 200);  // > 31: formats 6-8 only
  WriteLas(dir / "a.las", cloud);
  EXPECT_EQ(static_cast<int>(ReadBytes(dir / "a.las")[104]), 6);
  EXPECT_EQ(Values(ReadLas(dir / "a.las"), "classification"), std::vector<double>{200});
  cloud.AddField("nir", ScalarType::kUInt16, 4000);
  WriteLas(dir / "b.las", cloud);
  EXPECT_EQ(static_cast<int>(ReadBytes(dir / "b.las")[104]), 8);
  EXPECT_EQ(Values(ReadLas(dir / "b.las"), "nir"), std::vector<double>{4000});
}

TEST(LasRoundTrip, LabelBecomesClassificationWithANote) {
  TempDir dir;
  PointCloud cloud;
  cloud.positions = {{0, 0, 0}, {1, 0, 0}};
  cloud.AddField("label", ScalarType::kUInt8).values = {3, 7};
  std::vector<std::string> notes;
  WriteLas(dir / "l.las", cloud, {}, &notes);
  ASSERT_EQ(notes.size(), 1u);
  EXPECT_NE(notes[0].find("label"), std::string::npos);
  EXPECT_EQ(Values(ReadLas(dir / "l.las"), "classification"), (std::vector<double>{3, 7}));
}

TEST(LasRoundTrip, WithoutExtraBytesTheRestIsDroppedWithNotes) {
  TempDir dir;
  const PointCloud cloud = Survey(10, Eigen::Vector3d::Zero());
  LasWriteOptions options;
  options.extra_bytes = false;
  std::vector<std::string> notes;
  WriteLas(dir / "n.las", cloud, options, &notes);
  EXPECT_EQ(notes.size(), 5u);  // nx ny nz curvature region
  const PointCloud back = ReadLas(dir / "n.las");
  EXPECT_FALSE(back.has_normals());
  EXPECT_EQ(back.FindField("curvature"), nullptr);
  EXPECT_EQ(Values(back, "intensity"), Values(cloud, "intensity"));
}

TEST(LasRoundTrip, UtmCoordinatesKeepMillimetres) {
  TempDir dir;
  const PointCloud cloud = Survey(500, Eigen::Vector3d(500000, 4000000, 100));
  WriteLas(dir / "utm.las", cloud);
  const PointCloud back = ReadLas(dir / "utm.las");
  EXPECT_EQ(back.origin, Eigen::Vector3d(500000, 4000000, 0));  // the header offset
  ExpectLasRoundTrip(cloud, back, true);
  // Local positions are small, so float computations on them stay exact to the millimetre.
  EXPECT_LT(back.positions[0].cwiseAbs().maxCoeff(), 1000.0);
}

TEST(LasRoundTrip, ValuesThatDoNotFitAreErrors) {
  TempDir dir;
  PointCloud cloud;
  cloud.positions = {{0, 0, 0}};
  cloud.AddField("classification", ScalarType::kUInt8, 40);
  LasWriteOptions options;
  options.point_format = 1;
  EXPECT_THROW(WriteLas(dir / "c.las", cloud, options), tk::Error);
  cloud.fields.clear();
  cloud.positions.push_back({1e7, 0, 0});  // 10,000 km at 1 mm does not fit 32 bits
  EXPECT_THROW(WriteLas(dir / "far.las", cloud), tk::Error);
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
}

TEST(LasStream, ChunksWithPatchedHeader) {
  TempDir dir;
  const PointCloud chunk = Survey(1000, Eigen::Vector3d(500000, 4000000, 100));
  {
    PointCloudStreamWriter out(dir / "s.las", PointCloudSchema::Like(chunk));
    for (int i = 0; i < 3; ++i) out.Append(chunk);
    out.Close();
  }
  const PointCloud back = ReadLas(dir / "s.las");
  ASSERT_EQ(back.size(), 3000u);
  const std::string bytes = ReadBytes(dir / "s.las");
  std::uint32_t legacy_count;
  std::memcpy(&legacy_count, bytes.data() + 107, 4);
  EXPECT_EQ(legacy_count, 3000u);
  for (std::size_t i = 0; i < 1000; ++i) {
    const Eigen::Vector3d d =
        (back.origin + back.positions[2000 + i]) - (chunk.origin + chunk.positions[i]);
    ASSERT_LT(d.cwiseAbs().maxCoeff(), kQuantisation);
  }
  EXPECT_EQ(Values(back, "classification").back(),
            chunk.FindField("classification")->values.back());
}

// Reading in chunks gives the points, normals, colours and fields of the whole read, in order,
// with one origin; the chunks also keep the empty standard fields that ReadLas drops.
TEST(LasStream, ReadInChunksIsTheWholeReadInPieces) {
  TempDir dir;
  LasWriteOptions options;
  options.point_format = 3;  // colours and gps_time
  WriteLas(dir / "c.las", Survey(1000, Eigen::Vector3d(500000, 4000000, 100)), options);
  const PointCloud whole = ReadLas(dir / "c.las");
  std::vector<std::size_t> sizes;
  PointCloud joined;
  std::map<std::string, std::vector<double>> fields;
  const std::uint64_t n = ReadLasChunks(dir / "c.las", 300, [&](const PointCloud& chunk) {
    sizes.push_back(chunk.size());
    EXPECT_EQ(chunk.origin, whole.origin);
    EXPECT_EQ(chunk.FindField("user_data"), nullptr);  // all zero: dropped, as ReadLas drops it
    joined.positions.insert(joined.positions.end(), chunk.positions.begin(), chunk.positions.end());
    joined.normals.insert(joined.normals.end(), chunk.normals.begin(), chunk.normals.end());
    joined.colors.insert(joined.colors.end(), chunk.colors.begin(), chunk.colors.end());
    for (const auto& f : whole.fields) {
      const ScalarField* c = chunk.FindField(f.name);
      ASSERT_NE(c, nullptr) << f.name;
      auto& into = fields[f.name];
      into.insert(into.end(), c->values.begin(), c->values.end());
    }
  });
  EXPECT_EQ(n, 1000u);
  EXPECT_EQ(sizes, (std::vector<std::size_t>{300, 300, 300, 100}));
  EXPECT_EQ(joined.positions, whole.positions);
  EXPECT_EQ(joined.normals, whole.normals);
  EXPECT_EQ(joined.colors, whole.colors);
  for (const auto& f : whole.fields) EXPECT_EQ(fields[f.name], f.values) << f.name;
}

void ExpectError(const std::filesystem::path& path, const std::string& what) {
  ExpectIoError([](const auto& p) { ReadLas(p); }, path, what);
}

TEST(LasBadInput, EveryProblemIsNamed) {
  TempDir dir;
  ExpectCommonBadFiles([](const auto& p) { ReadLas(p); }, dir.path(), ".las",
                       "ply\nformat ascii 1.0\n", "not a LAS file");
  PointCloud cloud;
  cloud.positions = {{0, 0, 0}, {1, 2, 3}, {4, 5, 6}};
  WriteLas(dir / "good.las", cloud);
  const std::string good = ReadBytes(dir / "good.las");
  WriteBytes(dir / "header.las", good.substr(0, 100));
  ExpectError(dir / "header.las", "truncated LAS header");
  WriteBytes(dir / "body.las", good.substr(0, good.size() - 5));
  ExpectError(dir / "body.las", "declares 3 points");
  // Each case: bytes at an offset replaced in a good file.
  auto corrupt = [&](const std::string& name, std::size_t at, const std::string& bytes,
                     const std::string& what) {
    std::string bad = good;
    bad.replace(at, bytes.size(), bytes);
    WriteBytes(dir / name, bad);
    ExpectError(dir / name, what);
  };
  const std::uint32_t count = 4000000000u;
  corrupt("huge.las", 107, std::string(reinterpret_cast<const char*>(&count), 4),
          "declares 4000000000 points");
  corrupt("version.las", 25, "\x09", "unsupported LAS version 1.9");
  corrupt("format.las", 104, "\x2a", "unknown point data record format 42");
  corrupt("record.las", 105, std::string("\x0a\x00", 2), "point record length 10 is shorter");
  corrupt("vlr.las", 100, "\x03", "runs into the point data");  // three VLRs that are not there
  corrupt("scale.las", 131, std::string(8, '\0'), "bad scale or offset");
}

// An extra-bytes field of a reserved data type (31-255) has no known size: the file is refused,
// whole and chunked (it once read past the record: found by fuzzing).
TEST(LasBadInput, ReservedExtraBytesTypeIsNamed) {
  TempDir dir;
  PointCloud cloud;
  cloud.positions = {{0, 0, 0}, {1, 2, 3}, {4, 5, 6}};
  cloud.AddField("roughness", ScalarType::kFloat64, 0.5);
  WriteLas(dir / "good.las", cloud);
  std::string bytes = ReadBytes(dir / "good.las");
  // The descriptor's data type is 2 bytes after its start, the name 4 bytes after it.
  const std::size_t name = bytes.find("roughness");
  ASSERT_NE(name, std::string::npos);
  bytes[name - 2] = static_cast<char>(31);
  WriteBytes(dir / "reserved.las", bytes);
  ExpectError(dir / "reserved.las", "'roughness' has the reserved data type 31");
  EXPECT_THROW(ReadLasChunks(dir / "reserved.las", 2, [](const PointCloud&) {}), tk::Error);
}

}  // namespace
}  // namespace tk::io
