// `synth face`: photographs of a blasted tunnel face with exact ground truth (docs/synth.md).
#include <memory>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "tk/core/error.hpp"
#include "tk/core/log.hpp"
#include "tk/synth/face.hpp"

namespace tk::tools::synth {
namespace {

struct FaceCommandState {
  tk::synth::FaceRunOptions run;
  std::string output;
  std::string preset = "small";
  std::vector<std::string> joint_sets;
  double wall_length_m = 0.0;
  std::string marker_style;  // empty: FaceSceneOptions' default
};

// Values of the realistic preset (Huangtai tunnel, [face-blasting] §3.1: 16.5 m wide, ~12 m high).
void ApplyHuangtai(CLI::App& sub, FaceCommandState& s) {
  auto unset = [&](const char* name) { return sub.count(name) == 0; };
  auto& sc = s.run.scene;
  auto& cap = s.run.capture;
  if (unset("--width-m")) sc.width_m = 16.5;
  if (unset("--height-m")) sc.height_m = 12.0;
  if (unset("--mesh-step-m")) sc.mesh_step_m = 0.025;
  if (unset("--roughness-m")) sc.roughness_m = 0.04;
  if (unset("--roughness-wavelength-m")) sc.roughness_wavelength_m = 2.5;
  if (unset("--pullout-depth-m")) sc.pullout_depth_m = 0.5;
  if (unset("--protrusion-m")) sc.protrusion_m = 0.6;
  if (unset("--undercut-m")) sc.undercut_m = 0.45;
  if (unset("--overbreak-m")) sc.overbreak_m = 0.12;
  if (unset("--marker-radius-m")) sc.marker_radius_m = 0.1;
  if (unset("--joint-set")) {
    sc.joint_sets = {{62.0, 175.0, 0.9}, {72.0, 35.0, 1.1}, {78.0, 320.0, 1.3}};
  }
  if (unset("--width-px")) cap.width_px = 1600;
  // 3 x 3 images per station: with a 3:2 image on a 16.5 x 12 m face this keeps both overlaps in
  // the paper's 30-50 % and the horizontal field at 8.2 m (5-10 m in [face-blasting] §2.2.2).
  if (unset("--rows")) cap.rows = 3;
}

}  // namespace

void AddFaceCommand(tk::core::ToolApp& app, SceneRunner* run) {
  CLI::App* sub = app.cli().add_subcommand(
      "face", "Photographs of a blasted tunnel face cut by joint sets, taken as [face-blasting] §2.2.2 "
              "prescribes (truth: mesh.ply, sparse/, joint_sets.json, traces.json, ...)");
  auto s = std::make_shared<FaceCommandState>();
  auto& sc = s->run.scene;
  auto& cap = s->run.capture;
  sub->add_option("-o,--output", s->output, "Output directory (replaced)")->required();
  sub->add_option("--preset", s->preset,
                  "small (4 x 3 m, 800 px: fast, for tests) or huangtai (16.5 x 12 m, 1600 px); "
                  "options given explicitly win")
      ->check(CLI::IsMember({"small", "huangtai"}));
  sub->add_option("--width-m", sc.width_m, "Excavation width [m]");
  sub->add_option("--height-m", sc.height_m, "Excavation height [m]");
  sub->add_option("--axis-azimuth-deg", sc.axis_azimuth_deg,
                  "Tunnel axis azimuth, clockwise from north [deg] (0: cameras look north)");
  sub->add_option("--joint-set", s->joint_sets,
                  "Joint set DIP/DIPDIR/SPACING [deg/deg/m], 2 to 4 times (default 60/180/0.45 "
                  "70/30/0.6 80/340/0.7)");
  sub->add_option("--mesh-step-m", sc.mesh_step_m, "Grid step of the face mesh [m]");
  sub->add_option("--roughness-m", sc.roughness_m, "Amplitude of the longest roughness wave [m]");
  sub->add_option("--roughness-wavelength-m", sc.roughness_wavelength_m,
                  "Longest roughness wavelength [m] (octaves halve down to 4 mesh steps)");
  sub->add_option("--pullout", sc.pullout_probability,
                  "Share of blocks cut by the blast fracture that fall out");
  sub->add_option("--pullout-depth-m", sc.pullout_depth_m,
                  "Deepest pull-out behind the fracture surface [m]");
  sub->add_option("--persistence", sc.persistence,
                  "Open share of each joint plane (planes) or of each plane's line on the face "
                  "(short)");
  sub->add_option_function<std::string>(
         "--traces",
         [&sc](const std::string& v) {
           sc.trace_population = v == "short" ? tk::synth::FaceSceneOptions::TracePopulation::kShort
                                              : tk::synth::FaceSceneOptions::TracePopulation::kPlanes;
         },
         "Trace population: planes (open stretches of persistent joint planes, long) or short "
         "(lognormal short joints carved as grooves, as in the field; default planes)")
      ->check(CLI::IsMember({"planes", "short"}));
  sub->add_option("--trace-mean-m", sc.trace_mean_m, "short: mean trace length [m]");
  sub->add_option("--trace-sd-m", sc.trace_sd_m, "short: standard deviation of the length [m]");
  sub->add_option("--trace-min-m", sc.trace_min_m, "short: shortest drawn trace [m]");
  sub->add_option("--trace-max-m", sc.trace_max_m, "short: longest drawn trace [m]");
  sub->add_option("--trace-termination", sc.trace_termination,
                  "short: share of trace ends that stop at an earlier set's trace");
  sub->add_option("--trace-width-m", sc.trace_width_m, "short: groove half-width [m]");
  sub->add_option("--trace-depth-m", sc.trace_depth_m, "short: groove depth [m]");
  sub->add_option("--zones", sc.zones, "Zones of protrusion / undercut");
  sub->add_option("--protrusion-m", sc.protrusion_m, "Peak of the protrusion zone [m]");
  sub->add_option("--undercut-m", sc.undercut_m, "Peak of the undercut zone [m]");
  sub->add_option("--overbreak-m", sc.overbreak_m, "Largest wall overbreak [m]");
  sub->add_option("--wall-length-m", s->wall_length_m,
                  "Tunnel stub in front of the face [m] (0 = to 1.5 m behind the last station)");
  sub->add_option("--markers", sc.markers, "Targets (control points, ids 1 to N), 0 to 8");
  sub->add_option("--marker-radius-m", sc.marker_radius_m,
                  "Target radius [m] (the flat disc under it is 1.3 x this)");
  sub->add_option("--marker-style", s->marker_style,
                  "coded (black disc, white centre dot, 8-sector code) or aruco (a printed ArUco "
                  "square, id = the control point's id); default coded; --marker-dictionary or "
                  "--marker-size-m alone mean aruco")
      ->check(CLI::IsMember({"coded", "aruco"}));
  sub->add_option("--marker-dictionary", sc.marker_dictionary,
                  "aruco: cv::aruco predefined dictionary of the printed targets")
      ->capture_default_str();
  sub->add_option("--marker-size-m", sc.marker_size_m,
                  "aruco: printed side of the marker (black border included) [m]; 0 = 1.3 x "
                  "--marker-radius-m; on a white sheet one module wider on every side");
  sub->add_option("--width-px", cap.width_px, "Image width [px]");
  sub->add_option("--height-px", cap.height_px, "Image height [px] (0 = 2/3 of the width)");
  sub->add_option("--hfov-deg", cap.hfov_deg, "Horizontal field of view [deg]");
  sub->add_option("--k1", cap.k1, "Radial distortion k1 (OPENCV model)");
  sub->add_option("--k2", cap.k2, "Radial distortion k2");
  sub->add_option("--p1", cap.p1, "Tangential distortion p1");
  sub->add_option("--p2", cap.p2, "Tangential distortion p2");
  sub->add_option("--stations", cap.stations, "Camera stations along the axis");
  sub->add_option("--station-spacing-m", cap.station_spacing_m,
                  "Spacing of the stations [m] (1.5-2.0 in [face-blasting])");
  sub->add_option("--cols", cap.cols, "Images per row at a station");
  sub->add_option("--rows", cap.rows, "Rows of images at a station");
  sub->add_option("--overlap", cap.overlap,
                  "Least overlap of neighbouring images at the first station (0.3-0.5)");
  sub->add_option("--jitter-deg", cap.jitter_deg, "Random view direction deviation [deg]");
  sub->add_option("--jitter-m", cap.jitter_m, "Random camera position deviation [m]");
  sub->add_option("--convergent-deg", cap.convergent_deg,
                  "Turn each image off the middle of its station's grid this far toward it "
                  "[deg] (convergent views for self-calibration without a camera file; 0 = "
                  "straight along the axis)");
  sub->add_option("--light-offset-m", cap.light_offset_m, "Lamp height above the camera [m]");
  sub->add_option("--ambient", cap.ambient, "Ambient light share");
  sub->add_option("--haze-per-m", cap.haze_per_m, "Dust haze attenuation [1/m]");
  sub->add_option("--vignetting", cap.vignetting, "Brightness loss in the corners");
  sub->add_option("--noise-dn", cap.noise_dn, "Sensor noise sigma [grey levels]");
  sub->add_option("--exposure", cap.exposure, "Exposure factor");
  sub->add_option("--jpeg-quality", cap.jpeg_quality, "JPEG quality (1-100)");
  sub->add_option("--format", cap.format, "Image format")->check(CLI::IsMember({"jpg", "png"}));
  sub->callback([&app, sub, run, s] {
    *run = [&app, sub, s] {
      if (s->preset == "huangtai") ApplyHuangtai(*sub, *s);
      using Style = tk::synth::FaceSceneOptions::MarkerStyle;
      const bool aruco_option = sub->count("--marker-dictionary") + sub->count("--marker-size-m") > 0;
      if (s->marker_style == "coded" && aruco_option) {
        throw tk::UsageError("--marker-dictionary and --marker-size-m are for --marker-style aruco");
      }
      if (s->marker_style == "coded") s->run.scene.marker_style = Style::kCoded;
      if (s->marker_style == "aruco" || aruco_option) s->run.scene.marker_style = Style::kAruco;
      if (!s->joint_sets.empty()) {
        s->run.scene.joint_sets.clear();
        for (const std::string& text : s->joint_sets) {
          s->run.scene.joint_sets.push_back(tk::synth::ParseJointSet(text));
        }
      }
      s->run.auto_wall_length = s->wall_length_m <= 0.0;
      if (!s->run.auto_wall_length) s->run.scene.wall_length_m = s->wall_length_m;
      s->run.scene.seed = app.common().seed;
      const tk::synth::FaceRunSummary summary =
          tk::synth::RunFace(s->run, s->output, app.progress());
      app.report().AddOutput(s->output);
      app.report().AddStage("scene", summary.scene_seconds);
      app.report().AddStage("render", summary.render_seconds);
      auto& r = app.report().results();
      r["images"] = summary.images;
      r["vertices"] = summary.vertices;
      r["faces"] = summary.faces;
      r["face_area_m2"] = summary.face_area_m2;
      r["trace_length_m"] = summary.trace_length_m;
      r["marker_observations"] = summary.marker_observations;
      r["marker_detections"] = summary.marker_detections;
      tk::core::LogInfo("wrote " + std::to_string(summary.images) + " images and the truth to " +
                        s->output);
      return 0;
    };
  });
}

}  // namespace tk::tools::synth
