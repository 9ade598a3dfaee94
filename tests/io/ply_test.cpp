// PLY reading: round trips through the writer in every encoding, hand-written files with unusual
// layouts, and every kind of bad input.
#include "tk/io/ply.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <string>

#include "expect_io_error.hpp"
#include "tk/core/error.hpp"
#include "tk/io/point_cloud_stream.hpp"
#include "tk/testing/temp_dir.hpp"

namespace tk::io {
namespace {

using tk::testing::TempDir;
using tk::testing::WriteBytes;

// Float-stored values compare exactly after a float round trip of the same value.
PointCloud Sample(std::size_t n) {
  PointCloud cloud;
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i);
    cloud.positions.emplace_back(static_cast<float>(0.5 * t), static_cast<float>(-0.25 * t),
                                 static_cast<float>(t * t / 7.0));
    cloud.normals.emplace_back(Eigen::Vector3f(1, static_cast<float>(t), 2).normalized());
    cloud.colors.push_back({{static_cast<std::uint8_t>(i % 256), 17, 255}});
  }
  cloud.AddField("label", ScalarType::kUInt8);
  cloud.AddField("set_id", ScalarType::kInt32);
  cloud.AddField("intensity", ScalarType::kUInt16);
  cloud.AddField("curvature", ScalarType::kFloat32);
  cloud.AddField("gps_time", ScalarType::kFloat64);
  cloud.AddField("offset", ScalarType::kInt8);
  for (std::size_t i = 0; i < n; ++i) {
    cloud.fields[0].values[i] = static_cast<double>(i % 7);
    cloud.fields[1].values[i] = -static_cast<double>(i) * 1000;
    cloud.fields[2].values[i] = 65535 - static_cast<double>(i);
    cloud.fields[3].values[i] = static_cast<float>(1.0 / (1.0 + static_cast<double>(i)));
    cloud.fields[4].values[i] = 1e9 + 0.123456789 * static_cast<double>(i);
    cloud.fields[5].values[i] = -128 + static_cast<double>(i % 256);
  }
  return cloud;
}

void ExpectSameCloud(const PointCloud& a, const PointCloud& b) {
  ASSERT_EQ(a.size(), b.size());
  ASSERT_EQ(a.normals.size(), b.normals.size());
  ASSERT_EQ(a.colors.size(), b.colors.size());
  ASSERT_EQ(a.fields.size(), b.fields.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a.origin + a.positions[i], b.origin + b.positions[i]) << "point " << i;
    if (a.has_normals()) {
      ASSERT_EQ(a.normals[i], b.normals[i]) << "point " << i;
    }
    if (a.has_colors()) {
      ASSERT_EQ(a.colors[i], b.colors[i]) << "point " << i;
    }
  }
  for (std::size_t f = 0; f < a.fields.size(); ++f) {
    EXPECT_EQ(a.fields[f].name, b.fields[f].name);
    EXPECT_EQ(a.fields[f].type, b.fields[f].type);
    EXPECT_EQ(a.fields[f].values, b.fields[f].values) << a.fields[f].name;
  }
}

class PlyRoundTrip : public ::testing::TestWithParam<PlyEncoding> {};

TEST_P(PlyRoundTrip, IsExact) {
  TempDir dir;
  const PointCloud cloud = Sample(300);
  PlyWriteOptions options;
  options.encoding = GetParam();
  WritePly(dir / "c.ply", cloud, options);
  ExpectSameCloud(cloud, ReadPly(dir / "c.ply"));
}

TEST_P(PlyRoundTrip, MeshIsExact) {
  TempDir dir;
  TriangleMesh mesh;
  mesh.vertices = Sample(5);
  mesh.faces = {{0, 1, 2}, {2, 3, 4}, {4, 0, 2}};
  mesh.AddFaceField("set_id", ScalarType::kInt32).values = {3, -1, 7};
  mesh.AddFaceField("area", ScalarType::kFloat64).values = {0.5, 0.25, 1e-9};
  PlyWriteOptions options;
  options.encoding = GetParam();
  WritePlyMesh(dir / "m.ply", mesh, options);
  const TriangleMesh back = ReadPlyMesh(dir / "m.ply");
  ExpectSameCloud(mesh.vertices, back.vertices);
  EXPECT_EQ(back.faces, mesh.faces);
  ASSERT_EQ(back.face_fields.size(), 2u);
  EXPECT_EQ(back.face_fields[0].values, mesh.face_fields[0].values);
  EXPECT_EQ(back.face_fields[1].values, mesh.face_fields[1].values);
  // A cloud read of a mesh file takes the vertices only.
  EXPECT_EQ(ReadPly(dir / "m.ply").size(), 5u);
}

