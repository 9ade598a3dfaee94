#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "face_model.hpp"
#include "noise.hpp"
#include "tk/core/error.hpp"
#include "tk/core/parallel.hpp"
#include "tk/core/random.hpp"
#include "tk/synth/face.hpp"

namespace tk::synth {
namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr double kNearM = 0.05;           // vertices nearer than this to the camera are dropped
constexpr double kFieldMargin = 1.25;     // project vertices out to 1.25x the image corners' ray
constexpr std::uint64_t kTextureStream = 0x524f434bULL;  // "ROCK"

using Vec3 = Eigen::Vector3d;

// Colour multipliers of iron-stained / weathered joint facets, per set.
const Vec3 kSetTint[4] = {Vec3(1.10, 0.95, 0.78), Vec3(0.92, 0.95, 1.0), Vec3(1.06, 1.0, 0.86),
                          Vec3(0.97, 0.9, 0.85)};

struct Texture {
  const FaceScene& scene;
  const detail::FaceModel& model;
  std::uint64_t seed;

  // Multi-octave solid noise, band-limited to the footprint (metres per pixel).
  double Fbm(const Vec3& p, double footprint, double longest, int max_octaves, double gain,
             std::uint64_t stream) const {
    double sum = 0.0, amplitude = 1.0, wavelength = longest;
    for (int i = 0; i < max_octaves && wavelength >= 2.0 * footprint; ++i) {
      const double w = noise::SmoothStep(2.0 * footprint, 4.0 * footprint, wavelength);
      const double f = 1.0 / wavelength;
      sum += w * amplitude *
             noise::Gradient3(noise::Hash(seed, stream, i), p.x() * f + 0.31 * i,
                              p.y() * f - 0.17 * i, p.z() * f + 0.53 * i);
      amplitude *= gain;
      wavelength *= 0.5;
    }
    return sum;
  }

  // Mineral grains on a cubic lattice of `cell` metres: returns the albedo multiplier.
  double Speckle(const Vec3& p, double footprint, double cell, double share,
                 std::uint64_t stream) const {
    if (footprint > cell) return 1.0;
    const double fx = std::floor(p.x() / cell), fy = std::floor(p.y() / cell),
                 fz = std::floor(p.z() / cell);
    const std::uint64_t h = noise::Hash(noise::Hash(seed, stream), static_cast<std::int64_t>(fx),
                                        static_cast<std::int64_t>(fy),
                                        static_cast<std::int64_t>(fz));
    if (noise::Unit(h) >= share) return 1.0;
    const double radius = cell * (0.15 + 0.2 * noise::Unit(noise::Mix(h + 1)));
    const double span = 1.0 - 2.0 * radius / cell;
    const Vec3 centre((fx + radius / cell + span * noise::Unit(noise::Mix(h + 2))) * cell,
                      (fy + radius / cell + span * noise::Unit(noise::Mix(h + 3))) * cell,
                      (fz + radius / cell + span * noise::Unit(noise::Mix(h + 4))) * cell);
    const double d = (p - centre).norm();
    const double cover = 1.0 - noise::SmoothStep(radius - 0.5 * footprint,
                                                 radius + 0.5 * footprint, d);
    const double fade = noise::SmoothStep(cell, 0.4 * cell, footprint);
    const double tone = noise::Unit(noise::Mix(h + 5)) < 0.6 ? 0.35 : 1.55;
    return 1.0 + cover * fade * (tone - 1.0);
  }

  // A printed ArUco target at (da, dh) from its centre (along r, u): the pixel's footprint as a
  // square box of `footprint` metres, its coverage of each module and of the white margin
  // integrated exactly (the marker's edges are sharp, the pixel averages them), the rock showing
  // where the box leaves the sheet.
  static Vec3 PrintedMarker(const ControlPoint& cp, double da, double dh, double footprint,
                            const Vec3& rock) {
    const int n = cp.modules_per_side;
    // Module coordinates: x along r, y down along -u, the marker spanning [0, n]^2, the sheet
    // [-1, n + 1]^2.
    const double half = 0.5 * std::max(footprint, 1e-9) / cp.module_m;
    const double x = da / cp.module_m + 0.5 * n, y = 0.5 * n - dh / cp.module_m;
    const double x0 = x - half, x1 = x + half, y0 = y - half, y1 = y + half;
    const auto overlap = [](double a0, double a1, double b0, double b1) {
      return std::max(0.0, std::min(a1, b1) - std::max(a0, b0));
    };
    const double area = 4.0 * half * half;
    const double sheet = overlap(x0, x1, -1.0, n + 1.0) * overlap(y0, y1, -1.0, n + 1.0) / area;
    if (sheet <= 0.0) return rock;
    // White share: the sheet minus the black modules under the box.
    double black = 0.0;
    const int c0 = std::max(0, static_cast<int>(std::floor(x0)));
    const int c1 = std::min(n - 1, static_cast<int>(std::floor(x1)));
    const int r0 = std::max(0, static_cast<int>(std::floor(y0)));
    const int r1 = std::min(n - 1, static_cast<int>(std::floor(y1)));
    for (int r = r0; r <= r1; ++r) {
      const double wy = overlap(y0, y1, r, r + 1.0);
      for (int c = c0; c <= c1; ++c) {
        if (cp.modules[static_cast<std::size_t>(r) * n + c] == 0) {
          black += wy * overlap(x0, x1, c, c + 1.0);
        }
      }
    }
    const double white = sheet - black / area;
    const double value = 0.03 * sheet + 0.8 * white;  // the coded targets' black and white
    return (1.0 - sheet) * rock + Vec3(value, value, value);
  }

