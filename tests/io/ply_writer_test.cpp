// PLY writer: exact header text and record bytes, large-coordinate precision, the stream writer's
// patched count, and atomicity. Reading back is covered in ply_test.cpp.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <string>

#include "tk/core/error.hpp"
#include "tk/io/ply.hpp"
#include "tk/io/point_cloud_stream.hpp"
#include "tk/testing/temp_dir.hpp"

namespace tk::io {
namespace {

using tk::testing::ReadBytes;
using tk::testing::TempDir;

PointCloud TwoPoints() {
  PointCloud cloud;
  cloud.origin = {10, 20, 30};
  cloud.positions = {{1, 2, 3}, {-1, -2, -3}};
  cloud.normals = {{0, 0, 1}, {1, 0, 0}};
  cloud.colors = {{{255, 128, 0}}, {{1, 2, 3}}};
  cloud.AddField("label", ScalarType::kUInt8, 7);
  cloud.AddField("curvature", ScalarType::kFloat32, 0.25);
  return cloud;
}

std::string BodyOf(const std::string& bytes) {
  const auto end = bytes.find("end_header\n");
  EXPECT_NE(end, std::string::npos);
  return bytes.substr(end + std::strlen("end_header\n"));
}

template <typename T>
T At(const std::string& body, std::size_t offset) {
  T v;
  std::memcpy(&v, body.data() + offset, sizeof(T));
  return v;
}

TEST(PlyWriter, BinaryLittleEndianHeaderAndRecords) {
  TempDir dir;
  WritePly(dir / "a.ply", TwoPoints());
  const std::string bytes = ReadBytes(dir / "a.ply");
  const std::string header =
      "ply\nformat binary_little_endian 1.0\ncomment written by tunnelkit\n"
      "element vertex 2\nproperty float x\nproperty float y\nproperty float z\n"
      "property float nx\nproperty float ny\nproperty float nz\n"
      "property uchar red\nproperty uchar green\nproperty uchar blue\n"
      "property uchar label\nproperty float curvature\nend_header\n";
  EXPECT_EQ(bytes.substr(0, header.size()), header);
  const std::string body = BodyOf(bytes);
  constexpr std::size_t kStride = 12 + 12 + 3 + 1 + 4;
  ASSERT_EQ(body.size(), 2 * kStride);
  EXPECT_EQ(At<float>(body, 0), 11.0f);  // origin added back
  EXPECT_EQ(At<float>(body, 4), 22.0f);
  EXPECT_EQ(At<float>(body, kStride + 8), 27.0f);
  EXPECT_EQ(At<float>(body, 20), 1.0f);  // nz of point 0
  EXPECT_EQ(static_cast<unsigned char>(body[24]), 255);
  EXPECT_EQ(static_cast<unsigned char>(body[25]), 128);
  EXPECT_EQ(static_cast<unsigned char>(body[27]), 7);
  EXPECT_EQ(At<float>(body, 28), 0.25f);
}

TEST(PlyWriter, AsciiIsShortestExactText) {
  TempDir dir;
  PlyWriteOptions options;
  options.encoding = PlyEncoding::kAscii;
  PointCloud cloud;
  cloud.positions = {{0.1, 2, -3.5}};
  cloud.coordinate_type = ScalarType::kFloat64;
  cloud.AddField("intensity", ScalarType::kUInt16, 65535);
  WritePly(dir / "a.ply", cloud, options);
  const std::string bytes = ReadBytes(dir / "a.ply");
  EXPECT_NE(bytes.find("format ascii 1.0\n"), std::string::npos);
  EXPECT_NE(bytes.find("property double x\n"), std::string::npos);
  EXPECT_EQ(BodyOf(bytes), "0.1 2 -3.5 65535\n");
}

TEST(PlyWriter, LargeCoordinatesAreWrittenAsDouble) {
  TempDir dir;
  PointCloud cloud;
  cloud.origin = {500000, 4000000, 100};
  cloud.positions = {{0.001, 0.002, 0.003}};
  WritePly(dir / "utm.ply", cloud);
  const std::string bytes = ReadBytes(dir / "utm.ply");
  EXPECT_NE(bytes.find("property double x\n"), std::string::npos);
  const std::string body = BodyOf(bytes);
  ASSERT_EQ(body.size(), 24u);
  EXPECT_EQ(At<double>(body, 0), 500000.0 + 0.001);
  EXPECT_EQ(At<double>(body, 8), 4000000.0 + 0.002);
}

TEST(PlyWriter, BigEndianSwapsBytes) {
  TempDir dir;
  PlyWriteOptions options;
  options.encoding = PlyEncoding::kBinaryBigEndian;
  PointCloud cloud;
  cloud.positions = {{1, 0, 0}};
  WritePly(dir / "be.ply", cloud, options);
  const std::string body = BodyOf(ReadBytes(dir / "be.ply"));
  ASSERT_EQ(body.size(), 12u);
  EXPECT_EQ(body.substr(0, 4), std::string("\x3f\x80\x00\x00", 4));  // 1.0f big-endian
}

TEST(PlyWriter, MeshFacesAndFaceFields) {
  TempDir dir;
  TriangleMesh mesh;
  mesh.vertices.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  mesh.faces = {{0, 1, 2}};
  mesh.AddFaceField("set_id", ScalarType::kInt32, 4);
  PlyWriteOptions options;
  options.encoding = PlyEncoding::kAscii;
  WritePlyMesh(dir / "m.ply", mesh, options);
  const std::string bytes = ReadBytes(dir / "m.ply");
  EXPECT_NE(bytes.find("element face 1\nproperty list uchar int vertex_indices\n"
                       "property int set_id\nend_header\n"),
            std::string::npos);
  EXPECT_EQ(BodyOf(bytes), "0 0 0\n1 0 0\n0 1 0\n3 0 1 2 4\n");
}

TEST(PlyWriter, FieldValueThatDoesNotFitIsAnErrorAndLeavesNoFile) {
  TempDir dir;
  PointCloud cloud;
  cloud.positions = {{0, 0, 0}, {1, 1, 1}};
  cloud.AddField("label", ScalarType::kUInt8).values[1] = 300;
  try {
    WritePly(dir / "bad.ply", cloud);
    FAIL() << "expected an error";
  } catch (const tk::Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("bad.ply"), std::string::npos) << what;
    EXPECT_NE(what.find("label"), std::string::npos) << what;
  }
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
}

TEST(PlyWriter, NanCoordinateIsAnError) {
  TempDir dir;
  PointCloud cloud;
  cloud.positions = {{0, std::nan(""), 0}};
  EXPECT_THROW(WritePly(dir / "nan.ply", cloud), tk::Error);
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
}

TEST(PlyStreamWriter, PatchesTheCountAndKeepsTheHeaderLength) {
  TempDir dir;
  PointCloud chunk;
  chunk.positions = {{1, 2, 3}, {4, 5, 6}, {7, 8, 9}};
  chunk.AddField("label", ScalarType::kUInt8);
  chunk.FindField("label")->values = {1, 2, 3};
  const auto schema = PointCloudSchema::Like(chunk);
  {
    PointCloudStreamWriter out(dir / "s.ply", schema);
    for (int i = 0; i < 4; ++i) out.Append(chunk);
    EXPECT_EQ(out.count(), 12u);
    out.Close();
  }
  const std::string bytes = ReadBytes(dir / "s.ply");
  EXPECT_NE(bytes.find("\nelement vertex 12\n"), std::string::npos);
  const std::string body = BodyOf(bytes);
  ASSERT_EQ(body.size(), 12u * 13u);
  EXPECT_EQ(At<float>(body, 13 * 11 + 8), 9.0f);
  EXPECT_EQ(body[13 * 11 + 12], 3);
  // The same header as an in-memory write apart from the padding comment.
  PointCloud whole;
  whole.AddField("label", ScalarType::kUInt8);
  for (int i = 0; i < 4; ++i) {
    whole.positions.insert(whole.positions.end(), chunk.positions.begin(), chunk.positions.end());
    auto& v = whole.FindField("label")->values;
    v.insert(v.end(), {1, 2, 3});
  }
  WritePly(dir / "w.ply", whole);
  EXPECT_EQ(BodyOf(ReadBytes(dir / "w.ply")), body);
}

TEST(PlyStreamWriter, WithoutCloseLeavesNothing) {
  TempDir dir;
  PointCloudSchema schema;
  PointCloud chunk;
  chunk.positions = {{1, 2, 3}};
  {
    PointCloudStreamWriter out(dir / "s.ply", schema);
    out.Append(chunk);
  }
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
}

TEST(PlyStreamWriter, ChunkWithAnotherSchemaIsRejected) {
  TempDir dir;
  PointCloudSchema schema;
  PointCloud chunk;
  chunk.positions = {{1, 2, 3}};
  chunk.AddField("label", ScalarType::kUInt8);
  PointCloudStreamWriter out(dir / "s.ply", schema);
  EXPECT_THROW(out.Append(chunk), tk::Error);
  chunk.fields.clear();
  chunk.origin = {1, 0, 0};
  EXPECT_THROW(out.Append(chunk), tk::Error);
}

TEST(PlyStreamWriter, LargeOriginGivesDoubleCoordinates) {
  TempDir dir;
  PointCloudSchema schema;
  schema.origin = {500000, 4000000, 100};
  PointCloud chunk;
  chunk.origin = schema.origin;
  chunk.positions = {{0.25, 0.5, 0.75}};
  PointCloudStreamWriter out(dir / "s.ply", schema);
  out.Append(chunk);
  out.Close();
  const std::string bytes = ReadBytes(dir / "s.ply");
  EXPECT_NE(bytes.find("property double x\n"), std::string::npos);
  EXPECT_EQ(At<double>(BodyOf(bytes), 8), 4000000.5);
}

}  // namespace
}  // namespace tk::io
