// PCD: round trips, hand-written PCL-style files (ascii rgb as float bits, COUNT > 1, padding),
// binary_compressed with literal runs and a back reference, and bad input.
#include "tk/io/pcd.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <string>

#include "expect_io_error.hpp"
#include "tk/testing/temp_dir.hpp"

namespace tk::io {
namespace {

using tk::testing::TempDir;
using tk::testing::WriteBytes;

PointCloud Sample() {
  PointCloud cloud;
  for (int i = 0; i < 50; ++i) {
    cloud.positions.emplace_back(static_cast<float>(i * 0.37), static_cast<float>(-i * 1.5), 2.0);
    cloud.normals.emplace_back(Eigen::Vector3f(1, static_cast<float>(i), 0).normalized());
    cloud.colors.push_back({{static_cast<std::uint8_t>(i * 5), 255, 7}});
  }
  cloud.AddField("label", ScalarType::kUInt8);
  cloud.AddField("region", ScalarType::kInt32);
  cloud.AddField("curvature", ScalarType::kFloat32);
  cloud.AddField("gps_time", ScalarType::kFloat64);
  for (int i = 0; i < 50; ++i) {
    cloud.fields[0].values[i] = i % 9;
    cloud.fields[1].values[i] = -i * 100000;
    cloud.fields[2].values[i] = static_cast<float>(1.0 / (i + 3));
    cloud.fields[3].values[i] = 1e9 + i * 1e-6;
  }
  return cloud;
}

TEST(Pcd, BinaryAndAsciiRoundTripsAreExact) {
  TempDir dir;
  const PointCloud cloud = Sample();
  for (bool ascii : {false, true}) {
    SCOPED_TRACE(ascii);
    PcdWriteOptions options;
    options.ascii = ascii;
    WritePcd(dir / "c.pcd", cloud, options);
    const PointCloud back = ReadPcd(dir / "c.pcd");
    EXPECT_EQ(back.positions, cloud.positions);
    EXPECT_EQ(back.normals, cloud.normals);
    EXPECT_EQ(back.colors, cloud.colors);
    ASSERT_EQ(back.fields.size(), cloud.fields.size());
    for (std::size_t f = 0; f < cloud.fields.size(); ++f) {
      EXPECT_EQ(back.fields[f].name, cloud.fields[f].name);
      EXPECT_EQ(back.fields[f].type, cloud.fields[f].type);
      EXPECT_EQ(back.fields[f].values, cloud.fields[f].values);
    }
  }
}

TEST(Pcd, UtmCoordinatesAreWrittenAsDoubleAndShiftedOnRead) {
  TempDir dir;
  PointCloud cloud;
  cloud.origin = {500000, 4000000, 100};
  cloud.positions = {{0.001, 0.002, 0.003}, {10.5, -3.25, 1}};
  WritePcd(dir / "utm.pcd", cloud);
  const PointCloud back = ReadPcd(dir / "utm.pcd");
  EXPECT_EQ(back.origin, Eigen::Vector3d(500000, 4000000, 100));
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(back.origin + back.positions[i], cloud.origin + cloud.positions[i]);
  }
}

TEST(Pcd, PclStyleAsciiWithFloatRgbCountsAndPadding) {
  TempDir dir;
  // rgb 0x00FF8001 stored as the float with those bits (what PCL writes for PointXYZRGB).
  const std::uint32_t packed = 0x00FF8001u;
  float as_float;
  std::memcpy(&as_float, &packed, 4);
  char rgb_text[64];
  std::snprintf(rgb_text, sizeof(rgb_text), "%.9g", static_cast<double>(as_float));
  WriteBytes(dir / "pcl.pcd",
             std::string("# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\n"
                         "FIELDS x y z rgb hist _\nSIZE 4 4 4 4 2 1\nTYPE F F F F U U\n"
                         "COUNT 1 1 1 1 3 1\nWIDTH 2\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\n"
                         "POINTS 2\nDATA ascii\n") +
                 "1 2 3 " + rgb_text + " 7 8 9 0\n4 5 6 16711680 1 2 3 0\n");
  const PointCloud cloud = ReadPcd(dir / "pcl.pcd");
  ASSERT_EQ(cloud.size(), 2u);
  EXPECT_EQ(cloud.positions[1], Eigen::Vector3d(4, 5, 6));
  EXPECT_EQ(cloud.colors[0], (Rgb8{{255, 128, 1}}));
  EXPECT_EQ(cloud.colors[1], (Rgb8{{255, 0, 0}}));  // the packed integer form
  ASSERT_EQ(cloud.fields.size(), 3u);               // hist_0..2; `_` is padding
  EXPECT_EQ(cloud.fields[2].name, "hist_2");
  EXPECT_EQ(cloud.fields[2].values, (std::vector<double>{9, 3}));
}

template <typename T>
void Append(std::string* s, T v) {
  s->append(reinterpret_cast<const char*>(&v), sizeof(T));
}

std::string CompressedPcd(const std::string& lzf, std::uint32_t declared) {
  std::string bytes =
      "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2\nHEIGHT 1\n"
      "POINTS 2\nDATA binary_compressed\n";
  Append<std::uint32_t>(&bytes, static_cast<std::uint32_t>(lzf.size()));
  Append<std::uint32_t>(&bytes, declared);
  return bytes + lzf;
}

TEST(Pcd, BinaryCompressedColumnsWithABackReference) {
  TempDir dir;
  // Columns x0 x1 | y0 y1 | z0 z1. x is a literal run of 8 bytes; y repeats x through a back
  // reference (length 8, distance 8: control (8 - 2) << 5, then distance - 1); z is a literal.
  std::string lzf;
  lzf += static_cast<char>(7);
  Append<float>(&lzf, 1.5f);
  Append<float>(&lzf, -2.0f);
  lzf += static_cast<char>(6 << 5);
  lzf += static_cast<char>(7);
  lzf += static_cast<char>(7);
  Append<float>(&lzf, 10.0f);
  Append<float>(&lzf, 20.0f);
  WriteBytes(dir / "c.pcd", CompressedPcd(lzf, 24));
  const PointCloud cloud = ReadPcd(dir / "c.pcd");
  ASSERT_EQ(cloud.size(), 2u);
  EXPECT_EQ(cloud.positions[0], Eigen::Vector3d(1.5, 1.5, 10));
  EXPECT_EQ(cloud.positions[1], Eigen::Vector3d(-2, -2, 20));

  std::string bad_ref = lzf;
  bad_ref[10] = static_cast<char>(40);  // distance 41 before the start
  WriteBytes(dir / "ref.pcd", CompressedPcd(bad_ref, 24));
  ExpectIoError([](const auto& p) { ReadPcd(p); }, dir / "ref.pcd",
                "back reference before the start");
  WriteBytes(dir / "size.pcd", CompressedPcd(lzf, 48));
  ExpectIoError([](const auto& p) { ReadPcd(p); }, dir / "size.pcd", "not 2 points of 12 bytes");
  WriteBytes(dir / "cut.pcd", CompressedPcd(lzf, 24).substr(0, 120));
  ExpectIoError([](const auto& p) { ReadPcd(p); }, dir / "cut.pcd", "runs past the end");
}

const std::string kHeader =
    "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nHEIGHT 1\nPOINTS 2\n";

void ExpectError(const std::filesystem::path& path, const std::string& what) {
  ExpectIoError([](const auto& p) { ReadPcd(p); }, path, what);
}

TEST(PcdBadInput, EveryProblemIsNamed) {
  TempDir dir;
  ExpectCommonBadFiles([](const auto& p) { ReadPcd(p); }, dir.path(), ".pcd", "ply\nformat\n",
                       "not a PCD file");
  auto check = [&](const std::string& name, const std::string& bytes, const std::string& what) {
    WriteBytes(dir / name, bytes);
    ExpectError(dir / name, what);
  };
  check("nodata.pcd", kHeader, "truncated PCD header");
  check("sizes.pcd", "FIELDS x y z\nSIZE 4 4\nTYPE F F F\nPOINTS 1\nDATA ascii\n1 2 3\n",
        "FIELDS, SIZE and TYPE list 3, 2 and 3 entries");
  check("type.pcd", "FIELDS x y z\nSIZE 4 4 3\nTYPE F F F\nPOINTS 1\nDATA ascii\n1 2 3\n",
        "unsupported TYPE F SIZE 3");
  check("data.pcd", kHeader + "DATA lzma\n", "unknown DATA 'lzma'");
  check("noxyz.pcd", "FIELDS x y\nSIZE 4 4\nTYPE F F\nPOINTS 1\nDATA ascii\n1 2\n",
        "no x, y and z");
  check("huge.pcd",
        "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nPOINTS 999999999999\nDATA binary\n" +
            std::string(24, '\0'),
        "declares 999999999999 points");
  check("short.pcd", kHeader + "DATA binary\n" + std::string(20, '\0'),
        "declares 2 points (at least 12 bytes each)");
  check("garbage.pcd", kHeader + "DATA ascii\n1 2 3\n1 x 3\n",
        "line 10: 'x' is not a number (field 'y')");
  check("few.pcd", kHeader + "DATA ascii\n1 2 3\n1 2\n\n\n", "line 10: too few values");
  check("nan.pcd", kHeader + "DATA ascii\n1 2 3\nnan 2 3\n", "point 1 has a NaN");
  std::string inf = kHeader + "DATA binary\n";
  for (float v : {1.0f, 2.0f, 3.0f, 1.0f, 2.0f, std::numeric_limits<float>::infinity()}) {
    Append<float>(&inf, v);
  }
  check("inf.pcd", inf, "point 1 has a NaN or infinite coordinate");
}

}  // namespace
}  // namespace tk::io
