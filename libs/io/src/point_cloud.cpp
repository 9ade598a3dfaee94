#include "tk/io/point_cloud.hpp"

#include <cmath>

#include "tk/core/error.hpp"

namespace tk::io {

std::size_t ScalarTypeSize(ScalarType type) {
  switch (type) {
    case ScalarType::kInt8:
    case ScalarType::kUInt8:
      return 1;
    case ScalarType::kInt16:
    case ScalarType::kUInt16:
      return 2;
    case ScalarType::kInt32:
    case ScalarType::kUInt32:
    case ScalarType::kFloat32:
      return 4;
    case ScalarType::kFloat64:
      return 8;
  }
  return 0;
}

const char* ScalarTypeName(ScalarType type) {
  switch (type) {
    case ScalarType::kInt8: return "char";
    case ScalarType::kUInt8: return "uchar";
    case ScalarType::kInt16: return "short";
    case ScalarType::kUInt16: return "ushort";
    case ScalarType::kInt32: return "int";
    case ScalarType::kUInt32: return "uint";
    case ScalarType::kFloat32: return "float";
    case ScalarType::kFloat64: return "double";
  }
  return "?";
}

namespace {

constexpr std::size_t kFieldsWithoutMove = 32;

template <typename Fields>
auto* FindIn(Fields& fields, const std::string& name) {
  for (auto& f : fields) {
    if (f.name == name) return &f;
  }
  return static_cast<decltype(&fields[0])>(nullptr);
}

ScalarField& AddTo(std::vector<ScalarField>& fields, std::size_t n, const std::string& name,
                   ScalarType type, double fill) {
  if (ScalarField* existing = FindIn(fields, name)) return *existing;
  // Room for kFieldsWithoutMove fields up front, so that the reference returned here stays valid
  // while more fields are added (`auto& a = AddField(..); auto& b = AddField(..);`).
  // The reserve must happen at the first add of a sequence, not when the vector happens to be full
  // (a copied cloud has capacity == size: a later reserve would move fields handed out before).
  if (fields.capacity() < kFieldsWithoutMove) fields.reserve(kFieldsWithoutMove);
  fields.push_back(ScalarField{name, type, std::vector<double>(n, fill)});
  return fields.back();
}

void CheckLength(const std::string& source, const std::string& what, std::size_t got,
                 std::size_t want) {
  if (got != want) {
    throw Error(source + ": " + what + " has " + std::to_string(got) + " values for " +
                std::to_string(want) + " elements");
  }
}

}  // namespace

const ScalarField* PointCloud::FindField(const std::string& name) const {
  return FindIn(fields, name);
}
ScalarField* PointCloud::FindField(const std::string& name) { return FindIn(fields, name); }

ScalarField& PointCloud::AddField(const std::string& name, ScalarType type, double fill) {
  return AddTo(fields, size(), name, type, fill);
}

void PointCloud::Validate(const std::string& source) const {
  if (!normals.empty()) CheckLength(source, "normals", normals.size(), size());
  if (!colors.empty()) CheckLength(source, "colours", colors.size(), size());
  for (const auto& f : fields) CheckLength(source, "field '" + f.name + "'", f.values.size(), size());
  if (!origin.allFinite()) throw Error(source + ": the coordinate origin is not finite");
  for (std::size_t i = 0; i < positions.size(); ++i) {
    if (!positions[i].allFinite()) {
      throw Error(source + ": point " + std::to_string(i) +
                  " has a NaN or infinite coordinate");
    }
  }
}

const ScalarField* TriangleMesh::FindFaceField(const std::string& name) const {
  return FindIn(face_fields, name);
}

ScalarField& TriangleMesh::AddFaceField(const std::string& name, ScalarType type, double fill) {
  return AddTo(face_fields, faces.size(), name, type, fill);
}

void TriangleMesh::Validate(const std::string& source) const {
  vertices.Validate(source);
  for (const auto& f : face_fields) {
    CheckLength(source, "face field '" + f.name + "'", f.values.size(), faces.size());
  }
  const auto n = static_cast<int>(vertices.size());
  for (std::size_t i = 0; i < faces.size(); ++i) {
    for (int k = 0; k < 3; ++k) {
      if (faces[i][k] < 0 || faces[i][k] >= n) {
        throw Error(source + ": face " + std::to_string(i) + " refers to vertex " +
                    std::to_string(faces[i][k]) + " but there are " + std::to_string(n));
      }
    }
  }
}

}  // namespace tk::io
