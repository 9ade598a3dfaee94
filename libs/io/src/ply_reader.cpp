// PLY reading (ply.hpp). Fixed-size binary vertex records are decoded column by column from large
// blocks (one tight memcpy loop per property); ascii and list-bearing elements go record by record.
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "byte_order.hpp"
#include "cloud_decode.hpp"
#include "cloud_memory.hpp"
#include "input_file.hpp"
#include "ply_header.hpp"
#include "text_number.hpp"
#include "tk/core/error.hpp"
#include "tk/io/ply.hpp"

namespace tk::io {
namespace {

using detail::BlockReader;
using detail::ByteOrder;
using detail::InputFile;
using detail::PlyElement;
using detail::PlyHeader;
using detail::PlyProperty;

using detail::Binding;
using detail::Target;

ByteOrder OrderOf(PlyEncoding e) {
  return e == PlyEncoding::kBinaryBigEndian ? ByteOrder::kBig : ByteOrder::kLittle;
}

int FindScalar(const PlyElement& e, const char* name) {
  for (std::size_t i = 0; i < e.properties.size(); ++i) {
    if (!e.properties[i].is_list && e.properties[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

// Binds the first of the name triples present in full; returns false if none is.
bool BindTriple(const PlyElement& e, std::initializer_list<std::array<const char*, 3>> names,
                Target target, std::vector<Binding>* bindings, bool uchar_only) {
  for (const auto& triple : names) {
    int idx[3];
    bool ok = true;
    for (int k = 0; k < 3 && ok; ++k) {
      idx[k] = FindScalar(e, triple[k]);
      ok = idx[k] >= 0 && (*bindings)[idx[k]].target == Target::kSkip &&
           (!uchar_only || e.properties[idx[k]].type == ScalarType::kUInt8);
    }
    if (!ok) continue;
    for (int k = 0; k < 3; ++k) (*bindings)[idx[k]] = Binding{target, k};
    return true;
  }
  return false;
}

// `preflight`: check first that the cloud (and `extra_bytes` beside it, a mesh's faces) fits in the
// memory available; a streamed read checks nothing (its chunks are small).
std::vector<Binding> BindVertices(const PlyElement& e, PointCloud* cloud, const InputFile& file,
                                  bool preflight = false, std::uint64_t extra_bytes = 0) {
  std::vector<Binding> bindings(e.properties.size());
  if (!BindTriple(e, {{"x", "y", "z"}}, Target::kPosition, &bindings, false)) {
    file.Fail("the vertex element has no x, y and z properties");
  }
  cloud->coordinate_type = e.properties[FindScalar(e, "x")].type == ScalarType::kFloat64
                               ? ScalarType::kFloat64
                               : ScalarType::kFloat32;
  const bool normals = BindTriple(e, {{"nx", "ny", "nz"}, {"normal_x", "normal_y", "normal_z"}},
                                  Target::kNormal, &bindings, false);
  const bool colors = BindTriple(
      e,
      {{"red", "green", "blue"}, {"r", "g", "b"}, {"diffuse_red", "diffuse_green", "diffuse_blue"}},
      Target::kColor, &bindings, true);
  const std::size_t n = static_cast<std::size_t>(e.count);
  if (preflight) {
    std::uint64_t fields = 0;
    for (std::size_t i = 0; i < e.properties.size(); ++i) {
      if (!e.properties[i].is_list && bindings[i].target == Target::kSkip) ++fields;
    }
    detail::CheckCloudMemory(file, e.count,
                             detail::CloudBytes(e.count, fields, normals, colors) + extra_bytes);
  }
  detail::ResizeForOutput(&cloud->positions, n);
  if (normals) detail::ResizeForOutput(&cloud->normals, n);
  if (colors) detail::ResizeForOutput(&cloud->colors, n);
  for (std::size_t i = 0; i < e.properties.size(); ++i) {
    const PlyProperty& p = e.properties[i];
    if (p.is_list || bindings[i].target != Target::kSkip) continue;
    if (cloud->FindField(p.name) != nullptr) continue;  // a repeated name: keep the first
    cloud->fields.push_back(ScalarField{p.name, p.type, {}});
    detail::ResizeForOutput(&cloud->fields.back().values, n);
    bindings[i] = Binding{Target::kField, static_cast<int>(cloud->fields.size() - 1)};
  }
  return bindings;
}

std::vector<Binding> BindFaces(const PlyElement& e, TriangleMesh* mesh) {
  std::vector<Binding> bindings(e.properties.size());
  bool have_indices = false;
  for (std::size_t i = 0; i < e.properties.size(); ++i) {
    const PlyProperty& p = e.properties[i];
    if (p.is_list) {
      if (!have_indices && (p.name == "vertex_indices" || p.name == "vertex_index")) {
        bindings[i].target = Target::kFaceIndices;
        have_indices = true;
      }
      continue;
    }
    if (mesh->FindFaceField(p.name) != nullptr) continue;
    mesh->face_fields.push_back(ScalarField{p.name, p.type, {}});
    bindings[i] = Binding{Target::kField, static_cast<int>(mesh->face_fields.size() - 1)};
  }
  return bindings;
}

// Smallest bytes one record can take, to bound counts by the file size before allocating.
std::uint64_t MinRecordBytes(const PlyElement& e, PlyEncoding encoding) {
  if (encoding == PlyEncoding::kAscii) return std::max<std::uint64_t>(1, 2 * e.properties.size());
  std::uint64_t bytes = 0;
  for (const auto& p : e.properties) {
    bytes += ScalarTypeSize(p.is_list ? p.count_type : p.type);
  }
  return std::max<std::uint64_t>(1, bytes);
}

void CheckCountFits(const InputFile& file, const PlyElement& e, PlyEncoding encoding,
                    std::uint64_t offset) {
  const std::uint64_t remaining = file.size() - std::min(file.size(), offset);
  const std::uint64_t min_bytes = MinRecordBytes(e, encoding);
  // ascii: the last line may lack its newline.
  const std::uint64_t room = encoding == PlyEncoding::kAscii ? remaining + 1 : remaining;
  if (e.count > room / min_bytes) {
    file.Fail("element '" + e.name + "' declares " + std::to_string(e.count) +
              " records (at least " + std::to_string(min_bytes) + " bytes each) but only " +
              std::to_string(remaining) + " bytes follow byte " + std::to_string(offset) +
              " (truncated or corrupt file)");
  }
}

// What a mesh's faces will take in memory: three indices and a double per face field each.
// A count the file cannot hold is left to CheckCountFits to report.
std::uint64_t FaceBytes(const PlyHeader& header, std::uint64_t file_size, bool mesh) {
  if (!mesh) return 0;
  for (const PlyElement& e : header.elements) {
    if (e.name != "face") continue;
    if (e.count > file_size / MinRecordBytes(e, header.encoding)) return 0;
    std::uint64_t fields = 0;
    for (const auto& p : e.properties) fields += p.is_list ? 0 : 1;
    return e.count * (sizeof(Eigen::Vector3i) + 8 * fields);
  }
  return 0;
}

// ---- fixed-size binary vertices, column by column ----

void ReadFixedVertices(BlockReader& reader, const PlyElement& e,
                       const std::vector<Binding>& bindings, ByteOrder order, PointCloud* cloud,
                       const InputFile& file, std::uint64_t index_base = 0) {
  const std::size_t stride = e.fixed_bytes;
  const std::size_t n = cloud->size();
  const std::size_t per_block = std::max<std::size_t>(1, BlockReader::kDefaultBlockBytes / stride);
  const bool swap = order != detail::kHostOrder;
  std::vector<std::size_t> offsets(e.properties.size());
  for (std::size_t i = 1; i < offsets.size(); ++i) {
    offsets[i] = offsets[i - 1] + ScalarTypeSize(e.properties[i - 1].type);
  }
  for (std::size_t begin = 0; begin < n; begin += per_block) {
    const std::size_t k = std::min(per_block, n - begin);
    const unsigned char* block = reader.Need(k * stride, "vertex data");
    detail::ForEachSlice(block, stride, k, begin,
                         [&](const unsigned char* records, std::size_t m, std::size_t first) {
                           for (std::size_t i = 0; i < bindings.size(); ++i) {
                             detail::DecodeBound(bindings[i], e.properties[i].type, swap,
                                                 records + offsets[i], stride, m, first, cloud);
                           }
                           detail::CheckFinite(*cloud, first, m, file, "vertex", index_base);
                         });
    reader.Consume(k * stride);
  }
}

// ---- record by record (ascii, or binary with lists) ----

// Reads one record's values; `on_scalar(property, value)`, `on_list(property, values)`.
class RecordReader {
 public:
  RecordReader(BlockReader& reader, const InputFile& file, const PlyHeader& header)
      : reader_(reader),
        file_(file),
        encoding_(header.encoding),
        order_(OrderOf(header.encoding)),
        line_no_(header.lines) {}

  template <typename OnScalar, typename OnList>
  void Read(const PlyElement& e, std::size_t record, OnScalar on_scalar, OnList on_list) {
    if (encoding_ == PlyEncoding::kAscii) {
      ReadAscii(e, record, on_scalar, on_list);
    } else {
      ReadBinary(e, on_scalar, on_list);
    }
  }

  int line() const { return line_no_; }

  [[noreturn]] void FailAt(const std::string& message) const {
    if (encoding_ == PlyEncoding::kAscii) {
      file_.Fail("line " + std::to_string(line_no_) + ": " + message);
    }
    file_.Fail("at byte " + std::to_string(reader_.offset()) + ": " + message);
  }

 private:
  template <typename OnScalar, typename OnList>
  void ReadBinary(const PlyElement& e, OnScalar& on_scalar, OnList& on_list) {
    for (std::size_t i = 0; i < e.properties.size(); ++i) {
      const PlyProperty& p = e.properties[i];
      if (!p.is_list) {
        const auto* b = reader_.Need(ScalarTypeSize(p.type), "element data");
        on_scalar(i, detail::LoadScalar(b, p.type, order_));
        reader_.Consume(ScalarTypeSize(p.type));
        continue;
      }
      const std::size_t count_bytes = ScalarTypeSize(p.count_type);
      const double count =
          detail::LoadScalar(reader_.Need(count_bytes, "list count"), p.count_type, order_);
      if (count < 0) FailAt("negative list length " + std::to_string(count));
      const std::uint64_t items = static_cast<std::uint64_t>(count);
      const std::uint64_t item_bytes = ScalarTypeSize(p.type);
      const std::uint64_t left = file_.size() - std::min(file_.size(), reader_.offset());
      if (items * item_bytes + count_bytes > left) {
        FailAt("list '" + p.name + "' of " + std::to_string(items) +
               " items runs past the end of the file");
      }
      const auto* b = reader_.Need(count_bytes + items * item_bytes, "list data") + count_bytes;
      values_.resize(items);
      for (std::uint64_t k = 0; k < items; ++k) {
        values_[k] = detail::LoadScalar(b + k * item_bytes, p.type, order_);
      }
      reader_.Consume(count_bytes + items * item_bytes);
      on_list(i, values_);
    }
  }

  template <typename OnScalar, typename OnList>
  void ReadAscii(const PlyElement& e, std::size_t record, OnScalar& on_scalar, OnList& on_list) {
    std::string_view line;
    do {
      if (!reader_.NextLine(&line)) {
        file_.Fail("truncated: element '" + e.name + "' ends after " + std::to_string(record) +
                   " of " + std::to_string(e.count) + " records (line " + std::to_string(line_no_) +
                   ")");
      }
      ++line_no_;
    } while (line.find_first_not_of(" \t") == std::string_view::npos);
    std::string_view token;
    auto next = [&](const PlyProperty& p, ScalarType type) {
      double v;
      if (!detail::NextToken(&line, &token)) FailAt("too few values for element '" + e.name + "'");
      if (!detail::ParseStored(token, type, &v)) {
        FailAt("'" + std::string(token) + "' is not a number (property '" + p.name + "')");
      }
      return v;
    };
    for (std::size_t i = 0; i < e.properties.size(); ++i) {
      const PlyProperty& p = e.properties[i];
      if (!p.is_list) {
        on_scalar(i, next(p, p.type));
        continue;
      }
      const double count = next(p, p.count_type);
      if (count < 0 || count != std::floor(count) || count > static_cast<double>(line.size())) {
        FailAt("bad list length '" + std::string(token) + "' (property '" + p.name + "')");
      }
      values_.resize(static_cast<std::size_t>(count));
      for (auto& v : values_) v = next(p, p.type);
      on_list(i, values_);
    }
    if (detail::NextToken(&line, &token)) {
      FailAt("unexpected extra value '" + std::string(token) + "' for element '" + e.name + "'");
    }
  }

  BlockReader& reader_;
  const InputFile& file_;
  PlyEncoding encoding_;
  ByteOrder order_;
  int line_no_;
  std::vector<double> values_;
};

void ReadRecordVertices(RecordReader& records, const PlyElement& e,
                        const std::vector<Binding>& bindings, PointCloud* cloud) {
  for (std::size_t r = 0; r < cloud->size(); ++r) {
    records.Read(
        e, r,
        [&](std::size_t i, double v) {
          const Binding& b = bindings[i];
          switch (b.target) {
            case Target::kPosition:
              cloud->positions[r][b.index] = v;
              break;
            case Target::kNormal:
              cloud->normals[r][b.index] = static_cast<float>(v);
              break;
            case Target::kColor:
              if (!detail::FitsScalarType(v, ScalarType::kUInt8)) {
                records.FailAt("colour value " + std::to_string(v) + " is not 0-255");
              }
              cloud->colors[r][b.index] = static_cast<std::uint8_t>(std::nearbyint(v));
              break;
            case Target::kField: {
              auto& f = cloud->fields[b.index];
              if (!detail::FitsScalarType(v, f.type)) {
                records.FailAt("value " + std::to_string(v) + " does not fit property '" + f.name +
                               "' of type " + ScalarTypeName(f.type));
              }
              f.values[r] = v;
              break;
            }
            case Target::kSkip:
            case Target::kFaceIndices:
              break;
          }
        },
        [](std::size_t, const std::vector<double>&) {});
    if (!cloud->positions[r].allFinite()) {
      records.FailAt("vertex " + std::to_string(r) + " has a NaN or infinite coordinate");
    }
  }
}

void SkipElement(BlockReader& reader, RecordReader& records, const PlyElement& e,
                 const PlyHeader& header, const InputFile& file) {
  CheckCountFits(file, e, header.encoding, reader.offset());
  if (header.encoding != PlyEncoding::kAscii && e.fixed_bytes > 0) {
    reader.Skip(e.count * e.fixed_bytes, "element data");
    return;
  }
  for (std::uint64_t r = 0; r < e.count; ++r) {
    records.Read(
        e, r, [](std::size_t, double) {}, [](std::size_t, const std::vector<double>&) {});
  }
}

struct Notes {
  bool polygons = false;
  bool degenerate = false;
};

void ReadFaces(RecordReader& records, const PlyElement& e, const std::vector<Binding>& bindings,
               TriangleMesh* mesh, Notes* notes) {
  mesh->faces.reserve(static_cast<std::size_t>(e.count));
  std::vector<double> face_values(mesh->face_fields.size());
  std::vector<int> polygon;
  const double max_index = static_cast<double>(std::numeric_limits<int>::max());
  for (std::uint64_t r = 0; r < e.count; ++r) {
    polygon.clear();
    records.Read(
        e, r,
        [&](std::size_t i, double v) {
          if (bindings[i].target == Target::kField) face_values[bindings[i].index] = v;
        },
        [&](std::size_t i, const std::vector<double>& values) {
          if (bindings[i].target != Target::kFaceIndices) return;
          for (double v : values) {
            if (!(v >= 0 && v <= max_index) || v != std::floor(v)) {
              records.FailAt("face " + std::to_string(r) + " has a bad vertex index " +
                             std::to_string(v));
            }
            polygon.push_back(static_cast<int>(v));
          }
        });
    if (polygon.size() < 3) {
      notes->degenerate = true;
      continue;
    }
    if (polygon.size() > 3) notes->polygons = true;
    for (std::size_t k = 1; k + 1 < polygon.size(); ++k) {
      mesh->faces.emplace_back(polygon[0], polygon[k], polygon[k + 1]);
      for (std::size_t f = 0; f < face_values.size(); ++f) {
        mesh->face_fields[f].values.push_back(face_values[f]);
      }
    }
  }
}

void ReadPlyImpl(const std::filesystem::path& path, PointCloud* cloud, TriangleMesh* mesh,
                 std::vector<std::string>* notes_out) {
  const InputFile file(path);
  const PlyHeader header = detail::ReadPlyHeader(file);
  BlockReader reader(file, header.body_offset);
  RecordReader records(reader, file, header);
  bool have_vertices = false;
  bool have_faces = false;
  Notes notes;
  for (const PlyElement& e : header.elements) {
    if (e.name == "vertex" && !have_vertices) {
      CheckCountFits(file, e, header.encoding, reader.offset());
      const auto bindings =
          BindVertices(e, cloud, file, true, FaceBytes(header, file.size(), mesh != nullptr));
      if (header.encoding != PlyEncoding::kAscii && e.fixed_bytes > 0) {
        ReadFixedVertices(reader, e, bindings, OrderOf(header.encoding), cloud, file);
      } else {
        ReadRecordVertices(records, e, bindings, cloud);
      }
      have_vertices = true;
      if (mesh == nullptr) break;  // a cloud needs nothing after its vertices
    } else if (mesh != nullptr && e.name == "face" && !have_faces) {
      CheckCountFits(file, e, header.encoding, reader.offset());
      const auto bindings = BindFaces(e, mesh);
      ReadFaces(records, e, bindings, mesh, &notes);
      have_faces = true;
    } else {
      SkipElement(reader, records, e, header, file);
    }
  }
  if (!have_vertices) file.Fail("no vertex element in the PLY header");
  detail::ShiftOriginToFirstPoint(cloud);
  if (mesh != nullptr) {
    mesh->Validate(file.name());
    if (notes_out != nullptr) {
      if (notes.polygons) {
        notes_out->push_back(file.name() +
                             ": polygons with more than 3 vertices were split into "
                             "triangle fans");
      }
      if (notes.degenerate) {
        notes_out->push_back(file.name() + ": faces with fewer than 3 vertices were dropped");
      }
    }
  }
}

}  // namespace

std::uint64_t ReadPlyChunks(const std::filesystem::path& path, std::size_t chunk_points,
                            const std::function<void(const PointCloud& chunk)>& on_chunk) {
  const InputFile file(path);
  const PlyHeader header = detail::ReadPlyHeader(file);
  const PlyElement* vertex = header.elements.empty() ? nullptr : &header.elements.front();
  if (vertex == nullptr || vertex->name != "vertex" || header.encoding == PlyEncoding::kAscii ||
      vertex->fixed_bytes == 0) {
    const PointCloud all = ReadPly(path);  // not streamable: whole
    on_chunk(all);
    return all.size();
  }
  CheckCountFits(file, *vertex, header.encoding, header.body_offset);
  BlockReader reader(file, header.body_offset);
  const std::uint64_t n = vertex->count;
  const std::uint64_t step = std::max<std::size_t>(1, chunk_points);
  detail::ChunkOrigin origin;
  for (std::uint64_t begin = 0; begin < n || begin == 0; begin += step) {
    PlyElement part = *vertex;
    part.count = std::min(step, n - begin);
    PointCloud chunk;
    const auto bindings = BindVertices(part, &chunk, file);
    ReadFixedVertices(reader, part, bindings, OrderOf(header.encoding), &chunk, file, begin);
    origin.Apply(&chunk);
    on_chunk(chunk);
    if (n == 0) break;
  }
  return n;
}

PointCloud ReadPly(const std::filesystem::path& path) {
  PointCloud cloud;
  ReadPlyImpl(path, &cloud, nullptr, nullptr);
  return cloud;
}

TriangleMesh ReadPlyMesh(const std::filesystem::path& path, std::vector<std::string>* notes) {
  TriangleMesh mesh;
  ReadPlyImpl(path, &mesh.vertices, &mesh, notes);
  return mesh;
}

}  // namespace tk::io