  Vec3 Albedo(const Vec3& p, int set_id, int region, float open_weight, double footprint) const {
    // Colour of the block behind the surface (3 mm inside the rock).
    const std::uint64_t block = model.CellHash(model.Cell(p + 0.003 * scene.frame.t));
    const double brightness = 0.8 + 0.4 * noise::Unit(noise::Mix(block + 11));
    Vec3 colour = Vec3(0.30, 0.29, 0.27) * brightness;
    colour.x() *= 0.95 + 0.1 * noise::Unit(noise::Mix(block + 12));
    colour.z() *= 0.93 + 0.14 * noise::Unit(noise::Mix(block + 13));
    if (region == kRegionFloor) colour = Vec3(0.17, 0.15, 0.12) * (0.9 + 0.2 * brightness);
    if (set_id > 0) colour = colour.cwiseProduct(kSetTint[(set_id - 1) % 4]);
    // Mottling and grain texture.
    const double fbm = Fbm(p, footprint, 0.5, 12, 0.68, 1);
    colour *= std::clamp(1.0 + 0.55 * fbm, 0.3, 1.8);
    const double stain = Fbm(p, footprint, 0.25, 3, 0.5, 2);
    colour.x() *= 1.0 + 0.12 * stain;
    colour.z() *= 1.0 - 0.12 * stain;
    colour *= Speckle(p, footprint, 0.008, 0.35, 3);
    colour *= Speckle(p, footprint, 0.025, 0.25, 4);
    // Dark traces of the open joints.
    if (region == kRegionFace || region == kRegionWall) {
      const double width = 0.003 + 1.2 * footprint;
      for (int k = 0; k < model.num_sets(); ++k) {
        if (set_id == k + 1) continue;  // on a facet of this set: the facet itself, no crack
        const double c = model.PlaneCoordinate(k, p);
        const double plane = std::round(c);
        const double d = std::abs(c - plane) * scene.sets[k].spec.spacing_m;
        if (d >= width) continue;
        if (open_weight <= 0.f && !scene.JointOpen(k, static_cast<std::int64_t>(plane), p)) {
          continue;
        }
        colour *= 0.25 + 0.75 * noise::SmoothStep(0.35 * width, width, d);
      }
    }
    // Targets on the face: printed ArUco squares, or coded circular targets (black disc, white
    // centre dot, 8-sector white code).
    if (region == kRegionFace) {
      const double a = p.dot(scene.frame.r), h = p.dot(scene.frame.u);
      for (const ControlPoint& cp : scene.control_points) {
        const double da = a - cp.center.dot(scene.frame.r), dh = h - cp.center.dot(scene.frame.u);
        const double R = cp.radius_m, rho = std::hypot(da, dh);
        if (rho >= 1.3 * R) continue;
        if (!cp.modules.empty()) {
          colour = PrintedMarker(cp, da, dh, footprint, colour);
          break;
        }
        const double edge = 0.5 * footprint;
        auto inside = [&](double radius) { return 1.0 - noise::SmoothStep(radius - edge,
                                                                         radius + edge, rho); };
        double white = inside(0.35 * R);
        double angle = std::atan2(dh, da);
        if (angle < 0) angle += 2 * M_PI;
        const int sector = std::min(7, static_cast<int>(angle / (M_PI / 4)));
        const unsigned code = 0x80u | static_cast<unsigned>(cp.id * 37 % 127);
        if ((code >> sector) & 1u) white += (inside(R) - inside(0.65 * R));
        const double disc = inside(1.25 * R);
        const double value = 0.03 + 0.8 * std::clamp(white, 0.0, 1.0);
        colour = (1.0 - disc) * colour + disc * Vec3(value, value, value);
        break;
      }
    }
    return colour;
  }
};

}  // namespace

