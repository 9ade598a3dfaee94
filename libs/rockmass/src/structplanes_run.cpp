#include "tk/rockmass/structplanes_run.hpp"

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>

#include "tk/core/atomic_file.hpp"
#include "tk/core/error.hpp"
#include "tk/io/ply.hpp"

namespace tk::rockmass {

geometry::LevelFrame ResolveLevelFrame(const FrameChoice& a) {
  const int given = (!a.up.empty() || !a.north.empty()) + !std::isnan(a.tunnel_azimuth_deg) +
                    !a.frame.empty();
  if (given > 1) throw UsageError("give only one of --up/--north, --tunnel-azimuth and --frame");
  if (!a.up.empty() || !a.north.empty()) {
    if (a.up.size() != 3 || a.north.size() != 3) {
      throw UsageError("--up and --north go together, each as x,y,z");
    }
    return geometry::FrameFromUpNorth({a.up[0], a.up[1], a.up[2]}, {a.north[0], a.north[1], a.north[2]});
  }
  if (!std::isnan(a.tunnel_azimuth_deg)) return geometry::FrameFromTunnelAzimuth(a.tunnel_azimuth_deg);
  if (a.frame == "enu") {
    auto f = geometry::ModelFrame();
    f.georeferenced = true;
    f.description = "mesh coordinates are east, north, up";
    return f;
  }
  if (a.frame == "model") return geometry::ModelFrame();
  if (!a.frame.empty()) throw UsageError("--frame must be enu or model");
  throw Error(
      "dip and dip direction need a level, north-referenced frame and none was given: pass "
      "--up X,Y,Z --north X,Y,Z (directions in mesh coordinates), --tunnel-azimuth DEG (mesh z up, "
      "y along the drive), --frame enu (mesh already x east, y north, z up), or --frame model "
      "for angles relative to the mesh axes");
}

std::string SetLabel(const DiscontinuitySet& s) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "S%d %02.0f/%03.0f  %.1f %%", s.id + 1, s.mean.dip_deg,
                s.mean.dip_direction_deg, 100 * s.area_share);
  return buf;
}

nlohmann::json StructPlanesResultsJson(const StructPlanesResult& r, const geometry::LevelFrame& frame,
                                       const std::string& method, const std::string& elements) {
  nlohmann::json sets = nlohmann::json::array();
  for (const auto& s : r.sets) {
    sets.push_back({{"id", s.id},
                    {"dip_deg", s.mean.dip_deg},
                    {"dip_direction_deg", s.mean.dip_direction_deg},
                    {"fisher_k", s.fisher_k},
                    {"cone63_deg", s.cone63_deg},
                    {"rms_angle_deg", s.rms_angle_deg},
                    {"area_m2", s.area_m2},
                    {"area_share", s.area_share},
                    {"facets", s.facets},
                    {"patches", s.patches},
                    {"centroid", {s.centroid_model.x(), s.centroid_model.y(), s.centroid_model.z()}},
                    {"centroid_right", s.centroid_right},
                    {"centroid_up", s.centroid_up},
                    {"vertical_zone", s.vertical_zone},
                    {"horizontal_zone", s.horizontal_zone},
                    {"face_parallel", s.face_parallel},
                    {"face_angle_deg", s.face_angle_deg},
                    {"vertical_share", s.vertical_share},
                    {"horizontal_share", s.horizontal_share},
                    {"overlap_ratio", std::isnan(s.overlap_ratio) ? nlohmann::json(nullptr)
                                                                  : nlohmann::json(s.overlap_ratio)}});
  }
  nlohmann::json out = {{"frame", {{"georeferenced", frame.georeferenced}, {"description", frame.description}}},
          {"angles", frame.georeferenced ? "true dip / dip direction"
                                         : "relative to the mesh axes (--frame model)"},
          {"method", method},
          {"elements", elements},
          {"iterations", r.iterations},
          {"likelihood_rounds", r.likelihood_rounds},
          {"total_area_m2", r.total_area_m2},
          {"noise_area_share", r.noise_area_share},
          {"background_area_share", r.background_area_share},
          {"patches", r.patches},
          {"small_patch_area_share", r.small_patch_area_share},
          {"out_direction", {r.out_direction_model.x(), r.out_direction_model.y(), r.out_direction_model.z()}},
          {"sets", sets}};
  if (elements == "triangles") {
    out["triangle_normal_noise_deg"] = r.triangle_normal_noise_deg;
    out["normal_smoothing_radius_m"] = r.normal_smoothing_radius_m;
  }
  return out;
}

