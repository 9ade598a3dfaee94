// `synth face`: photographs of a synthetic blasted tunnel face (face_scene.hpp) taken as the
// capture plan of [face-blasting] §2.2.2 prescribes, with every truth the downstream tools need
// (docs/synth.md "face").
//
// Capture plan: stations along the tunnel axis every `station_spacing_m` (1.5-2.0 m in the paper),
// the nearest at the distance where `cols` x `rows` images translated across the face cover it
// with at least `overlap` (30-50 %) between neighbours; at each station the camera looks along
// the axis (near-perpendicular to the face) with a small random jitter, or, with
// `convergent_deg`, turned toward the middle of the face: parallel views of a near-planar face
// leave focal length and camera distance correlated in self-calibration, convergent ones do not
// ([fraser-selfcal], [remondino-calib]). One camera (COLMAP OPENCV model: fx fy cx cy k1 k2 p1
// p2) for all images.
//
// Rendering (CPU): mesh vertices are projected through the camera model (Camera::ImgFromCam,
// tk/geometry/camera.hpp: the same projection the truth uses), rasterized with a z-buffer
// (rasterizer.hpp), and shaded per pixel: a procedural solid rock texture evaluated at the 3D
// surface point (multi-octave gradient noise band-limited to the pixel footprint, mineral
// speckle, colour per block, iron-stained joint facets, dark open joint traces, coded circular
// targets or printed ArUco squares), lit by a point light beside the camera with inverse-square fall-off, optional dust
// haze, vignetting, sensor noise, then JPEG (or PNG) encoding.
//
// Outputs (the directory is replaced atomically):
//   images/sS_NN.jpg        the photographs (station S from 1, image NN from 01)
//   sparse/                 COLMAP text model: cameras.txt, images.txt (true cam_from_world),
//                           points3D.txt (empty)
//   camera.yml              the true intrinsics (OpenCV FileStorage, tk/io/camera_yaml.hpp)
//   mesh.ply                the true surface (vertex normals, `curvature`; face `set_id`,
//                           `region`)
//   joint_sets.json         id, dip, dip direction, spacing, normal, offset, area share
//   traces.json             trace polylines per set and their lengths
//   control_points.csv      id,x,y,z of the target centres
//   marker_observations.csv image,id,x,y: true pixel of every visible target centre (ObserveMarkers)
//   marker_detections.csv   image,id,x,y: the same refined from the pixels (DetectMarkers; coded
//                           targets only, header only for printed ArUco targets)
//   scene.json              everything above summarised, with the seed and all parameters
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "tk/core/progress.hpp"
#include "tk/geometry/camera.hpp"
#include "tk/geometry/rigid3.hpp"
#include "tk/synth/face_scene.hpp"
#include "tk/synth/rasterizer.hpp"

namespace tk::synth {

struct FaceCaptureOptions {
  int width_px = 800;
  int height_px = 0;           // 0 = 2/3 of the width
  double hfov_deg = 65.0;      // horizontal field of view
  double k1 = -0.06, k2 = 0.02, p1 = 0.0005, p2 = -0.0004;
  int stations = 2;
  double station_spacing_m = 1.75;
  int cols = 3;                // images per row at a station
  int rows = 2;                // rows of images at a station
  double overlap = 0.4;        // least overlap between neighbouring images at the first station
  double jitter_deg = 1.0;     // random deviation of the view direction and roll
  double jitter_m = 0.03;      // random deviation of the camera position
  // Convergent views for self-calibration: every image off the centre of its station's grid is
  // turned by this angle toward the grid's centre (the camera stays where it is, so its footprint
  // moves inward by about distance x tan). 0 = every image looks along the axis.
  double convergent_deg = 0.0;
  double light_offset_m = 0.3; // the lamp sits this far above the camera
  double ambient = 0.05;       // share of light that reaches everything
  double haze_per_m = 0.01;    // dust: attenuation per metre (0 = clear air)
  double vignetting = 0.35;    // brightness loss in the image corners
  double noise_dn = 2.0;       // sensor noise sigma in 8-bit grey levels
  double exposure = 1.3;
  int jpeg_quality = 92;
  std::string format = "jpg";  // jpg or png