bool FaceCaptureOptions::Check(std::string* why) const {
  auto fail = [&](const std::string& message) {
    if (why) *why = message;
    return false;
  };
  if (width_px < 64 || width_px > 8192) return fail("--width-px must be in [64, 8192]");
  if (height_px != 0 && (height_px < 64 || height_px > 8192)) {
    return fail("--height-px must be 0 (auto) or in [64, 8192]");
  }
  if (!(hfov_deg >= 20 && hfov_deg <= 120)) return fail("--hfov-deg must be in [20, 120]");
  for (double k : {k1, k2, p1, p2}) {
    if (!std::isfinite(k) || std::abs(k) > 1) return fail("distortion coefficients beyond 1");
  }
  if (stations < 1 || stations > 10) return fail("--stations must be in [1, 10]");
  if (!(station_spacing_m >= 0.2 && station_spacing_m <= 10)) {
    return fail("--station-spacing-m must be in [0.2, 10]");
  }
  if (cols < 1 || cols > 10 || rows < 1 || rows > 10) return fail("--cols/--rows in [1, 10]");
  if (!(overlap >= 0 && overlap <= 0.9)) return fail("--overlap must be in [0, 0.9]");
  if (!(jitter_deg >= 0 && jitter_deg <= 10)) return fail("--jitter-deg must be in [0, 10]");
  if (!(jitter_m >= 0 && jitter_m <= 1)) return fail("--jitter-m must be in [0, 1]");
  if (!(convergent_deg >= 0 && convergent_deg <= 30)) {
    return fail("--convergent-deg must be in [0, 30]");
  }
  if (!(light_offset_m >= 0 && light_offset_m <= 3)) return fail("--light-offset-m in [0, 3]");
  if (!(ambient >= 0 && ambient <= 1)) return fail("--ambient must be in [0, 1]");
  if (!(haze_per_m >= 0 && haze_per_m <= 1)) return fail("--haze-per-m must be in [0, 1]");
  if (!(vignetting >= 0 && vignetting <= 0.9)) return fail("--vignetting must be in [0, 0.9]");
  if (!(noise_dn >= 0 && noise_dn <= 50)) return fail("--noise-dn must be in [0, 50]");
  if (!(exposure > 0 && exposure <= 10)) return fail("--exposure must be in (0, 10]");
  if (jpeg_quality < 1 || jpeg_quality > 100) return fail("--jpeg-quality must be in [1, 100]");
  if (format != "jpg" && format != "png") return fail("--format must be jpg or png");
  return true;
}

