// Chunked reading (ReadPointCloudChunks) against the whole-file read, for every format: the same
// points in the same order, one origin for every chunk, the same fields, and O(chunk) pieces for
// the formats that stream.
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <string>
#include <vector>

#include "tk/core/error.hpp"
#include "tk/io/point_cloud_io.hpp"
#include "tk/testing/temp_dir.hpp"

namespace tk::io {
namespace {

namespace fs = std::filesystem;
using tk::testing::TempDir;

// UTM-size coordinates (the readers shift them to an origin), normals, colours and fields whose
// values change along the cloud; `source_id_at` is the only point with a non-zero
// point_source_id (LAS leaves a field out when it is all zero: every chunk must keep it).
PointCloud UtmSample(std::size_t n, std::size_t source_id_at) {
  PointCloud cloud;
  cloud.origin = Eigen::Vector3d(512000, 4300000, 250);
  cloud.coordinate_type = ScalarType::kFloat64;
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i);
    cloud.positions.emplace_back(0.125 * t, -0.25 * t, 0.001 * t * t);
    cloud.normals.emplace_back(Eigen::Vector3f(1, static_cast<float>(t), 2).normalized());
    cloud.colors.push_back({{static_cast<std::uint8_t>(i % 256), 17, 255}});
  }
  cloud.AddField("intensity", ScalarType::kUInt16);
  cloud.AddField("classification", ScalarType::kUInt8);
  cloud.AddField("point_source_id", ScalarType::kUInt16);
  for (std::size_t i = 0; i < n; ++i) {
    cloud.fields[0].values[i] = static_cast<double>((i * 37) % 65536);
    cloud.fields[1].values[i] = static_cast<double>(i % 7);
  }
  cloud.fields[2].values[source_id_at] = 9;
  return cloud;
}

struct Chunks {
  std::uint64_t count = 0;
  std::vector<PointCloud> pieces;
};

Chunks ReadChunks(const fs::path& path, std::size_t chunk_points) {
  Chunks out;
  out.count = ReadPointCloudChunks(path, chunk_points, [&](const PointCloud& c) { out.pieces.push_back(c); });
  return out;
}

// The chunks, one after the other, are `whole`; every chunk carries whole's origin and fields.
void ExpectChunksAreTheWhole(const PointCloud& whole, const Chunks& chunks, bool same_field_types) {
  std::size_t next = 0;
  for (const PointCloud& c : chunks.pieces) {
    ASSERT_EQ(c.origin, whole.origin);
    ASSERT_EQ(c.fields.size(), whole.fields.size());
    ASSERT_EQ(c.normals.size(), whole.normals.empty() ? 0 : c.size());
    ASSERT_EQ(c.colors.size(), whole.colors.empty() ? 0 : c.size());
    for (std::size_t f = 0; f < c.fields.size(); ++f) {
      ASSERT_EQ(c.fields[f].name, whole.fields[f].name);
      if (same_field_types) {
        EXPECT_EQ(c.fields[f].type, whole.fields[f].type) << c.fields[f].name;
      }
    }
    for (std::size_t i = 0; i < c.size(); ++i, ++next) {
      ASSERT_LT(next, whole.size());
      ASSERT_EQ(c.positions[i], whole.positions[next]) << "point " << next;
      if (!c.normals.empty()) {
        ASSERT_EQ(c.normals[i], whole.normals[next]) << "point " << next;
      }
      if (!c.colors.empty()) {
        ASSERT_EQ(c.colors[i], whole.colors[next]) << "point " << next;
      }
      for (std::size_t f = 0; f < c.fields.size(); ++f) {
        ASSERT_EQ(c.fields[f].values[i], whole.fields[f].values[next]) << c.fields[f].name << " " << next;
      }
    }
  }
  EXPECT_EQ(next, whole.size());
  EXPECT_EQ(chunks.count, whole.size());
}

class CloudChunks : public ::testing::TestWithParam<const char*> {};

TEST_P(CloudChunks, ChunksAreTheWholeCloudInPieces) {
  TempDir dir;
  const fs::path path = dir / (std::string("c") + GetParam());
  const PointCloud written = UtmSample(2500, 2400);
  WritePointCloud(path, written);
  const PointCloud whole = ReadPointCloud(path);
  ASSERT_EQ(whole.size(), 2500u);
  const Chunks chunks = ReadChunks(path, 1000);
  // Text fields are typed by all their values in a whole read, as double in chunks.
  const bool text = path.extension() == ".xyz" || path.extension() == ".csv";
  ExpectChunksAreTheWhole(whole, chunks, !text);
  std::vector<std::size_t> sizes;
  for (const auto& c : chunks.pieces) sizes.push_back(c.size());
  EXPECT_EQ(sizes, std::vector<std::size_t>({1000, 1000, 500}));
  if (path.extension() == ".las") {
    // Set in the last chunk only, and still a field of the first.
    EXPECT_NE(chunks.pieces.front().FindField("point_source_id"), nullptr);
  }
  // Coordinates stay exact: the global position of the last point.
  const PointCloud& last = chunks.pieces.back();
  const Eigen::Vector3d global = last.origin + last.positions.back();
  EXPECT_NEAR(global.x(), 512000 + 0.125 * 2499, 1e-3);
  EXPECT_NEAR(global.y(), 4300000 - 0.25 * 2499, 1e-3);
}

