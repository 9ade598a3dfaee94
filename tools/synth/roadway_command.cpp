// synth roadway: camera image + Livox-like LiDAR scan of a coal-mine roadway with its truth.
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "tk/core/log.hpp"
#include "tk/synth/roadway_generator.hpp"

namespace tk::tools::synth {

void AddRoadwayCommand(tk::core::ToolApp& app, SceneRunner* run) {
  struct State {
    tk::synth::RoadwayOptions scene;
    tk::synth::RoadwayOutputOptions output;
    std::string output_dir;
  };
  auto state = std::make_shared<State>();
  auto& o = state->scene;
  CLI::App* cmd = app.cli().add_subcommand(
      "roadway",
      "Coal-mine roadway digital-twin scene ([roadway-twin]): rectangular roadway, cutting face, roof "
      "and rib ducts; camera image + Livox Avia-like rosette LiDAR scan from a roadheader");
  cmd->add_option("-o,--output", state->output_dir, "Output directory (created or replaced)")
      ->required();
  cmd->add_option("--width", o.width_m, "Roadway width w [m]");
  cmd->add_option("--height", o.height_m, "Roadway height h [m]");
  cmd->add_option("--roof-z", o.roof_z_m, "Roof height above the guidance laser (origin) [m]");
  cmd->add_option("--face-y", o.face_y_m, "Face distance ahead of the guidance laser [m]");
  cmd->add_option("--roof-duct", o.roof_duct, "Ventilation duct on the roof [true/false]");
  cmd->add_option("--roof-duct-radius", o.roof_duct_radius_m, "Roof duct radius [m]");
  cmd->add_option("--roof-duct-x", o.roof_duct_x_m, "Roof duct axis, right of the midline [m]");
  cmd->add_option("--roof-duct-end", o.roof_duct_end_m, "Roof duct ends this far from the face [m]");
  cmd->add_option("--rib-duct", o.rib_duct, "Ventilation duct on the left rib [true/false]");
  cmd->add_option("--rib-duct-radius", o.rib_duct_radius_m, "Rib duct radius [m]");
  cmd->add_option("--rib-duct-z", o.rib_duct_z_m, "Rib duct axis height above the floor [m]");
  cmd->add_option("--rib-duct-end", o.rib_duct_end_m, "Rib duct ends this far from the face [m]");
  cmd->add_option("--rig-to-face", o.rig_to_face_m, "LiDAR distance to the face [m]");
  cmd->add_option("--nav-x", o.nav_x_m, "Navigation unit X in the roadway frame [m]");
  cmd->add_option("--nav-z", o.nav_z_m, "Navigation unit Z in the roadway frame [m]");
  cmd->add_option("--yaw", o.yaw_deg, "Roadheader yaw [deg, + towards the left rib]");
  cmd->add_option("--pitch", o.pitch_deg, "Roadheader pitch [deg, + nose up]");
  cmd->add_option("--roll", o.roll_deg, "Roadheader roll [deg]");
  cmd->add_option("--nav-yaw-noise", o.nav_yaw_noise_deg,
                  "Noise sigma of the reported heading (navigation.json) [deg]");
  cmd->add_option("--nav-tilt-noise", o.nav_tilt_noise_deg,
                  "Noise sigma of the reported pitch and roll [deg]");
  cmd->add_option("--nav-position-noise", o.nav_position_noise_m,
                  "Noise sigma of the reported position, per axis [m]");
  cmd->add_option("--board-views", o.board_views,
                  "Calibration board poses seen by camera and LiDAR (calib/; 0 = none)");
  cmd->add_option("--board-scan", o.board_scan_s,
                  "Seconds the LiDAR integrates each calibration view [s]");
  cmd->add_option("--board-corners", o.board_cols, "Board inner corners along its width");
  cmd->add_option("--board-rows", o.board_rows, "Board inner corners along its height");
  cmd->add_option("--board-square", o.board_square_m, "Board square size [m]");
  cmd->add_option("--image-width", o.image_width, "Image width [px]");
  cmd->add_option("--image-height", o.image_height, "Image height [px]");
  cmd->add_option("--focal", o.focal_px, "Focal length [px]");
  cmd->add_option("--distortion", o.distortion, "OPENCV distortion k1 k2 p1 p2")->expected(4);
  cmd->add_option("--lidar-points", o.lidar_points, "LiDAR shots");
  cmd->add_option("--lidar-rate", o.lidar_rate_hz, "LiDAR shots per second [Hz]");
  cmd->add_option("--range-noise", o.range_noise_m, "LiDAR range noise sigma [m]");
  cmd->add_option("--angular-noise", o.angular_noise_deg, "LiDAR angular noise sigma [deg]");
  cmd->add_option("--fov-h", o.fov_h_deg, "LiDAR horizontal field of view [deg]");
  cmd->add_option("--fov-v", o.fov_v_deg, "LiDAR vertical field of view [deg]");
  cmd->add_option("--image-format", state->output.image_format, "Image format: png or jpg");
  cmd->add_option("--supersample", state->output.supersample,
                  "Colour samples per pixel and axis (anti-aliasing)");
  cmd->callback([&app, state, run] {
    *run = [&app, state] {
      const auto summary = tk::synth::RunSynthRoadway(state->scene, state->output,
                                                      app.common().seed, state->output_dir,
                                                      app.progress());
      auto& results = app.report().results();
      results["points"] = summary.points;
      results["depth_d_m"] = summary.depth_m;
      nlohmann::json counts = nlohmann::json::object();
      for (int r = 0; r < 7; ++r) {
        counts[tk::synth::RoadwayRegionName(static_cast<tk::synth::RoadwayRegion>(r))] =
            summary.region_points[static_cast<std::size_t>(r)];
      }
      results["region_points"] = counts;
      app.report().AddOutput(state->output_dir);
      tk::core::LogInfo("roadway: " + std::to_string(summary.points) + " LiDAR points, d = " +
                        std::to_string(summary.depth_m) + " m, in " + state->output_dir);
      return 0;
    };
  });
}

}  // namespace tk::tools::synth
