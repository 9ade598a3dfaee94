#include "tk/io/point_cloud.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "tk/core/error.hpp"

namespace tk::io {
namespace {

TEST(PointCloud, FieldsAndValidation) {
  PointCloud cloud;
  cloud.positions = {{0, 0, 0}, {1, 2, 3}};
  auto& label = cloud.AddField("label", ScalarType::kUInt8, 1);
  EXPECT_EQ(label.values.size(), 2u);
  EXPECT_EQ(&cloud.AddField("label", ScalarType::kUInt8), cloud.FindField("label"));
  EXPECT_NO_THROW(cloud.Validate("t.ply"));
  cloud.positions[1].y() = std::nan("");
  EXPECT_THROW(cloud.Validate("t.ply"), tk::Error);
}

TEST(PointCloud, AddFieldReferencesSurviveFurtherFields) {
  PointCloud cloud;
  cloud.positions = {{0, 0, 0}};
  auto& first = cloud.AddField("region", ScalarType::kUInt8);
  for (int i = 0; i < 31; ++i) cloud.AddField("f" + std::to_string(i), ScalarType::kFloat32);
  first.values[0] = 7;  // would write freed memory if `fields` had moved
  EXPECT_EQ(cloud.FindField("region")->values[0], 7);
}

TEST(PointCloud, AddFieldReferencesSurviveOnACopiedCloud) {
  // A copy has capacity == size; with 3 fields in a vector of capacity 4 the old rule reserved
  // only when full, i.e. after the first reference was handed out.
  PointCloud source;
  source.positions = {{0, 0, 0}};
  for (int i = 0; i < 3; ++i) source.AddField("s" + std::to_string(i), ScalarType::kFloat32);
  PointCloud copy;
  copy.positions = source.positions;
  copy.fields.reserve(4);
  copy.fields = source.fields;
  auto& a = copy.AddField("a", ScalarType::kUInt8);
  auto& b = copy.AddField("b", ScalarType::kUInt8);
  a.values[0] = 3;
  b.values[0] = 4;
  EXPECT_EQ(copy.FindField("a")->values[0], 3);
  EXPECT_EQ(copy.FindField("b")->values[0], 4);
}

TEST(TriangleMesh, IndexOutOfRangeIsReported) {
  TriangleMesh mesh;
  mesh.vertices.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  mesh.faces = {{0, 1, 2}};
  EXPECT_NO_THROW(mesh.Validate("m.ply"));
  mesh.faces.push_back({0, 1, 3});
  try {
    mesh.Validate("m.ply");
    FAIL();
  } catch (const tk::Error& e) {
    EXPECT_NE(std::string(e.what()).find("m.ply"), std::string::npos);
  }
}

TEST(ScalarType, SizesAndNames) {
  EXPECT_EQ(ScalarTypeSize(ScalarType::kUInt16), 2u);
  EXPECT_STREQ(ScalarTypeName(ScalarType::kFloat64), "double");
}

}  // namespace
}  // namespace tk::io