TEST_P(PlyRoundTrip, UtmCoordinatesAreExactInDouble) {
  TempDir dir;
  PointCloud cloud;
  cloud.origin = {500000, 4000000, 100};
  for (int i = 0; i < 100; ++i) cloud.positions.emplace_back(0.001 * i, -0.0007 * i, 0.01 * i);
  PlyWriteOptions options;
  options.encoding = GetParam();
  WritePly(dir / "utm.ply", cloud, options);
  const PointCloud back = ReadPly(dir / "utm.ply");
  EXPECT_EQ(back.coordinate_type, ScalarType::kFloat64);
  EXPECT_EQ(back.origin, Eigen::Vector3d(500000, 4000000, 100));  // whole metres at point 0
  for (int i = 0; i < 100; ++i) {
    // The global double written is origin + position; reading gives exactly that double back.
    EXPECT_EQ(back.origin + back.positions[i], cloud.origin + cloud.positions[i]);
  }
}

INSTANTIATE_TEST_SUITE_P(Encodings, PlyRoundTrip,
                         ::testing::Values(PlyEncoding::kBinaryLittleEndian,
                                           PlyEncoding::kBinaryBigEndian, PlyEncoding::kAscii));

// Chunks of a streamed read put together are the cloud ReadPly gives, in every encoding (ascii
// comes as one chunk), with one origin for all chunks of a UTM-size cloud.
TEST_P(PlyRoundTrip, ChunksConcatenateToTheWholeCloud) {
  TempDir dir;
  PointCloud cloud = Sample(2500);
  cloud.origin = {500000, 4000000, 100};
  PlyWriteOptions options;
  options.encoding = GetParam();
  WritePly(dir / "c.ply", cloud, options);
  const PointCloud whole = ReadPly(dir / "c.ply");
  std::vector<std::size_t> sizes;
  std::size_t next = 0;
  const std::uint64_t n = ReadPlyChunks(dir / "c.ply", 1000, [&](const PointCloud& chunk) {
    sizes.push_back(chunk.size());
    ASSERT_EQ(chunk.origin, whole.origin);
    ASSERT_EQ(chunk.fields.size(), whole.fields.size());
    for (std::size_t i = 0; i < chunk.size(); ++i, ++next) {
      ASSERT_EQ(chunk.positions[i], whole.positions[next]) << "point " << next;
      ASSERT_EQ(chunk.normals[i], whole.normals[next]) << "point " << next;
      ASSERT_EQ(chunk.colors[i], whole.colors[next]) << "point " << next;
      for (std::size_t f = 0; f < chunk.fields.size(); ++f) {
        ASSERT_EQ(chunk.fields[f].values[i], whole.fields[f].values[next]) << chunk.fields[f].name;
      }
    }
  });
  EXPECT_EQ(n, 2500u);
  EXPECT_EQ(next, 2500u);
  if (GetParam() == PlyEncoding::kAscii) {
    EXPECT_EQ(sizes, std::vector<std::size_t>({2500}));
  } else {
    EXPECT_EQ(sizes, std::vector<std::size_t>({1000, 1000, 500}));
  }
}

TEST(PlyReaderBadInput, NanInALaterChunkNamesItsIndexInTheFile) {
  TempDir dir;
  PointCloud cloud = Sample(2500);
  cloud.positions[1700].y() = std::numeric_limits<double>::quiet_NaN();
  PlyWriteOptions options;
  options.coordinates = CoordinatePrecision::kFloat64;
  std::string raw;
  {
    // The writer refuses NaN, so write finite values and patch point 1700's y in the bytes.
    PointCloud finite = cloud;
    finite.positions[1700].y() = 12345.0;
    WritePly(dir / "c.ply", finite, options);
  }
  std::string bytes = tk::testing::ReadBytes(dir / "c.ply");
  const double marker = 12345.0, nan = std::numeric_limits<double>::quiet_NaN();
  const std::string needle(reinterpret_cast<const char*>(&marker), sizeof marker);
  const auto at = bytes.find(needle);
  ASSERT_NE(at, std::string::npos);
  std::memcpy(&bytes[at], &nan, sizeof nan);
  WriteBytes(dir / "c.ply", bytes);
  try {
    ReadPlyChunks(dir / "c.ply", 1000, [](const PointCloud&) {});
    FAIL() << "no error";
  } catch (const tk::Error& e) {
    EXPECT_NE(std::string(e.what()).find("vertex 1700 has a NaN"), std::string::npos) << e.what();
  }
}