INSTANTIATE_TEST_SUITE_P(EveryFormat, CloudChunks, ::testing::Values(".ply", ".las", ".pcd", ".xyz", ".csv"),
                         [](const ::testing::TestParamInfo<const char*>& param) {
                           return std::string(param.param + 1);
                         });

// The text formats can hold a NaN coordinate (PLY's chunked case: ply_test).
TEST(CloudChunks, NanInALaterChunkNamesItsPointInTheFile) {
  for (const char* extension : {".xyz", ".csv", ".pcd"}) {
    SCOPED_TRACE(extension);
    TempDir dir;
    const fs::path path = dir / (std::string("c") + extension);
    PointCloudWriteOptions text;
    text.pcd.ascii = true;
    WritePointCloud(path, UtmSample(2500, 0), text);
    // Replace the x of point 1700 (data line 1701) by nan.
    std::string body;
    {
      std::ifstream in(path);
      body.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    }
    std::size_t header_lines = 0;
    for (std::size_t at = 0;;) {
      const std::size_t eol = body.find('\n', at);
      const std::string line = body.substr(at, eol - at);
      if (!line.empty() && (std::isdigit(static_cast<unsigned char>(line[0])) || line[0] == '-')) break;
      ++header_lines;
      at = eol + 1;
    }
    std::size_t at = 0;
    for (std::size_t l = 0; l < header_lines + 1700; ++l) at = body.find('\n', at) + 1;
    body.replace(at, body.find_first_of(" ,", at) - at, "nan");
    {
      std::ofstream out(path, std::ios::binary | std::ios::trunc);
      out << body;
    }
    try {
      ReadChunks(path, 1000);
      ADD_FAILURE() << "no error";
    } catch (const tk::Error& e) {
      EXPECT_NE(std::string(e.what()).find("point 1700 has a NaN"), std::string::npos) << e.what();
    }
  }
}

// A binary_compressed PCD of x y z floats whose LZF block is all literal runs (32 bytes at most).
std::string CompressedPcd(const std::vector<Eigen::Vector3f>& points) {
  std::string columns;
  for (int axis = 0; axis < 3; ++axis) {
    for (const auto& p : points) columns.append(reinterpret_cast<const char*>(&p[axis]), 4);
  }
  std::string lzf;
  for (std::size_t at = 0; at < columns.size(); at += 32) {
    const std::size_t n = std::min<std::size_t>(32, columns.size() - at);
    lzf += static_cast<char>(n - 1);
    lzf += columns.substr(at, n);
  }
  const std::string count = std::to_string(points.size());
  std::string bytes = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH " + count +
                      "\nHEIGHT 1\nPOINTS " + count + "\nDATA binary_compressed\n";
  const auto append32 = [&](std::uint32_t v) { bytes.append(reinterpret_cast<const char*>(&v), 4); };
  append32(static_cast<std::uint32_t>(lzf.size()));
  append32(static_cast<std::uint32_t>(columns.size()));
  return bytes + lzf;
}

TEST(CloudChunks, AsciiPcdStreamsAndCompressedPcdComesWhole) {
  TempDir dir;
  PointCloudWriteOptions ascii;
  ascii.pcd.ascii = true;
  WritePointCloud(dir / "a.pcd", UtmSample(2500, 0), ascii);
  const Chunks streamed = ReadChunks(dir / "a.pcd", 1000);
  ExpectChunksAreTheWhole(ReadPointCloud(dir / "a.pcd"), streamed, true);
  EXPECT_EQ(streamed.pieces.size(), 3u);

  std::vector<Eigen::Vector3f> points;
  for (int i = 0; i < 2500; ++i) points.emplace_back(0.5f * static_cast<float>(i), 1.0f, -0.25f * static_cast<float>(i));
  {
    std::ofstream out(dir / "c.pcd", std::ios::binary);
    out << CompressedPcd(points);
  }
  const PointCloud whole = ReadPointCloud(dir / "c.pcd");
  ASSERT_EQ(whole.size(), 2500u);
  EXPECT_EQ(whole.positions[2499], Eigen::Vector3d(0.5 * 2499, 1.0, -0.25 * 2499));
  const Chunks chunks = ReadChunks(dir / "c.pcd", 1000);
  ExpectChunksAreTheWhole(whole, chunks, true);
  EXPECT_EQ(chunks.pieces.size(), 1u);
}

TEST(CloudChunks, EmptyLasGivesOneEmptyChunk) {
  TempDir dir;
  PointCloud empty;
  WritePointCloud(dir / "e.las", empty);
  const Chunks chunks = ReadChunks(dir / "e.las", 1000);
  EXPECT_EQ(chunks.count, 0u);
  ASSERT_EQ(chunks.pieces.size(), 1u);
  EXPECT_EQ(chunks.pieces[0].size(), 0u);
}

TEST(CloudChunks, TruncatedLasIsAnErrorBeforeAnyChunk) {
  TempDir dir;
  WritePointCloud(dir / "c.las", UtmSample(2500, 0));
  fs::resize_file(dir / "c.las", fs::file_size(dir / "c.las") - 100);
  int calls = 0;
  EXPECT_THROW(ReadPointCloudChunks(dir / "c.las", 1000, [&](const PointCloud&) { ++calls; }), tk::Error);
  EXPECT_EQ(calls, 0);
}

}  // namespace
}  // namespace tk::io