void WriteSetsCsv(const std::string& path, const StructPlanesResult& r) {
  std::ostringstream out;
  out << "set,dip_deg,dip_direction_deg,fisher_k,cone63_deg,area_m2,area_share,facets,"
         "vertical_zone,horizontal_zone,overlap_ratio,face_parallel\n";
  for (const auto& s : r.sets) {
    out << s.id << ',' << s.mean.dip_deg << ',' << s.mean.dip_direction_deg << ',' << s.fisher_k
        << ',' << s.cone63_deg << ',' << s.area_m2 << ',' << s.area_share << ',' << s.facets << ','
        << s.vertical_zone << ',' << s.horizontal_zone << ',';
    if (!std::isnan(s.overlap_ratio)) out << s.overlap_ratio;
    out << ',' << (s.face_parallel ? 1 : 0) << '\n';
  }
  core::WriteFileAtomically(path, [&](std::ostream& o) { o << out.str(); });
}

std::vector<unsigned char> ReadHighMask(const std::string& path, std::size_t faces) {
  const auto mesh = io::ReadPlyMesh(path);
  const auto* high = mesh.FindFaceField("high");
  if (!high) throw Error(path + ": no per-face `high` field (write it with `curvature -o`)");
  if (mesh.faces.size() != faces) {
    throw Error(path + ": has " + std::to_string(mesh.faces.size()) + " faces, the input mesh has " +
                std::to_string(faces) + " (run curvature on the same mesh)");
  }
  std::vector<unsigned char> mask(faces);
  for (std::size_t f = 0; f < faces; ++f) mask[f] = high->values[f] != 0;
  return mask;
}

void AddSetFaceFields(const StructPlanesResult& result, io::TriangleMesh* mesh) {
  auto& set_id = mesh->AddFaceField("set_id", io::ScalarType::kInt16);
  auto& dip = mesh->AddFaceField("dip", io::ScalarType::kFloat32);
  auto& dd = mesh->AddFaceField("dip_direction", io::ScalarType::kFloat32);
  auto& red = mesh->AddFaceField("red", io::ScalarType::kUInt8);
  auto& green = mesh->AddFaceField("green", io::ScalarType::kUInt8);
  auto& blue = mesh->AddFaceField("blue", io::ScalarType::kUInt8);
  for (std::size_t f = 0; f < mesh->faces.size(); ++f) {
    set_id.values[f] = result.face_set[f];
    dip.values[f] = result.face_orientation[f].dip_deg;
    dd.values[f] = result.face_orientation[f].dip_direction_deg;
    const auto c = OrientationColour(result.face_orientation[f]);
    red.values[f] = c[0], green.values[f] = c[1], blue.values[f] = c[2];
  }
}

io::PointCloud SetsCloud(const io::PointCloud& cloud, const CloudElements& el, const StructPlanesResult& result) {
  io::PointCloud out = cloud;
  out.normals.resize(out.size());
  auto& set_id = out.AddField("set_id", io::ScalarType::kInt16);
  auto& dip = out.AddField("dip", io::ScalarType::kFloat32);
  auto& dd = out.AddField("dip_direction", io::ScalarType::kFloat32);
  auto& area = out.AddField("area", io::ScalarType::kFloat32);
  out.colors.resize(out.size());
  for (std::size_t i = 0; i < out.size(); ++i) {
    out.normals[i] = el.measures.face_normals[i].cast<float>();
    set_id.values[i] = result.face_set[i];
    dip.values[i] = result.face_orientation[i].dip_deg;
    dd.values[i] = result.face_orientation[i].dip_direction_deg;
    area.values[i] = el.measures.face_areas[i];
    const auto c = OrientationColour(result.face_orientation[i]);
    out.colors[i] = {c[0], c[1], c[2]};
  }
  return out;
}

}  // namespace tk::rockmass