TEST(PlyReader, StreamWrittenFileReadsBack) {
  TempDir dir;
  const PointCloud chunk = Sample(1000);
  const auto schema = PointCloudSchema::Like(chunk);
  {
    PointCloudStreamWriter out(dir / "s.ply", schema);
    out.Append(chunk);
    out.Append(chunk);
    out.Close();
  }
  const PointCloud back = ReadPly(dir / "s.ply");
  ASSERT_EQ(back.size(), 2000u);
  EXPECT_EQ(back.positions[1999], chunk.positions[999]);
  EXPECT_EQ(back.fields[2].values[1500], chunk.fields[2].values[500]);
}

TEST(PlyReader, OtherNamesListsPolygonsAndUnknownElements) {
  TempDir dir;
  WriteBytes(
      dir / "odd.ply",
      "ply\r\nformat ascii 1.0\r\ncomment made by hand\r\n"
      "element camera 1\r\nproperty float view_x\r\nproperty list uchar int junk\r\n"
      "element vertex 4\r\nproperty double x\r\nproperty double y\r\nproperty double z\r\n"
      "property float normal_x\r\nproperty float normal_y\r\nproperty float normal_z\r\n"
      "property uchar r\r\nproperty uchar g\r\nproperty uchar b\r\nproperty float quality\r\n"
      "property list uchar float extra\r\n"
      "element face 2\r\nproperty list uchar uint vertex_index\r\nproperty uchar region\r\n"
      "end_header\r\n"
      "1.5 3 7 8 9\r\n"
      "0 0 0 0 0 1 10 20 30 0.5 2 1 2\r\n"
      "1 0 0 0 0 1 11 21 31 0.25 0\r\n"
      "\r\n"
      "1 1 0 0 0 1 12 22 32 0.125 1 9\r\n"
      "0 1 0 0 0 1 13 23 33 1 0\r\n"
      "4 0 1 2 3 5\r\n"
      "2 0 1 6\r\n");
  std::vector<std::string> notes;
  const TriangleMesh mesh = ReadPlyMesh(dir / "odd.ply", &notes);
  ASSERT_EQ(mesh.vertices.size(), 4u);
  EXPECT_EQ(mesh.vertices.coordinate_type, ScalarType::kFloat64);
  EXPECT_EQ(mesh.vertices.positions[2], Eigen::Vector3d(1, 1, 0));
  ASSERT_TRUE(mesh.vertices.has_normals());
  ASSERT_TRUE(mesh.vertices.has_colors());
  EXPECT_EQ(mesh.vertices.colors[3], (Rgb8{{13, 23, 33}}));
  ASSERT_EQ(mesh.vertices.fields.size(), 1u);  // `quality`; the `extra` list is skipped
  EXPECT_EQ(mesh.vertices.fields[0].values[2], 0.125);
  // The quad becomes a fan of two triangles with its region copied; the 2-gon is dropped.
  ASSERT_EQ(mesh.faces.size(), 2u);
  EXPECT_EQ(mesh.faces[0], Eigen::Vector3i(0, 1, 2));
  EXPECT_EQ(mesh.faces[1], Eigen::Vector3i(0, 2, 3));
  ASSERT_NE(mesh.FindFaceField("region"), nullptr);
  EXPECT_EQ(mesh.FindFaceField("region")->values, (std::vector<double>{5, 5}));
  EXPECT_EQ(notes.size(), 2u);
}

std::string BinaryHeader(const std::string& format, const std::string& elements) {
  return "ply\nformat " + format + " 1.0\n" + elements + "end_header\n";
}

template <typename T>
void Append(std::string* s, T v, bool big_endian = false) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  if (big_endian) std::reverse(b, b + sizeof(T));
  s->append(b, sizeof(T));
}

