// PLY point clouds and triangle meshes (docs/formats.md "PLY").
//
// Writing: binary little-endian by default (ascii or big-endian on request), atomically (a failed
// write leaves nothing behind). Vertex properties in this order: `x y z` (float, or double when
// the cloud's coordinate_type is double, or any global coordinate has magnitude >= 1e5, or the
// options ask for it), `nx ny nz` float, `red green blue` uchar, then every scalar field by its
// own name and stored type. Faces: `vertex_indices` as `list uchar int`, then every face field.
// Global coordinates (origin + position) are written: the origin shift is undone on output.
// Integer fields are rounded to nearest; a value that does not fit its type (or NaN in an integer
// field) is an error naming the field and the point, never silently clamped.
//
// Reading: ascii, binary_little_endian and binary_big_endian; any vertex and face properties, any
// list count/item types; unknown elements and lists are skipped. `x y z` (float or double) become
// positions, `nx ny nz` (or `normal_x ...`) normals, `red green blue` (or `r g b`,
// `diffuse_red ...`) as uchar become colours; every other scalar becomes a ScalarField with its
// stored type. When any coordinate has magnitude >= 1e5 the reader sets `origin` to the first
// point rounded to whole metres, which keeps the coordinates exact in the local positions.
// Failures (missing file, bad header, truncated body, counts larger than the file, NaN or infinite
// coordinates, garbage in ascii) throw tk::Error naming the file, with the byte offset or line.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "tk/io/point_cloud.hpp"

namespace tk::io {

enum class PlyEncoding : std::uint8_t { kBinaryLittleEndian, kBinaryBigEndian, kAscii };

enum class CoordinatePrecision : std::uint8_t {
  kAuto,     // double when the cloud says so or any |global coordinate| >= 1e5, else float
  kFloat32,  // always float (loses precision on large coordinates)
  kFloat64,  // always double
};

// Global coordinate magnitude from which kAuto writes double: float has a spacing of 1/128 m at
// 1e5 m, coarser than a survey needs.
inline constexpr double kDoubleCoordinatesFrom = 1e5;

struct PlyWriteOptions {
  PlyEncoding encoding = PlyEncoding::kBinaryLittleEndian;
  CoordinatePrecision coordinates = CoordinatePrecision::kAuto;
  std::vector<std::string> comments;  // written as "comment ..." lines

  bool Check(std::string* why) const;
};

void WritePly(const std::filesystem::path& path, const PointCloud& cloud,
              const PlyWriteOptions& options = {});
void WritePlyMesh(const std::filesystem::path& path, const TriangleMesh& mesh,
                  const PlyWriteOptions& options = {});

// Reads the vertex element as a cloud; faces and other elements are skipped.
PointCloud ReadPly(const std::filesystem::path& path);

// Reads the vertices in chunks of at most `chunk_points`, calling `on_chunk` with each, for clouds
// too big for memory. Every chunk has the same origin (the first point rounded to whole metres
// when it is UTM-size, as ReadPly) and the same fields. Fixed-size binary vertices (both endians)
// stream in O(chunk) memory; ascii files or vertices with list properties are read whole and given
// as one chunk. Returns the vertex count. Errors as ReadPly.
std::uint64_t ReadPlyChunks(const std::filesystem::path& path, std::size_t chunk_points,
                            const std::function<void(const PointCloud& chunk)>& on_chunk);

// Reads vertices and faces. Polygons with more than 3 vertices are triangulated as a fan (their
// face fields copied to each triangle); faces with fewer than 3 are dropped. Each such event is
// described once in `notes` when given. A file without a face element gives a mesh without faces.
TriangleMesh ReadPlyMesh(const std::filesystem::path& path,
                         std::vector<std::string>* notes = nullptr);

}  // namespace tk::io
