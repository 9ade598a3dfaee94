// Target observations of `synth face`: the ideal detector (projection of the true centres,
// occlusion-tested with the z-buffer) and a centroid detector on the rendered pixels.
#include <algorithm>
#include <cmath>
#include <limits>

#include "tk/synth/face.hpp"

namespace tk::synth {
namespace {

// The z-buffer shows the target when the surface drawn at its pixel is this close to the centre's
// depth: the disc is flat, so within one pixel the depth changes by far less; an occluder (wall,
// block edge) is centimetres or more in front.
constexpr double kOcclusionToleranceM = 0.005;
constexpr double kOcclusionToleranceRelative = 0.002;
// Sizes on the target (docs/synth.md "face"), in units of its radius R.
constexpr double kDotRadius = 0.35;       // white centre dot
constexpr double kWindowRadius = 0.5;     // inside the black ring (0.35 R .. 0.65 R)
constexpr double kMinDotRadiusPx = 1.5;   // smaller dots are not detected
constexpr int kCentroidIterations = 3;
constexpr double kMinContrast = 40.0;     // grey levels between the dot and the ring

// Smallest projected radius of the target in pixels (directions in its plane), 0 if not visible.
double ProjectedRadiusPx(const FaceScene& scene, const geometry::Camera& camera,
                         const FaceShot& shot, const ControlPoint& cp,
                         const Eigen::Vector2d& centre_px) {
  double radius = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 8; ++k) {
    const double angle = k * M_PI / 4;
    const Eigen::Vector3d p = cp.center + cp.radius_m * (std::cos(angle) * scene.frame.r +
                                                         std::sin(angle) * scene.frame.u);
    const auto px = geometry::ProjectPoint(camera, shot.cam_from_world, p);
    if (!px) return 0.0;
    radius = std::min(radius, (*px - centre_px).norm());
  }
  return radius;
}

}  // namespace

std::vector<MarkerObservation> ObserveMarkers(const FaceScene& scene,
                                              const geometry::Camera& camera,
                                              const FaceShot& shot,
                                              const VisibilityBuffer& visibility) {
  std::vector<MarkerObservation> out;
  const auto* region_field = scene.mesh.FindFaceField("region");
  const Eigen::Vector3d centre_of_camera = geometry::CameraCenterInWorld(shot.cam_from_world);
  for (const ControlPoint& cp : scene.control_points) {
    if (cp.normal.dot(centre_of_camera - cp.center) <= 0.0) continue;  // seen from behind
    const Eigen::Vector3d in_cam = shot.cam_from_world * cp.center;
    if (in_cam.z() <= 0.0) continue;
    const Eigen::Vector2d px =
        camera.ImgFromCam(Eigen::Vector2d(in_cam.x() / in_cam.z(), in_cam.y() / in_cam.z()));
    if (!(px.x() >= 0.0 && px.y() >= 0.0 && px.x() < camera.width && px.y() < camera.height)) {
      continue;
    }
    const int x = std::min(camera.width - 1, static_cast<int>(px.x()));
    const int y = std::min(camera.height - 1, static_cast<int>(px.y()));
    const std::size_t i = visibility.Index(x, y);
    const std::int32_t t = visibility.triangle[i];
    if (t < 0) continue;
    if (region_field && static_cast<int>(region_field->values[static_cast<std::size_t>(t)]) !=
                            kRegionFace) {
      continue;
    }
    const double tolerance =
        kOcclusionToleranceM + kOcclusionToleranceRelative * in_cam.z();
    if (std::abs(static_cast<double>(visibility.depth[i]) - in_cam.z()) > tolerance) continue;
    out.push_back({cp.id, px});
  }
  return out;
}

std::vector<MarkerObservation> DetectMarkers(const FaceScene& scene,
                                             const geometry::Camera& camera,
                                             const FaceShot& shot, const RgbImage& image,
                                             const std::vector<MarkerObservation>& truth) {
  std::vector<MarkerObservation> out;
  const auto grey = [&](int x, int y) {
    const std::size_t i = (static_cast<std::size_t>(y) * image.width + x) * 3;
    return (image.rgb[i] + image.rgb[i + 1] + image.rgb[i + 2]) / 3.0;
  };
  for (const MarkerObservation& seen : truth) {
    const ControlPoint* cp = nullptr;
    for (const ControlPoint& c : scene.control_points) {
      if (c.id == seen.id) cp = &c;
    }
    if (!cp || !cp->modules.empty()) continue;  // a printed ArUco square has no centre dot
    const double radius_px = ProjectedRadiusPx(scene, camera, shot, *cp, seen.pixel);
    if (kDotRadius * radius_px < kMinDotRadiusPx) continue;
    const double window = kWindowRadius * radius_px;
    Eigen::Vector2d centre = seen.pixel;
    bool ok = true;
    for (int iteration = 0; iteration < kCentroidIterations && ok; ++iteration) {
      const int x0 = static_cast<int>(std::floor(centre.x() - window));
      const int x1 = static_cast<int>(std::ceil(centre.x() + window));
      const int y0 = static_cast<int>(std::floor(centre.y() - window));
      const int y1 = static_cast<int>(std::ceil(centre.y() + window));
      if (x0 < 0 || y0 < 0 || x1 >= image.width || y1 >= image.height) {
        ok = false;
        break;
      }
      // Threshold halfway between the darkest and brightest pixel of the window.
      double lo = 255.0, hi = 0.0;
      for (int y = y0; y <= y1; ++y) {
        for (int x = x0; x <= x1; ++x) {
          const double dx = x + 0.5 - centre.x(), dy = y + 0.5 - centre.y();
          if (dx * dx + dy * dy > window * window) continue;
          lo = std::min(lo, grey(x, y));
          hi = std::max(hi, grey(x, y));
        }
      }
      if (hi - lo < kMinContrast) {
        ok = false;
        break;
      }
      const double threshold = 0.5 * (lo + hi);
      double sum = 0.0, sx = 0.0, sy = 0.0;
      for (int y = y0; y <= y1; ++y) {
        for (int x = x0; x <= x1; ++x) {
          const double dx = x + 0.5 - centre.x(), dy = y + 0.5 - centre.y();
          if (dx * dx + dy * dy > window * window) continue;
          const double w = std::max(0.0, grey(x, y) - threshold);
          sum += w;
          sx += w * (x + 0.5);
          sy += w * (y + 0.5);
        }
      }
      if (!(sum > 0.0)) {
        ok = false;
        break;
      }
      centre = Eigen::Vector2d(sx / sum, sy / sum);
    }
    if (ok) out.push_back({seen.id, centre});
  }
  return out;
}

}  // namespace tk::synth