TEST(PlyReader, SkipsUnknownBinaryElementsOfBothKinds) {
  TempDir dir;
  for (const bool big : {false, true}) {
    std::string bytes =
        BinaryHeader(big ? "binary_big_endian" : "binary_little_endian",
                     "element fixed 2\nproperty short a\nproperty double b\n"
                     "element lists 2\nproperty list ushort short l\n"
                     "element vertex 2\nproperty float x\nproperty float y\nproperty float z\n"
                     "property ushort intensity\n");
    for (int i = 0; i < 2; ++i) {
      Append<std::int16_t>(&bytes, 1, big);
      Append<double>(&bytes, 2.0, big);
    }
    Append<std::uint16_t>(&bytes, 3, big);
    for (int i = 0; i < 3; ++i) Append<std::int16_t>(&bytes, 9, big);
    Append<std::uint16_t>(&bytes, 0, big);
    for (int i = 0; i < 2; ++i) {
      for (int k = 0; k < 3; ++k) Append<float>(&bytes, static_cast<float>(i * 10 + k), big);
      Append<std::uint16_t>(&bytes, static_cast<std::uint16_t>(40000 + i), big);
    }
    WriteBytes(dir / "skip.ply", bytes);
    const PointCloud cloud = ReadPly(dir / "skip.ply");
    ASSERT_EQ(cloud.size(), 2u);
    EXPECT_EQ(cloud.positions[1], Eigen::Vector3d(10, 11, 12));
    ASSERT_NE(cloud.FindField("intensity"), nullptr);
    EXPECT_EQ(cloud.FindField("intensity")->type, ScalarType::kUInt16);
    EXPECT_EQ(cloud.FindField("intensity")->values, (std::vector<double>{40000, 40001}));
  }
}

void ExpectError(const std::filesystem::path& path, const std::string& what, bool mesh = false) {
  if (mesh) {
    ExpectIoError([](const auto& p) { ReadPlyMesh(p); }, path, what);
  } else {
    ExpectIoError([](const auto& p) { ReadPly(p); }, path, what);
  }
}

const std::string kXyzFloat =
    "element vertex 2\nproperty float x\nproperty float y\nproperty float z\n";

TEST(PlyReaderBadInput, MissingEmptyAndWrongMagic) {
  TempDir dir;
  ExpectCommonBadFiles([](const auto& p) { ReadPly(p); }, dir.path(), ".ply",
                       "LASF\x01\x02 and more", "not a PLY file");
}

TEST(PlyReaderBadInput, TruncatedHeader) {
  TempDir dir;
  WriteBytes(dir / "t.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 2\nproperty fl");
  ExpectError(dir / "t.ply", "truncated PLY header");
}

TEST(PlyReaderBadInput, AbsurdHeaderLines) {
  TempDir dir;
  WriteBytes(dir / "type.ply",
             BinaryHeader("binary_little_endian", "element vertex 1\nproperty float128 x\n"));
  ExpectError(dir / "type.ply", "line 4: unknown property type 'float128'");
  WriteBytes(dir / "listcount.ply",
             BinaryHeader("binary_little_endian", kXyzFloat + "property list float int l\n"));
  ExpectError(dir / "listcount.ply", "bad list count type 'float'");
  WriteBytes(dir / "format.ply", BinaryHeader("binary_middle_endian", kXyzFloat));
  ExpectError(dir / "format.ply", "unknown format");
  WriteBytes(dir / "count.ply", BinaryHeader("ascii", "element vertex -3\n"));
  ExpectError(dir / "count.ply", "bad element count");
  WriteBytes(dir / "orphan.ply", "ply\nformat ascii 1.0\nproperty float x\nend_header\n");
  ExpectError(dir / "orphan.ply", "property before any element");
  WriteBytes(
      dir / "noxyz.ply",
      BinaryHeader("ascii", "element vertex 1\nproperty float x\nproperty float y\n") + "1 2\n");
  ExpectError(dir / "noxyz.ply", "no x, y and z");
  WriteBytes(dir / "novertex.ply", BinaryHeader("ascii", "element face 0\n"));
  ExpectError(dir / "novertex.ply", "no vertex element");
}

TEST(PlyReaderBadInput, CountLargerThanTheFileIsCaughtBeforeAllocating) {
  TempDir dir;
  WriteBytes(dir / "huge.ply",
             BinaryHeader("binary_little_endian",
                          "element vertex 18446744073709551615\nproperty float x\n"
                          "property float y\nproperty float z\n") +
                 std::string(24, '\0'));
  ExpectError(dir / "huge.ply", "declares 18446744073709551615 records");
  WriteBytes(dir / "huge_ascii.ply", BinaryHeader("ascii",
                                                  "element vertex 4000000000\nproperty float x\n"
                                                  "property float y\nproperty float z\n") +
                                         "1 2 3\n");
  ExpectError(dir / "huge_ascii.ply", "declares 4000000000 records");
  std::string list =
      BinaryHeader("binary_little_endian",
                   kXyzFloat + "element face 1\nproperty list uint int vertex_indices\n");
  list += std::string(24, '\0');
  Append<std::uint32_t>(&list, 0xFFFFFFF0u);
  WriteBytes(dir / "list.ply", list);
  ExpectError(dir / "list.ply", "runs past the end of the file", /*mesh=*/true);
}