  bool Check(std::string* why) const;
};

struct FaceShot {
  std::string name;  // relative to images/
  int station = 0, row = 0, col = 0;
  geometry::Rigid3d cam_from_world;
  double distance_m = 0.0;  // from the design face
};

struct FaceCapturePlan {
  geometry::Camera camera;
  std::vector<FaceShot> shots;
  double footprint_width_m = 0.0, footprint_height_m = 0.0;  // at the first station
  double overlap_horizontal = 0.0, overlap_vertical = 0.0;    // at the first station
  double farthest_m = 0.0;
};

FaceCapturePlan PlanFaceCapture(const FaceSceneOptions& scene, const FaceCaptureOptions& capture,
                                std::uint64_t seed);

struct RgbImage {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;  // row-major, 3 bytes per pixel
};

// Renders one photograph; `image_index` selects the noise stream (Rng::ForStream(seed, index)).
// When `visibility` is given it receives the rasterizer's buffer (triangle ids, weights, depth).
RgbImage RenderFaceImage(const FaceScene& scene, const geometry::Camera& camera,
                         const FaceShot& shot, const FaceCaptureOptions& options,
                         std::uint64_t image_index, VisibilityBuffer* visibility = nullptr);

// One target seen in one photograph (face_markers.cpp).
struct MarkerObservation {
  int id = 0;
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();  // COLMAP convention: top-left centre (0.5, 0.5)
};

// The ideal marker detector (truth, not a detection): every target whose centre is in front of
// the camera and faces it, projects (the true camera, distortion included) inside the image, and
// is what the z-buffer shows at that pixel (the pixel's triangle is face surface at the centre's
// depth, so a nearer wall, block or roof hides it). `visibility` is RenderFaceImage's buffer.
std::vector<MarkerObservation> ObserveMarkers(const FaceScene& scene,
                                              const geometry::Camera& camera,
                                              const FaceShot& shot,
                                              const VisibilityBuffer& visibility);

// A simple detector on the rendered pixels: each true observation is refined to the
// intensity-weighted centroid of the target's white centre dot in a window of half the target's
// projected radius around it (iterated); targets whose centre dot is smaller than
// 1.5 px in radius, or whose window has no contrast, are not detected. It starts from the true
// position (perfect coarse localisation), so it measures sub-pixel localisation only. Coded
// targets only: printed ArUco targets (FaceSceneOptions::kAruco) have no centre dot and are left
// to a real detector (`sfm --detect-markers`).
std::vector<MarkerObservation> DetectMarkers(const FaceScene& scene,
                                             const geometry::Camera& camera,
                                             const FaceShot& shot, const RgbImage& image,
                                             const std::vector<MarkerObservation>& truth);

struct FaceRunOptions {
  FaceSceneOptions scene;
  FaceCaptureOptions capture;
  // wall_length_m of the scene is set from the plan (the farthest camera + 1.5 m) when this is 0.
  bool auto_wall_length = true;
};

struct FaceRunSummary {
  int images = 0;
  std::size_t vertices = 0, faces = 0;
  double face_area_m2 = 0.0, trace_length_m = 0.0;
  double scene_seconds = 0.0, render_seconds = 0.0;
  std::size_t marker_observations = 0, marker_detections = 0;  // over all images
};

FaceRunSummary RunFace(const FaceRunOptions& options, const std::filesystem::path& output_dir,
                       tk::core::Progress& progress = tk::core::NullProgress());

// Encodes and writes an image (JPEG by the extension .jpg/.jpeg with `jpeg_quality`, else PNG).
void WriteRgbImage(const std::filesystem::path& path, const RgbImage& image, int jpeg_quality);

}  // namespace tk::synth