FaceCapturePlan PlanFaceCapture(const FaceSceneOptions& scene, const FaceCaptureOptions& capture,
                                std::uint64_t seed) {
  std::string why;
  if (!capture.Check(&why)) throw UsageError(why);
  FaceCapturePlan plan;
  const int W = capture.width_px;
  const int H = capture.height_px > 0 ? capture.height_px : (2 * W / 3);
  const double f = 0.5 * W / std::tan(0.5 * capture.hfov_deg * kDeg);
  plan.camera = geometry::Camera::Create(geometry::CameraModel::kOpenCV, f, W, H);
  // A principal point slightly off centre and a little anisotropy, as a real camera has.
  plan.camera.params = {f, f * 1.0005, 0.5 * W + 0.0021 * W, 0.5 * H - 0.0017 * H,
                        capture.k1, capture.k2, capture.p1, capture.p2};
  plan.camera.Validate("synth face camera");
  const double aspect = static_cast<double>(W) / H;
  const double o = capture.overlap;
  const double w_from_width = scene.width_m / (1.0 + (capture.cols - 1) * (1.0 - o));
  const double w_from_height =
      scene.height_m / (1.0 + (capture.rows - 1) * (1.0 - o)) * aspect;
  const double w0 = std::max(w_from_width, w_from_height);
  const double h0 = w0 / aspect;
  const double d0 = w0 * plan.camera.FocalLengthX() / W;
  plan.footprint_width_m = w0;
  plan.footprint_height_m = h0;
  auto centres = [](int n, double span, double footprint, double lo) {
    std::vector<double> c;
    for (int i = 0; i < n; ++i) {
      c.push_back(n == 1 || footprint >= span
                      ? lo + 0.5 * span
                      : lo + 0.5 * footprint + i * (span - footprint) / (n - 1));
    }
    return c;
  };
  const std::vector<double> a_c = centres(capture.cols, scene.width_m, w0, -0.5 * scene.width_m);
  const std::vector<double> h_c = centres(capture.rows, scene.height_m, h0, 0.0);
  plan.overlap_horizontal = capture.cols > 1 ? 1.0 - (a_c[1] - a_c[0]) / w0 : 1.0;
  plan.overlap_vertical = capture.rows > 1 ? 1.0 - (h_c[1] - h_c[0]) / h0 : 1.0;

  const double az = scene.axis_azimuth_deg * kDeg;
  const Vec3 t(std::sin(az), std::cos(az), 0.0), r(std::cos(az), -std::sin(az), 0.0), u(0, 0, 1);
  Eigen::Matrix3d cam_from_tunnel;  // rows: camera x = r, camera y = -u (down), camera z = t
  cam_from_tunnel.row(0) = r.transpose();
  cam_from_tunnel.row(1) = -u.transpose();
  cam_from_tunnel.row(2) = t.transpose();
  double a_mid = 0.0, h_mid = 0.0;  // the centre of a station's grid
  for (double a : a_c) a_mid += a / static_cast<double>(a_c.size());
  for (double h : h_c) h_mid += h / static_cast<double>(h_c.size());
  tk::core::Rng rng = tk::core::Rng::ForStream(seed, 0x43414d53ULL);  // "CAMS"
  for (int s = 0; s < capture.stations; ++s) {
    const double d = d0 + s * capture.station_spacing_m;
    int n = 0;
    for (int row = 0; row < capture.rows; ++row) {
      for (int c = 0; c < capture.cols; ++c) {
        // Serpentine order: neighbours in the list are neighbours on the face.
        const int col = row % 2 == 0 ? c : capture.cols - 1 - c;
        FaceShot shot;
        shot.station = s + 1;
        shot.row = row;
        shot.col = col;
        shot.distance_m = d;
        char name[32];
        std::snprintf(name, sizeof(name), "s%d_%02d.%s", s + 1, ++n, capture.format.c_str());
        shot.name = name;
        const double j = capture.jitter_deg * kDeg;
        const Eigen::Matrix3d jitter =
            (Eigen::AngleAxisd(rng.Uniform(-j, j), Vec3::UnitX()) *
             Eigen::AngleAxisd(rng.Uniform(-j, j), Vec3::UnitY()) *
             Eigen::AngleAxisd(rng.Uniform(-j, j), Vec3::UnitZ()))
                .toRotationMatrix();
        Eigen::Matrix3d R = jitter * cam_from_tunnel;
        const Vec3 centre = a_c[col] * r - d * t + h_c[row] * u +
                            capture.jitter_m * Vec3(rng.Uniform(-1, 1), rng.Uniform(-1, 1),
                                                    rng.Uniform(-1, 1));
        const Vec3 offset = (a_c[col] - a_mid) * r + (h_c[row] - h_mid) * u;
        if (capture.convergent_deg > 0 && offset.norm() > 1e-9) {
          // Turn the view direction t toward the grid's centre: the world rotation about
          // t x -offset. The camera stays put (a step outward would put it near the walls).
          const Eigen::Matrix3d turn =
              Eigen::AngleAxisd(capture.convergent_deg * kDeg, t.cross(-offset).normalized())
                  .toRotationMatrix();
          R = jitter * cam_from_tunnel * turn.transpose();
        }
        shot.cam_from_world = geometry::Rigid3d(Eigen::Quaterniond(R), -(R * centre));
        plan.shots.push_back(shot);
      }
    }
    plan.farthest_m = d;
  }
  return plan;
}