TEST(PlyReaderBadInput, TruncatedBody) {
  TempDir dir;
  WriteBytes(dir / "bin.ply",
             BinaryHeader("binary_little_endian", kXyzFloat) + std::string(20, '\0'));
  ExpectError(dir / "bin.ply", "declares 2 records");
  std::string faces =
      BinaryHeader("binary_little_endian",
                   kXyzFloat + "element face 2\nproperty list uchar int vertex_indices\n");
  faces += std::string(24, '\0');
  faces += std::string("\x03\x00\x00\x00\x00\x01\x00\x00\x00\x01\x00\x00\x00\x03\x00", 15);
  WriteBytes(dir / "faces.ply", faces);
  ExpectError(dir / "faces.ply", "runs past the end of the file", /*mesh=*/true);
  WriteBytes(dir / "ascii.ply", BinaryHeader("ascii", kXyzFloat) + "1 2 3\n");
  ExpectError(dir / "ascii.ply", "declares 2 records");
  WriteBytes(dir / "ascii2.ply",
             BinaryHeader("ascii", kXyzFloat) + "1 2 3\n\n\n\n\n\n\n\n\n\n\n\n");
  ExpectError(dir / "ascii2.ply", "truncated: element 'vertex' ends after 1 of 2 records");
}

TEST(PlyReaderBadInput, GarbageInAscii) {
  TempDir dir;
  WriteBytes(dir / "g.ply", BinaryHeader("ascii", kXyzFloat) + "1 2 3\n1 two 3\n");
  ExpectError(dir / "g.ply", "line 9: 'two' is not a number (property 'y')");
  WriteBytes(dir / "few.ply", BinaryHeader("ascii", kXyzFloat) + "1 2 3\n1 2\n\n\n\n\n\n\n");
  ExpectError(dir / "few.ply", "line 9: too few values");
  WriteBytes(dir / "many.ply", BinaryHeader("ascii", kXyzFloat) + "1 2 3 4\n1 2 3\n");
  ExpectError(dir / "many.ply", "line 8: unexpected extra value '4'");
  WriteBytes(dir / "colour.ply",
             BinaryHeader("ascii",
                          "element vertex 1\nproperty float x\nproperty float y\n"
                          "property float z\nproperty uchar red\nproperty uchar green\n"
                          "property uchar blue\n") +
                 "1 2 3 300 0 0\n");
  ExpectError(dir / "colour.ply", "colour value 300");
  WriteBytes(dir / "index.ply",
             BinaryHeader("ascii",
                          kXyzFloat + "element face 1\nproperty list uchar int vertex_indices\n") +
                 "0 0 0\n1 1 1\n3 0 1 -1\n");
  ExpectError(dir / "index.ply", "bad vertex index", /*mesh=*/true);
  WriteBytes(dir / "range.ply",
             BinaryHeader("ascii",
                          kXyzFloat + "element face 1\nproperty list uchar int vertex_indices\n") +
                 "0 0 0\n1 1 1\n3 0 1 2\n");
  ExpectError(dir / "range.ply", "refers to vertex 2", /*mesh=*/true);
}

TEST(PlyReaderBadInput, NanAndInfiniteCoordinates) {
  TempDir dir;
  WriteBytes(dir / "nan.ply", BinaryHeader("ascii", kXyzFloat) + "1 2 3\nnan 2 3\n");
  ExpectError(dir / "nan.ply", "vertex 1 has a NaN or infinite coordinate");
  std::string bin = BinaryHeader("binary_little_endian", kXyzFloat);
  Append<float>(&bin, 1);
  Append<float>(&bin, std::numeric_limits<float>::infinity());
  for (int i = 0; i < 4; ++i) Append<float>(&bin, 0);
  WriteBytes(dir / "inf.ply", bin);
  ExpectError(dir / "inf.ply", "vertex 0 has a NaN or infinite coordinate");
}

}  // namespace
}  // namespace tk::io
