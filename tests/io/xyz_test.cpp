// XYZ / CSV text clouds: header and delimiter detection, column specs, round trips, bad input.
#include "tk/io/xyz.hpp"

#include <gtest/gtest.h>

#include <string>

#include "expect_io_error.hpp"
#include "tk/io/point_cloud_io.hpp"
#include "tk/testing/temp_dir.hpp"

namespace tk::io {
namespace {

using tk::testing::TempDir;
using tk::testing::WriteBytes;

TEST(Xyz, RoundTripKeepsEverythingWithTypesFromTheValues) {
  TempDir dir;
  PointCloud cloud;
  cloud.origin = {500000, 4000000, 100};
  for (int i = 0; i < 20; ++i) {
    cloud.positions.emplace_back(0.001 * i, -0.25 * i, 3.125);
    cloud.normals.emplace_back(Eigen::Vector3f(0, static_cast<float>(i), 1).normalized());
    cloud.colors.push_back({{static_cast<std::uint8_t>(i), 200, 255}});
  }
  cloud.AddField("label", ScalarType::kUInt8);
  cloud.AddField("intensity", ScalarType::kUInt16);
  cloud.AddField("curvature", ScalarType::kFloat64);
  for (int i = 0; i < 20; ++i) {
    cloud.fields[0].values[i] = i % 4;
    cloud.fields[1].values[i] = 1000 * i;
    cloud.fields[2].values[i] = 1.0 / (i + 1);
  }
  for (const char* name : {"c.xyz", "c.csv", "c.txt"}) {
    SCOPED_TRACE(name);
    WritePointCloud(dir / name, cloud);
    const PointCloud back = ReadPointCloud(dir / name);
    ASSERT_EQ(back.size(), 20u);
    EXPECT_EQ(back.origin, Eigen::Vector3d(500000, 4000000, 103));  // first point, whole metres
    for (int i = 0; i < 20; ++i) {
      EXPECT_EQ(back.origin + back.positions[i], cloud.origin + cloud.positions[i]);
    }
    EXPECT_EQ(back.normals, cloud.normals);
    EXPECT_EQ(back.colors, cloud.colors);
    ASSERT_EQ(back.fields.size(), 3u);
    EXPECT_EQ(back.fields[0].type, ScalarType::kUInt8);
    EXPECT_EQ(back.fields[1].type, ScalarType::kUInt16);
    EXPECT_EQ(back.fields[2].type, ScalarType::kFloat64);
    for (std::size_t f = 0; f < 3; ++f) EXPECT_EQ(back.fields[f].values, cloud.fields[f].values);
  }
}

TEST(Xyz, HeadersDelimitersAndColumnSpecs) {
  TempDir dir;
  WriteBytes(dir / "cc.txt", "//X,Y,Z,R,G,B,Intensity\n1,2,3,10,20,30,5\n4,5,6,40,50,60,7\n");
  PointCloud c = ReadXyz(dir / "cc.txt");
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c.colors[1], (Rgb8{{40, 50, 60}}));
  ASSERT_NE(c.FindField("Intensity"), nullptr);
  EXPECT_EQ(c.FindField("Intensity")->values, (std::vector<double>{5, 7}));

  WriteBytes(dir / "semi.csv", "# exported by a scanner\nx;y;z;label\n1;2;3;4\n\n5;6;7;8\n");
  c = ReadXyz(dir / "semi.csv");
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c.positions[1], Eigen::Vector3d(5, 6, 7));
  EXPECT_EQ(c.FindField("label")->values, (std::vector<double>{4, 8}));

  WriteBytes(dir / "tab.xyz", "1\t2\t3\t0.5\n4\t5\t6\t0.25\n");
  c = ReadXyz(dir / "tab.xyz");
  ASSERT_NE(c.FindField("field_3"), nullptr);  // no header: x y z field_3
  EXPECT_EQ(c.FindField("field_3")->values, (std::vector<double>{0.5, 0.25}));

  XyzReadOptions options;
  options.columns = {"z", "x", "y", "_", "label"};
  WriteBytes(dir / "spec.xyz", "3 1 2 99 7\n  6   4 5 99 8  \n");
  c = ReadXyz(dir / "spec.xyz", options);
  EXPECT_EQ(c.positions[0], Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(c.positions[1], Eigen::Vector3d(4, 5, 6));
  ASSERT_EQ(c.fields.size(), 1u);
  EXPECT_EQ(c.fields[0].name, "label");
}

void ExpectError(const std::filesystem::path& path, const std::string& what,
                 const XyzReadOptions& options = {}) {
  ExpectIoError([&](const auto& p) { ReadXyz(p, options); }, path, what);
}

TEST(XyzBadInput, EveryProblemIsNamed) {
  TempDir dir;
  ExpectCommonBadFiles([](const auto& p) { ReadXyz(p); }, dir.path(), ".xyz",
                       "ply\nformat ascii 1.0\n", "have no x, y and z");
  auto check = [&](const std::string& name, const std::string& bytes, const std::string& what) {
    WriteBytes(dir / name, bytes);
    ExpectError(dir / name, what);
  };
  check("garbage.xyz", "1 2 3\n4 five 6\n", "line 2: 'five' is not a number (column 'y')");
  check("count.xyz", "1 2 3\n4 5 6 7\n", "line 2: 4 values for 3 columns");
  check("nan.xyz", "x y z\n1 2 3\n1 nan 3\n", "line 3: point 1 has a NaN");
  check("inf.csv", "1,2,3\n1,2,inf\n", "line 2: point 1 has a NaN or infinite");
  check("colour.xyz", "x y z r g b\n1 2 3 300 0 0\n", "colour '300' is not an integer 0-255");
  check("comments.xyz", "# nothing here\n\n", "no data lines");
  check("twice.xyz", "x y z a a\n1 2 3 4 5\n", "column 'a' is named twice");
  XyzReadOptions options;
  options.columns = {"x", "y"};
  WriteBytes(dir / "spec.xyz", "1 2\n");
  ExpectError(dir / "spec.xyz", "have no x, y and z", options);
}

}  // namespace
}  // namespace tk::io