RgbImage RenderFaceImage(const FaceScene& scene, const geometry::Camera& camera,
                         const FaceShot& shot, const FaceCaptureOptions& options,
                         std::uint64_t image_index, VisibilityBuffer* visibility) {
  const int W = camera.width, H = camera.height;
  const auto& mesh = scene.mesh;
  const auto& positions = mesh.vertices.positions;
  // The valid field of the lens: a little beyond the rays of the image corners.
  double field = 0.0;
  for (const Eigen::Vector2d& px : {Eigen::Vector2d(0, 0), Eigen::Vector2d(W, 0),
                                    Eigen::Vector2d(0, H), Eigen::Vector2d(W, H)}) {
    field = std::max(field, camera.CamFromImg(px).norm());
  }
  field *= kFieldMargin;
  std::vector<ProjectedVertex> projected(positions.size());
  const geometry::Rigid3d& cam_from_world = shot.cam_from_world;
  tk::core::ParallelFor(0, static_cast<std::int64_t>(positions.size()), [&](std::int64_t v) {
    const Vec3 pc = cam_from_world * positions[v];
    ProjectedVertex& out = projected[v];
    if (pc.z() < kNearM) return;
    const Eigen::Vector2d n(pc.x() / pc.z(), pc.y() / pc.z());
    if (n.norm() > field) return;
    const Eigen::Vector2d px = camera.ImgFromCam(n);
    out = {px.x(), px.y(), pc.z(), true};
  });
  VisibilityBuffer vis = Rasterize(projected, mesh.faces, W, H);

  const detail::FaceModel model(scene);
  const Texture texture{scene, model, tk::core::Rng::ForStream(scene.options.seed,
                                                               kTextureStream).Bits()};
  const auto* set_field = mesh.FindFaceField("set_id");
  const auto* region_field = mesh.FindFaceField("region");
  const Vec3 camera_centre = geometry::CameraCenterInWorld(cam_from_world);
  const Vec3 lamp = camera_centre + options.light_offset_m * scene.frame.u;
  const double power = shot.distance_m * shot.distance_m;  // about 1 on the face: auto exposure
  const double focal = camera.MeanFocalLength();
  const double cx = camera.PrincipalPointX(), cy = camera.PrincipalPointY();
  const double corner2 = std::max(cx * cx, (W - cx) * (W - cx)) +
                         std::max(cy * cy, (H - cy) * (H - cy));
  std::vector<float> linear(static_cast<std::size_t>(W) * H * 3, 0.f);
  tk::core::ParallelFor(0, H, [&](std::int64_t y) {
    for (int x = 0; x < W; ++x) {
      const std::size_t i = vis.Index(x, static_cast<int>(y));
      const std::int32_t t = vis.triangle[i];
      if (t < 0) continue;
      const Eigen::Vector3i& tri = mesh.faces[t];
      const double w1 = vis.w1[i], w2 = vis.w2[i], w0 = 1.0 - w1 - w2;
      const Vec3 p = w0 * positions[tri[0]] + w1 * positions[tri[1]] + w2 * positions[tri[2]];
      const int set_id = static_cast<int>(set_field->values[t]);
      const int region = static_cast<int>(region_field->values[t]);
      Vec3 n;
      if (set_id > 0) {
        n = (positions[tri[1]] - positions[tri[0]]).cross(positions[tri[2]] - positions[tri[0]]);
      } else {
        const auto& nv = mesh.vertices.normals;
        n = (w0 * nv[tri[0]] + w1 * nv[tri[1]] + w2 * nv[tri[2]]).cast<double>();
      }
      n.normalize();
      float open = 0.f;
      if (tri[0] < static_cast<int>(scene.vertex_open.size()) &&
          tri[1] < static_cast<int>(scene.vertex_open.size()) &&
          tri[2] < static_cast<int>(scene.vertex_open.size())) {
        open = scene.vertex_open[tri[0]] + scene.vertex_open[tri[1]] + scene.vertex_open[tri[2]];
      }
      const double depth = vis.depth[i];
      const double footprint = depth / focal;
      const Vec3 albedo = texture.Albedo(p, set_id, region, open, footprint);
      const Vec3 to_lamp = lamp - p;
      const double dist2 = to_lamp.squaredNorm();
      const double lambert = std::max(0.0, n.dot(to_lamp) / std::sqrt(dist2));
      Vec3 c = albedo * (options.ambient + power * lambert / dist2);
      const double range = (p - camera_centre).norm();
      if (options.haze_per_m > 0) {
        const double transmit = std::exp(-options.haze_per_m * range);
        c = c * transmit + Vec3(0.09, 0.085, 0.08) * (1.0 - transmit);
      }
      const double rx = x + 0.5 - cx, ry = y + 0.5 - cy;
      c *= 1.0 - options.vignetting * (rx * rx + ry * ry) / corner2;
      for (int ch = 0; ch < 3; ++ch) linear[i * 3 + ch] = static_cast<float>(c[ch]);
    }
  });
  RgbImage image;
  image.width = W;
  image.height = H;
  image.rgb.resize(static_cast<std::size_t>(W) * H * 3);
  tk::core::Rng rng = tk::core::Rng::ForStream(scene.options.seed, image_index);
  for (std::size_t i = 0; i < linear.size(); ++i) {
    const double v = std::pow(std::max(0.0, options.exposure * linear[i]), 1.0 / 2.2) * 255.0 +
                     (options.noise_dn > 0 ? rng.Normal(0.0, options.noise_dn) : 0.0);
    image.rgb[i] = static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L));
  }
  if (visibility) *visibility = std::move(vis);
  return image;
}

}  // namespace tk::synth
