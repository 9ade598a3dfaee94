#include "tk/sfm/marker_tables.hpp"

#include "tk/io/text_table.hpp"

namespace tk::sfm {

std::vector<MarkerObservation> ReadMarkerDetections(const std::filesystem::path& csv) {
  std::vector<MarkerObservation> out;
  for (const io::TextTableRow& row : io::ReadCsvWithHeader(csv, {"image", "id", "x", "y"})) {
    const auto& f = row.fields;
    const std::string where = csv.string() + ":" + std::to_string(row.line);
    out.push_back({f[0], f[1], Eigen::Vector2d(io::TableNumber(f[2], where), io::TableNumber(f[3], where))});
  }
  return out;
}

std::vector<ControlPoint> ReadControlPoints(const std::filesystem::path& csv) {
  std::vector<ControlPoint> out;
  for (const io::TextTableRow& row : io::ReadCsvWithHeader(csv, {"id", "x", "y", "z"})) {
    const auto& f = row.fields;
    const std::string where = csv.string() + ":" + std::to_string(row.line) + " (" + f[0] + ")";
    out.push_back({f[0], Eigen::Vector3d(io::TableNumber(f[1], where), io::TableNumber(f[2], where),
                                         io::TableNumber(f[3], where))});
  }
  return out;
}

}  // namespace tk::sfm
