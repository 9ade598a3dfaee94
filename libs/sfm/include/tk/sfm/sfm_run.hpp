// The `sfm` step end to end (docs/sfm.md): read the COLMAP match database and the intrinsics,
// build tracks, run the incremental mapper, put the model into metres when a scale bar or control
// points are given, and describe the result (JSON), the sparse cloud (PLY) and a plan view (PNG).
//
// Intrinsics, first that applies: a camera YAML (`calibrate`'s camera.yml, shared by every
// image), else the database's cameras with their focal length replaced by --focal-px, else the
// database's cameras as they are (a focal length that is only a guess is then refined).
//
// Markers (scale and frame): a detections CSV `image,id,x,y` (header line required; image = the
// image name in the database, id = marker id, x y = pixel in COLMAP's convention, the top-left
// pixel centre at (0.5, 0.5)), or the same rows given in memory (`sfm --detect-markers`: the
// printed-target detector's output), gives each marker's observations; a marker seen in >= 2 registered
// images is triangulated (DLT then least squares). A scale bar (ids a, b and their distance in
// metres) scales the model; control points (CSV `id,x,y,z` in the tunnel frame, metres; >= 3
// triangulated) give the similarity to the tunnel frame. Without either the model is in
// arbitrary units and the results say so.
#pragma once

#include <filesystem>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "tk/core/progress.hpp"
#include "tk/geometry/rigid3.hpp"
#include "tk/sfm/incremental_mapper.hpp"
#include "tk/sfm/marker_tables.hpp"
#include "tk/sfm/reconstruction.hpp"

namespace tk::sfm {

struct ScaleBar {
  std::string id_a, id_b;
  double length_m = 0.0;
};

// "a,b,length" -> ScaleBar; tk::UsageError when malformed or the length is not positive.
ScaleBar ParseScaleBar(const std::string& text);

struct SfmOptions {
  std::filesystem::path database;
  std::filesystem::path camera_yaml;      // empty: cameras from the database
  double focal_px = 0.0;                  // > 0: focal length fallback for the database cameras
  std::filesystem::path image_path;       // empty: points are grey
  std::filesystem::path detections_csv;   // marker observations
  // Marker observations in memory instead of detections_csv (not both); `detections_source`
  // names where they came from in messages ("--detect-markers DICT_4X4_50").
  bool use_marker_observations = false;
  std::vector<MarkerObservation> marker_observations;
  std::string detections_source;
  std::filesystem::path control_points_csv;
  std::vector<ScaleBar> scale_bars;
  bool refine_intrinsics = false;         // focal length and distortion in global BA
  // With intrinsics refined: also try the camera as OPENCV at the end (MapperOptions::try_full_camera_model).
  bool try_full_camera_model = true;
  // Then try a SIMPLE_RADIAL camera as RADIAL (MapperOptions::try_radial_camera_model).
  bool try_radial_camera_model = true;
  bool split_models = true;               // build further models from unregistered images
  MapperOptions mapper;

  bool Check(std::string* why) const;
};

struct MarkerResult {
  std::string id;
  std::size_t num_views = 0;
  bool triangulated = false;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  // in the output frame
  double mean_reproj_error_px = 0.0;
  bool is_control_point = false;
  double control_residual_m = 0.0;  // |aligned - known|, for control points
};

struct ScaleBarResult {
  ScaleBar bar;
  double model_length = 0.0;  // in the output frame
  double relative_error = 0.0;  // (model_length - length) / length, after the final transform
};

// A further model, started (as COLMAP does) from the images the models before it could not
// register. Only its own images are in `reconstruction`; it stays in arbitrary units.
struct SfmSplitModel {
  Reconstruction reconstruction;
  TrackStats track_stats;
  MapperSummary mapper;
};

struct SfmRun {
  // The first model (the one scale, frame, PLY and PNG describe).
  Reconstruction reconstruction;
  TrackStats track_stats;
  MapperSummary mapper;
  // When the images split: the further models, in the order they were built.
  std::vector<SfmSplitModel> other_models;
  std::vector<std::string> images_in_no_model;
  std::string frame = "arbitrary";  // arbitrary | scale_bar | control_points
  geometry::Sim3d output_from_model;
  std::vector<MarkerResult> markers;
  std::vector<ScaleBarResult> scale_bars;
  double control_rms_m = 0.0;
  std::vector<std::pair<std::string, double>> stage_seconds;
  std::vector<std::string> warnings;
  std::string intrinsics_source;

  // Over every observation of every point.
  double MeanReprojectionErrorPx() const;
  double MedianReprojectionErrorPx() const;
  double MeanTrackLength() const;
};

// Throws tk::Error (exit 1) for unreadable inputs and for a first model that cannot be started
// (too few matches, no initial pair: the message says what to do). Images the first model cannot
// register start further models (other_models) while two or more of them still share a pair
// that passes the initial-pair tests.
SfmRun RunSfm(const SfmOptions& options, core::Progress& progress);

// The report's "results" object.
nlohmann::json SfmResultsJson(const SfmRun& run);

// Sparse cloud: x y z, red green blue, track_length (uchar/ushort), error (px, float).
void WriteSparsePly(const std::filesystem::path& path, const SfmRun& run);
// Cameras and points seen from above (up = the mean of the cameras' image-up directions).
void WriteSfmTopViewPng(const std::filesystem::path& path, const SfmRun& run);

}  // namespace tk::sfm
