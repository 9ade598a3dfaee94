// PCD writing (pcd.hpp): binary or ascii, WIDTH = POINTS, HEIGHT 1.
#include <cstring>
#include <string>
#include <vector>

#include "byte_order.hpp"
#include "ply_layout.hpp"
#include "text_number.hpp"
#include "tk/core/atomic_file.hpp"
#include "tk/core/error.hpp"
#include "tk/io/pcd.hpp"

namespace tk::io {
namespace {

char KindOf(ScalarType t) {
  if (t == ScalarType::kFloat32 || t == ScalarType::kFloat64) return 'F';
  return t == ScalarType::kInt8 || t == ScalarType::kInt16 || t == ScalarType::kInt32 ? 'I' : 'U';
}

std::uint32_t Pack(const Rgb8& c) {
  return (static_cast<std::uint32_t>(c[0]) << 16) | (static_cast<std::uint32_t>(c[1]) << 8) | c[2];
}

}  // namespace

void WritePcd(const std::filesystem::path& path, const PointCloud& cloud,
              const PcdWriteOptions& options) {
  const std::string source = path.string();
  cloud.Validate(source);
  // The PLY vertex layout without the colour channels; rgb goes in as one packed column.
  PointCloudSchema schema = PointCloudSchema::Like(cloud);
  schema.colors = false;
  const ScalarType coordinate_type = detail::ChooseCoordinateType(
      schema, options.coordinates, detail::MaxAbsGlobalCoordinate(cloud));
  const auto layout = detail::MakePlyVertexLayout(schema, coordinate_type);
  detail::CheckPlyFieldsFit(cloud, layout, 0, cloud.size(), source);
  auto name_of = [](const detail::PlyColumn& c) -> std::string {
    if (c.source == detail::PlyColumn::Source::kNormal) {
      return std::string("normal_") + "xyz"[c.index];
    }
    return c.name;
  };
  std::string fields = "FIELDS", size = "SIZE", type = "TYPE", count = "COUNT";
  for (const auto& c : layout.columns) {
    fields += " " + name_of(c);
    size += " " + std::to_string(ScalarTypeSize(c.type));
    type += std::string(" ") + KindOf(c.type);
    count += " 1";
  }
  // Colours: one packed column at the end.
  const bool rgb = cloud.has_colors();
  if (rgb) {
    fields += " rgb";
    size += " 4";
    type += " F";
    count += " 1";
  }
  const std::string n = std::to_string(cloud.size());
  const std::string header =
      "# .PCD v0.7 - Point Cloud Data file format (written by tunnelkit)\n"
      "VERSION 0.7\n" +
      fields + "\n" + size + "\n" + type + "\n" + count + "\nWIDTH " + n +
      "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " + n + "\nDATA " +
      (options.ascii ? "ascii" : "binary") + "\n";
  tk::core::AtomicFile file(path);
  std::ostream& out = file.stream();
  out.write(header.data(), static_cast<std::streamsize>(header.size()));
  auto value = [&](const detail::PlyColumn& c, std::size_t i) {
    return detail::PlyColumnValue(cloud, c, i);
  };
  if (options.ascii) {
    std::string line;
    char number[detail::kMaxNumberChars];
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      line.clear();
      for (const auto& c : layout.columns) {
        if (!line.empty()) line += ' ';
        line.append(number, detail::FormatScalar(number, value(c, i), c.type));
      }
      if (rgb) line += " " + std::to_string(Pack(cloud.colors[i]));
      line += '\n';
      out.write(line.data(), static_cast<std::streamsize>(line.size()));
    }
  } else {
    const std::size_t stride = layout.stride + (rgb ? 4 : 0);
    std::vector<unsigned char> record(stride);
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      std::size_t at = 0;
      for (const auto& c : layout.columns) {
        detail::StoreScalar(record.data() + at, c.type, value(c, i), detail::ByteOrder::kLittle);
        at += ScalarTypeSize(c.type);
      }
      if (rgb) detail::Store<std::uint32_t>(record.data() + at, Pack(cloud.colors[i]));
      out.write(reinterpret_cast<const char*>(record.data()), static_cast<std::streamsize>(stride));
    }
  }
  file.Commit();
}

}  // namespace tk::io
