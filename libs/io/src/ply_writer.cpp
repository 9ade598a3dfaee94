// PLY writing (ply.hpp): header, vertex and face records, atomic output.
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "byte_order.hpp"
#include "ply_layout.hpp"
#include "text_number.hpp"
#include "tk/core/atomic_file.hpp"
#include "tk/core/error.hpp"
#include "tk/io/ply.hpp"

namespace tk::io {

bool PlyWriteOptions::Check(std::string* why) const {
  for (const auto& c : comments) {
    if (c.find('\n') != std::string::npos || c.find('\r') != std::string::npos) {
      if (why) *why = "a PLY comment must be a single line";
      return false;
    }
  }
  return true;
}

namespace detail {
namespace {

constexpr std::size_t kRecordsPerBlock = 1 << 16;

const char* EncodingName(PlyEncoding e) {
  switch (e) {
    case PlyEncoding::kAscii:
      return "ascii";
    case PlyEncoding::kBinaryBigEndian:
      return "binary_big_endian";
    case PlyEncoding::kBinaryLittleEndian:
      break;
  }
  return "binary_little_endian";
}

ByteOrder OrderOf(PlyEncoding e) {
  return e == PlyEncoding::kBinaryBigEndian ? ByteOrder::kBig : ByteOrder::kLittle;
}

}  // namespace

double PlyColumnValue(const PointCloud& cloud, const PlyColumn& c, std::size_t i) {
  switch (c.source) {
    case PlyColumn::Source::kPosition:
      return cloud.origin[c.index] + cloud.positions[i][c.index];
    case PlyColumn::Source::kNormal:
      return cloud.normals[i][c.index];
    case PlyColumn::Source::kColor:
      return cloud.colors[i][c.index];
    case PlyColumn::Source::kField:
      break;
  }
  return cloud.fields[c.index].values[i];
}

[[noreturn]] static void ValueDoesNotFit(const std::string& source, const PlyColumn& c,
                                         std::size_t i, double v) {
  throw Error(source + ": cannot write field '" + c.name + "': value " + std::to_string(v) +
              " of point " + std::to_string(i) + " does not fit its type " +
              ScalarTypeName(c.type));
}

void CheckPlyFieldsFit(const PointCloud& cloud, const PlyVertexLayout& layout, std::size_t begin,
                       std::size_t end, const std::string& source) {
  for (const auto& c : layout.columns) {
    if (c.source != PlyColumn::Source::kField) continue;
    const auto& values = cloud.fields[c.index].values;
    for (std::size_t i = begin; i < end; ++i) {
      if (!FitsScalarType(values[i], c.type)) ValueDoesNotFit(source, c, i, values[i]);
    }
  }
}

namespace {

template <typename T>
void EncodeColumn(unsigned char* out, std::size_t stride, const PointCloud& cloud,
                  const PlyColumn& c, std::size_t begin, std::size_t end, ByteOrder order) {
  unsigned char* p = out + c.offset;
  auto store = [&](double v) {
    if constexpr (std::is_floating_point_v<T>) {
      Store<T>(p, static_cast<T>(v), order);
    } else {
      Store<T>(p, static_cast<T>(std::nearbyint(v)), order);
    }
    p += stride;
  };
  switch (c.source) {
    case PlyColumn::Source::kPosition: {
      const double o = cloud.origin[c.index];
      for (std::size_t i = begin; i < end; ++i) store(o + cloud.positions[i][c.index]);
      break;
    }
    case PlyColumn::Source::kNormal:
      for (std::size_t i = begin; i < end; ++i) store(cloud.normals[i][c.index]);
      break;
    case PlyColumn::Source::kColor:
      for (std::size_t i = begin; i < end; ++i) store(cloud.colors[i][c.index]);
      break;
    case PlyColumn::Source::kField: {
      const auto& values = cloud.fields[c.index].values;
      for (std::size_t i = begin; i < end; ++i) store(values[i]);
      break;
    }
  }
}

}  // namespace

double MaxAbsGlobalCoordinate(const PointCloud& cloud) {
  double m = 0;
  for (const auto& p : cloud.positions) {
    m = std::max(m, (cloud.origin + p).cwiseAbs().maxCoeff());
  }
  return m;
}

ScalarType ChooseCoordinateType(const PointCloudSchema& cloud, CoordinatePrecision precision,
                                double max_abs_global) {
  switch (precision) {
    case CoordinatePrecision::kFloat32:
      return ScalarType::kFloat32;
    case CoordinatePrecision::kFloat64:
      return ScalarType::kFloat64;
    case CoordinatePrecision::kAuto:
      break;
  }
  const bool wide = cloud.coordinate_type == ScalarType::kFloat64 ||
                    max_abs_global >= kDoubleCoordinatesFrom ||
                    cloud.origin.cwiseAbs().maxCoeff() >= kDoubleCoordinatesFrom;
  return wide ? ScalarType::kFloat64 : ScalarType::kFloat32;
}

PlyVertexLayout MakePlyVertexLayout(const PointCloudSchema& schema, ScalarType coordinate_type) {
  PlyVertexLayout layout;
  auto add = [&](std::string name, ScalarType type, PlyColumn::Source source, int index) {
    layout.columns.push_back(PlyColumn{std::move(name), type, source, index, layout.stride});
    layout.stride += ScalarTypeSize(type);
  };
  const char* xyz[] = {"x", "y", "z"};
  for (int k = 0; k < 3; ++k) add(xyz[k], coordinate_type, PlyColumn::Source::kPosition, k);
  if (schema.normals) {
    const char* n[] = {"nx", "ny", "nz"};
    for (int k = 0; k < 3; ++k) add(n[k], ScalarType::kFloat32, PlyColumn::Source::kNormal, k);
  }
  if (schema.colors) {
    const char* rgb[] = {"red", "green", "blue"};
    for (int k = 0; k < 3; ++k) add(rgb[k], ScalarType::kUInt8, PlyColumn::Source::kColor, k);
  }
  for (std::size_t f = 0; f < schema.fields.size(); ++f) {
    add(schema.fields[f].name, schema.fields[f].type, PlyColumn::Source::kField,
        static_cast<int>(f));
  }
  return layout;
}

std::string PlyHeaderText(const PlyWriteOptions& options, const PlyVertexLayout& layout,
                          std::uint64_t vertex_count, const PlyFaceInfo* faces,
                          std::size_t pad_to_bytes) {
  std::string h = "ply\nformat ";
  h += EncodingName(options.encoding);
  h += " 1.0\ncomment written by tunnelkit\n";
  for (const auto& c : options.comments) h += "comment " + c + "\n";
  h += "element vertex " + std::to_string(vertex_count) + "\n";
  for (const auto& c : layout.columns) {
    h += std::string("property ") + ScalarTypeName(c.type) + " " + c.name + "\n";
  }
  if (faces != nullptr) {
    h += "element face " + std::to_string(faces->count) + "\n";
    h += "property list uchar int vertex_indices\n";
    for (const auto& f : *faces->fields) {
      h += std::string("property ") + ScalarTypeName(f.type) + " " + f.name + "\n";
    }
  }
  const std::string end = "end_header\n";
  if (pad_to_bytes > 0) {
    const std::size_t fixed = h.size() + std::string("comment\n").size() + end.size();
    if (fixed > pad_to_bytes) throw Error("internal: PLY header does not fit its reserved size");
    h += "comment" + std::string(pad_to_bytes - fixed, ' ') + "\n";
  }
  return h + end;
}

void WritePlyVertices(std::ostream& out, const PointCloud& cloud, const PlyVertexLayout& layout,
                      PlyEncoding encoding, const std::string& source) {
  const std::size_t n = cloud.size();
  CheckPlyFieldsFit(cloud, layout, 0, n, source);
  if (encoding == PlyEncoding::kAscii) {
    std::string line;
    char number[kMaxNumberChars];
    for (std::size_t i = 0; i < n; ++i) {
      line.clear();
      for (std::size_t k = 0; k < layout.columns.size(); ++k) {
        if (k > 0) line += ' ';
        const auto& c = layout.columns[k];
        line.append(number, FormatScalar(number, PlyColumnValue(cloud, c, i), c.type));
      }
      line += '\n';
      out.write(line.data(), static_cast<std::streamsize>(line.size()));
    }
    return;
  }
  const ByteOrder order = OrderOf(encoding);
  std::vector<unsigned char> block(std::min(n, kRecordsPerBlock) * layout.stride);
  for (std::size_t begin = 0; begin < n; begin += kRecordsPerBlock) {
    const std::size_t end = std::min(n, begin + kRecordsPerBlock);
    for (const auto& c : layout.columns) {
      VisitScalarType(c.type, [&](auto tag) {
        EncodeColumn<decltype(tag)>(block.data(), layout.stride, cloud, c, begin, end, order);
      });
    }
    out.write(reinterpret_cast<const char*>(block.data()),
              static_cast<std::streamsize>((end - begin) * layout.stride));
  }
}

}  // namespace detail

namespace {

void CheckOptions(const PlyWriteOptions& options) {
  std::string why;
  if (!options.Check(&why)) throw UsageError("PLY write options: " + why);
}

void WriteFaces(std::ostream& out, const TriangleMesh& mesh, PlyEncoding encoding,
                const std::string& source) {
  const auto& fields = mesh.face_fields;
  for (const auto& f : fields) {
    for (std::size_t i = 0; i < f.values.size(); ++i) {
      if (!detail::FitsScalarType(f.values[i], f.type)) {
        throw Error(source + ": cannot write face field '" + f.name + "': value " +
                    std::to_string(f.values[i]) + " of face " + std::to_string(i) +
                    " does not fit its type " + ScalarTypeName(f.type));
      }
    }
  }
  if (encoding == PlyEncoding::kAscii) {
    std::string line;
    char number[detail::kMaxNumberChars];
    for (std::size_t i = 0; i < mesh.faces.size(); ++i) {
      const auto& face = mesh.faces[i];
      line = "3 " + std::to_string(face[0]) + " " + std::to_string(face[1]) + " " +
             std::to_string(face[2]);
      for (const auto& f : fields) {
        line += ' ';
        line.append(number, detail::FormatScalar(number, f.values[i], f.type));
      }
      line += '\n';
      out.write(line.data(), static_cast<std::streamsize>(line.size()));
    }
    return;
  }
  const auto order = encoding == PlyEncoding::kBinaryBigEndian ? detail::ByteOrder::kBig
                                                               : detail::ByteOrder::kLittle;
  std::size_t stride = 1 + 3 * sizeof(std::int32_t);
  for (const auto& f : fields) stride += ScalarTypeSize(f.type);
  std::vector<unsigned char> record(stride);
  for (std::size_t i = 0; i < mesh.faces.size(); ++i) {
    unsigned char* p = record.data();
    *p++ = 3;
    for (int k = 0; k < 3; ++k) {
      detail::Store<std::int32_t>(p, mesh.faces[i][k], order);
      p += sizeof(std::int32_t);
    }
    for (const auto& f : fields) {
      detail::StoreScalar(p, f.type, f.values[i], order);
      p += ScalarTypeSize(f.type);
    }
    out.write(reinterpret_cast<const char*>(record.data()), static_cast<std::streamsize>(stride));
  }
}

void WritePlyImpl(const std::filesystem::path& path, const PointCloud& cloud,
                  const TriangleMesh* mesh, const PlyWriteOptions& options) {
  CheckOptions(options);
  const std::string source = path.string();
  const auto schema = PointCloudSchema::Like(cloud);
  const ScalarType coordinate_type = detail::ChooseCoordinateType(
      schema, options.coordinates, detail::MaxAbsGlobalCoordinate(cloud));
  const auto layout = detail::MakePlyVertexLayout(schema, coordinate_type);
  detail::PlyFaceInfo faces;
  if (mesh != nullptr) {
    faces.count = mesh->faces.size();
    faces.fields = &mesh->face_fields;
  }
  tk::core::AtomicFile file(path);
  const std::string header =
      detail::PlyHeaderText(options, layout, cloud.size(), mesh ? &faces : nullptr);
  file.stream().write(header.data(), static_cast<std::streamsize>(header.size()));
  detail::WritePlyVertices(file.stream(), cloud, layout, options.encoding, source);
  if (mesh != nullptr) WriteFaces(file.stream(), *mesh, options.encoding, source);
  file.Commit();
}

}  // namespace

void WritePly(const std::filesystem::path& path, const PointCloud& cloud,
              const PlyWriteOptions& options) {
  cloud.Validate(path.string());
  WritePlyImpl(path, cloud, nullptr, options);
}

void WritePlyMesh(const std::filesystem::path& path, const TriangleMesh& mesh,
                  const PlyWriteOptions& options) {
  mesh.Validate(path.string());
  WritePlyImpl(path, mesh.vertices, &mesh, options);
}

}  // namespace tk::io
