// RunFace: plans the capture, builds the scene, renders the photographs and writes every truth
// file. The one face translation unit that includes OpenCV (image encoding).
#include <chrono>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "tk/core/atomic_file.hpp"
#include "tk/core/error.hpp"
#include "tk/io/camera_yaml.hpp"
#include "tk/io/colmap_model.hpp"
#include "tk/io/ply.hpp"
#include "tk/synth/face.hpp"
#include "tk/core/timing.hpp"

namespace tk::synth {
namespace {

using json = nlohmann::json;

json Vec(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }

using core::Seconds;

json SceneParameters(const FaceSceneOptions& o) {
  json sets = json::array();
  for (const JointSetSpec& s : o.joint_sets) {
    sets.push_back({{"dip_deg", s.dip_deg},
                    {"dip_direction_deg", s.dip_direction_deg},
                    {"spacing_m", s.spacing_m}});
  }
  return {{"width_m", o.width_m},
          {"height_m", o.height_m},
          {"axis_azimuth_deg", o.axis_azimuth_deg},
          {"joint_sets", sets},
          {"mesh_step_m", o.mesh_step_m},
          {"roughness_m", o.roughness_m},
          {"roughness_wavelength_m", o.roughness_wavelength_m},
          {"pullout_probability", o.pullout_probability},
          {"pullout_depth_m", o.pullout_depth_m},
          {"persistence", o.persistence},
          {"traces", o.trace_population == FaceSceneOptions::TracePopulation::kShort ? "short"
                                                                                     : "planes"},
          {"trace_mean_m", o.trace_mean_m},
          {"trace_sd_m", o.trace_sd_m},
          {"trace_min_m", o.trace_min_m},
          {"trace_max_m", o.trace_max_m},
          {"trace_termination", o.trace_termination},
          {"trace_width_m", o.trace_width_m},
          {"trace_depth_m", o.trace_depth_m},
          {"zones", o.zones},
          {"protrusion_m", o.protrusion_m},
          {"undercut_m", o.undercut_m},
          {"wall_length_m", o.wall_length_m},
          {"overbreak_m", o.overbreak_m},
          {"markers", o.markers},
          {"marker_radius_m", o.marker_radius_m},
          {"marker_style", o.marker_style == FaceSceneOptions::MarkerStyle::kAruco ? "aruco"
                                                                                   : "coded"},
          {"marker_dictionary", o.marker_style == FaceSceneOptions::MarkerStyle::kAruco
                                    ? json(o.marker_dictionary)
                                    : json(nullptr)},
          {"marker_size_m", o.marker_style == FaceSceneOptions::MarkerStyle::kAruco
                                ? json(o.PrintedMarkerSide())
                                : json(nullptr)}};
}

json CaptureParameters(const FaceCaptureOptions& c) {
  return {{"width_px", c.width_px},
          {"height_px", c.height_px},
          {"hfov_deg", c.hfov_deg},
          {"k1", c.k1},
          {"k2", c.k2},
          {"p1", c.p1},
          {"p2", c.p2},
          {"stations", c.stations},
          {"station_spacing_m", c.station_spacing_m},
          {"cols", c.cols},
          {"rows", c.rows},
          {"overlap", c.overlap},
          {"jitter_deg", c.jitter_deg},
          {"jitter_m", c.jitter_m},
          {"convergent_deg", c.convergent_deg},
          {"light_offset_m", c.light_offset_m},
          {"ambient", c.ambient},
          {"haze_per_m", c.haze_per_m},
          {"vignetting", c.vignetting},
          {"noise_dn", c.noise_dn},
          {"exposure", c.exposure},
          {"jpeg_quality", c.jpeg_quality},
          {"format", c.format}};
}

void WriteJson(const std::filesystem::path& path, const json& doc) {
  tk::core::WriteFileAtomically(path, [&](std::ostream& os) { os << doc.dump(2) << '\n'; });
}

}  // namespace

void WriteRgbImage(const std::filesystem::path& path, const RgbImage& image, int jpeg_quality) {
  cv::Mat rgb(image.height, image.width, CV_8UC3, const_cast<std::uint8_t*>(image.rgb.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  std::vector<int> params;
  const std::string ext = path.extension().string();
  const bool jpeg = ext == ".jpg" || ext == ".jpeg";
  if (jpeg) params = {cv::IMWRITE_JPEG_QUALITY, jpeg_quality};
  std::vector<std::uint8_t> bytes;
  if (!cv::imencode(jpeg ? ".jpg" : ".png", bgr, bytes, params)) {
    throw Error(path.string() + ": cannot encode the image");
  }
  tk::core::WriteFileAtomically(path, [&](std::ostream& os) {
    os.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  });
}

FaceRunSummary RunFace(const FaceRunOptions& options, const std::filesystem::path& output_dir,
                       tk::core::Progress& progress) {
  std::string why;
  if (!options.scene.Check(&why)) throw UsageError(why);
  if (!options.capture.Check(&why)) throw UsageError(why);
  FaceRunSummary summary;
  const FaceCapturePlan plan = PlanFaceCapture(options.scene, options.capture, options.scene.seed);
  FaceSceneOptions scene_options = options.scene;
  if (options.auto_wall_length) scene_options.wall_length_m = plan.farthest_m + 1.5;
  const auto t0 = std::chrono::steady_clock::now();
  const FaceScene scene = BuildFaceScene(scene_options, progress);
  summary.scene_seconds = Seconds(t0);

  tk::core::AtomicDirectory out(output_dir);
  std::filesystem::create_directories(out.path() / "images");
  const auto t1 = std::chrono::steady_clock::now();
  progress.Start("render", plan.shots.size());
  std::vector<std::vector<MarkerObservation>> observed(plan.shots.size()),
      detected(plan.shots.size());
  for (std::size_t i = 0; i < plan.shots.size(); ++i) {
    VisibilityBuffer visibility;
    const RgbImage image =
        RenderFaceImage(scene, plan.camera, plan.shots[i], options.capture, i + 1, &visibility);
    observed[i] = ObserveMarkers(scene, plan.camera, plan.shots[i], visibility);
    detected[i] = DetectMarkers(scene, plan.camera, plan.shots[i], image, observed[i]);
    WriteRgbImage(out.path() / "images" / plan.shots[i].name, image,
                  options.capture.jpeg_quality);
    progress.Advance();
  }
  progress.Finish();
  summary.render_seconds = Seconds(t1);
  summary.images = static_cast<int>(plan.shots.size());

  // Cameras: COLMAP text model and OpenCV intrinsics.
  tk::io::ColmapModel model;
  model.cameras[1] = plan.camera;
  for (std::size_t i = 0; i < plan.shots.size(); ++i) {
    tk::io::ColmapImage image;
    image.name = plan.shots[i].name;
    image.camera_id = 1;
    image.cam_from_world = plan.shots[i].cam_from_world;
    model.images[static_cast<std::uint32_t>(i + 1)] = image;
  }
  tk::io::WriteColmapModel(out.path() / "sparse", model, tk::io::ColmapFormat::kText);
  tk::io::WriteCameraYaml(out.path() / "camera.yml", tk::io::IntrinsicsFromCamera(plan.camera));

  // Mesh.
  tk::io::PlyWriteOptions ply;
  ply.comments = {"tunnelkit synth face: true surface, x east y north z up, metres",
                  "set_id: 1..K joint set facet, -1 other face surface, -2 wall/roof, -3 floor",
                  "region: 0 face, 1 wall/roof, 2 floor, 3 hidden face fringe behind the contour",
                  "curvature: signed mean curvature 1/m, > 0 convex toward the tunnel"};
  tk::io::WritePlyMesh(out.path() / "mesh.ply", scene.mesh, ply);
  summary.vertices = scene.mesh.vertices.positions.size();
  summary.faces = scene.mesh.faces.size();

  // Joint sets.
  json sets = json::array();
  for (const JointSetTruth& s : scene.sets) {
    sets.push_back({{"id", s.id},
                    {"dip_deg", s.spec.dip_deg},
                    {"dip_direction_deg", s.spec.dip_direction_deg},
                    {"spacing_m", s.spec.spacing_m},
                    {"normal", Vec(s.normal)},
                    {"offset_m", s.offset_m},
                    {"area_m2", s.area_m2},
                    {"area_share", s.area_share}});
  }
  WriteJson(out.path() / "joint_sets.json",
            {{"face_area_m2", scene.face_area_m2},
             {"convention", "normal = upward unit normal; dip = acos(nz), dip_direction = "
                            "atan2(nx, ny) mod 360; plane i: normal . x = offset_m + i * "
                            "spacing_m; area_share = area of faces with this set_id in region 0 "
                            "/ face_area_m2"},
             {"sets", sets}});

  // Traces.
  json lines = json::array();
  std::vector<double> per_set(scene.sets.size(), 0.0);
  std::vector<int> per_set_count(scene.sets.size(), 0);
  for (const TracePolyline& line : scene.traces) {
    json points = json::array();
    for (const Eigen::Vector3d& p : line.points) points.push_back(Vec(p));
    json entry = {{"set_id", line.set_id},
                  {"kind", line.kind},
                  {"plane_index", line.plane_index},
                  {"length_m", line.length_m},
                  {"points", points}};
    if (!line.crease_angles_deg.empty()) entry["crease_angles_deg"] = line.crease_angles_deg;
    lines.push_back(std::move(entry));
    per_set[line.set_id - 1] += line.length_m;
    per_set_count[line.set_id - 1] += 1;
  }
  json trace_sets = json::array();
  for (std::size_t k = 0; k < scene.sets.size(); ++k) {
    trace_sets.push_back({{"set_id", k + 1},
                          {"count", per_set_count[k]},
                          {"length_m", per_set[k]}});
  }
  const double density = scene.face_area_m2 > 0 ? scene.trace_length_m / scene.face_area_m2 : 0;
  WriteJson(out.path() / "traces.json",
            {{"population", scene.options.trace_population ==
                                    FaceSceneOptions::TracePopulation::kShort
                                ? "short"
                                : "planes"},
             {"count", scene.traces.size()},
             {"total_length_m", scene.trace_length_m},
             {"face_area_m2", scene.face_area_m2},
             {"density_m_per_m2", density},
             {"pullout_points_exact", scene.pullout_truth_exact},
             {"pullout_points_mesh", scene.pullout_truth_fallback},
             {"pullout_onto_mesh_m",
              {{"mean", scene.pullout_onto_mesh_mean_m},
               {"p95", scene.pullout_onto_mesh_p95_m},
               {"max", scene.pullout_onto_mesh_max_m}}},
             {"sets", trace_sets},
             {"traces", lines}});

  // Control points.
  tk::core::WriteFileAtomically(out.path() / "control_points.csv", [&](std::ostream& os) {
    os << "id,x,y,z\n";
    char line[160];
    for (const ControlPoint& cp : scene.control_points) {
      std::snprintf(line, sizeof(line), "%d,%.6f,%.6f,%.6f\n", cp.id, cp.center.x(),
                    cp.center.y(), cp.center.z());
      os << line;
    }
  });

  // Marker observations (the CSV `sfm --detections` reads): truth and the centroid detector.
  const auto write_observations = [&](const char* name,
                                      const std::vector<std::vector<MarkerObservation>>& all) {
    tk::core::WriteFileAtomically(out.path() / name, [&](std::ostream& os) {
      os << "image,id,x,y\n";
      char line[160];
      for (std::size_t i = 0; i < all.size(); ++i) {
        for (const MarkerObservation& m : all[i]) {
          std::snprintf(line, sizeof(line), "%s,%d,%.4f,%.4f\n", plan.shots[i].name.c_str(), m.id,
                        m.pixel.x(), m.pixel.y());
          os << line;
        }
      }
    });
  };
  write_observations("marker_observations.csv", observed);
  write_observations("marker_detections.csv", detected);
  std::size_t num_observed = 0, num_detected = 0;
  for (std::size_t i = 0; i < plan.shots.size(); ++i) {
    num_observed += observed[i].size();
    num_detected += detected[i].size();
  }
  summary.marker_observations = num_observed;
  summary.marker_detections = num_detected;

  // Summary.
  json images = json::array();
  for (std::size_t i = 0; i < plan.shots.size(); ++i) {
    const FaceShot& s = plan.shots[i];
    images.push_back({{"image_id", i + 1},
                      {"name", "images/" + s.name},
                      {"station", s.station},
                      {"row", s.row},
                      {"col", s.col},
                      {"distance_m", s.distance_m},
                      {"center", Vec(geometry::CameraCenterInWorld(s.cam_from_world))}});
  }
  json zones = json::array();
  for (const Zone& z : scene.zones) {
    zones.push_back({{"a_m", z.a_m},
                     {"h_m", z.h_m},
                     {"radius_m", z.radius_m},
                     {"amplitude_m", z.amplitude_m},
                     {"kind", z.amplitude_m > 0 ? "protrusion" : "undercut"}});
  }
  json markers = json::array();
  for (const ControlPoint& cp : scene.control_points) {
    json m = {{"id", cp.id}, {"center", Vec(cp.center)}, {"normal", Vec(cp.normal)},
              {"radius_m", cp.radius_m}};
    if (!cp.modules.empty()) {
      m["aruco_id"] = cp.id;
      m["printed_side_m"] = cp.module_m * cp.modules_per_side;
    }
    markers.push_back(m);
  }
  json doc;
  doc["scene"] = "face";
  doc["seed"] = options.scene.seed;
  doc["frame"] = {{"axes", "x east, y north, z up, metres"},
                  {"tunnel_axis_t", Vec(scene.frame.t)},
                  {"right_r", Vec(scene.frame.r)},
                  {"up_u", Vec(scene.frame.u)},
                  {"design_face", "plane s = 0 through the origin (face centre at floor level); "
                                  "cameras at s < 0; point (a, s, h) = a r + s t + h u"}};
  doc["parameters"] = {{"scene", SceneParameters(scene_options)},
                       {"capture", CaptureParameters(options.capture)}};
  doc["camera"] = {{"model", geometry::CameraModelName(plan.camera.model)},
                   {"width", plan.camera.width},
                   {"height", plan.camera.height},
                   {"params", plan.camera.params}};
  doc["capture"] = {{"images", plan.shots.size()},
                    {"footprint_width_m", plan.footprint_width_m},
                    {"footprint_height_m", plan.footprint_height_m},
                    {"overlap_horizontal", plan.overlap_horizontal},
                    {"overlap_vertical", plan.overlap_vertical},
                    {"farthest_m", plan.farthest_m}};
  doc["images"] = images;
  doc["zones"] = zones;
  doc["control_points"] = markers;
  doc["joint_sets"] = sets;
  doc["mesh"] = {{"vertices", summary.vertices},
                 {"faces", summary.faces},
                 {"face_area_m2", scene.face_area_m2}};
  doc["traces"] = {{"count", scene.traces.size()},
                   {"total_length_m", scene.trace_length_m},
                   {"density_m_per_m2", density}};
  doc["files"] = {{"images", "images/"},
                  {"cameras", "sparse/ (COLMAP text model)"},
                  {"intrinsics", "camera.yml"},
                  {"mesh", "mesh.ply"},
                  {"joint_sets", "joint_sets.json"},
                  {"traces", "traces.json"},
                  {"control_points", "control_points.csv"},
                  {"marker_observations", "marker_observations.csv (ideal detector: truth)"},
                  {"marker_detections", "marker_detections.csv (centroid detector; coded targets only)"}};
  doc["markers"] = {{"observations", num_observed}, {"detections", num_detected}};
  WriteJson(out.path() / "scene.json", doc);
  out.Commit();
  summary.face_area_m2 = scene.face_area_m2;
  summary.trace_length_m = scene.trace_length_m;
  return summary;
}

}  // namespace tk::synth
