#include "tk/fusion/orthoview.hpp"

#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "tk/core/atomic_file.hpp"
#include "tk/core/error.hpp"
#include "tk/core/parallel.hpp"
#include "tk/fusion/rig.hpp"
#include "tk/io/photo_image.hpp"

namespace tk::fusion {
namespace {

Eigen::Vector2d Vec2(const nlohmann::json& j) { return {j.at(0).get<double>(), j.at(1).get<double>()}; }

}  // namespace

bool OrthoviewOptions::Check(std::string* why) const {
  if (!(pixels_per_metre > 0.5 && pixels_per_metre <= 2000.0)) {
    if (why) *why = "pixels per metre must be in (0.5, 2000]";
    return false;
  }
  if (max_side_px < 16) {
    if (why) *why = "max side must be at least 16 px";
    return false;
  }
  return true;
}

nlohmann::json RunOrthoview(const OrthoviewInputs& in, const OrthoviewOptions& options,
                            const std::filesystem::path& output_dir, core::Progress& progress) {
  std::string why;
  if (!options.Check(&why)) throw UsageError(why);
  const geometry::Camera camera = ReadCamera(in.intrinsics);
  const cv::Mat image = io::ReadPhoto(in.image, io::PhotoChannels::kBgr);  // as calibrate saw it
  CheckImageSize(camera, image.cols, image.rows, in.image, in.intrinsics);
  const nlohmann::json seg = ReadJsonFile(in.segment);
  std::array<Eigen::Vector2d, 4> p, q;
  double xl = 0, xr = 0, zf = 0, zr = 0, yf = 0, yn = 0;
  try {
    const auto& size = seg.at("image_size");
    if (size.at(0).get<int>() != camera.width || size.at(1).get<int>() != camera.height) {
      throw Error(in.segment.string() + ": split for a " + std::to_string(size.at(0).get<int>()) + "x" +
                  std::to_string(size.at(1).get<int>()) + " image, but the calibration is " +
                  std::to_string(camera.width) + "x" + std::to_string(camera.height));
    }
    for (int i = 0; i < 4; ++i) {
      p[i] = Vec2(seg.at("inner_corners").at(i).at("normalized"));
      q[i] = Vec2(seg.at("outer_corners").at(i).at("normalized"));
    }
    const auto& pl = seg.at("planes");
    xl = pl.at("x_left_m");
    xr = pl.at("x_right_m");
    zf = pl.at("z_floor_m");
    zr = pl.at("z_roof_m");
    yf = pl.at("y_face_m");
    yn = pl.at("y_near_m");
  } catch (const nlohmann::json::exception& e) {
    throw Error(in.segment.string() + ": not a `fuse segment` result (" + e.what() + ")");
  }
  const double w = xr - xl, h = zr - zf, d = yf - yn;
  if (!(w > 0 && h > 0 && d > 0)) throw Error(in.segment.string() + ": the roadway dimensions are not positive");
  const double fx = camera.FocalLengthX(), fy = camera.FocalLengthY();
  const double cx = camera.PrincipalPointX(), cy = camera.PrincipalPointY();
  auto ideal = [&](const Eigen::Vector2d& n) { return Eigen::Vector2d(fx * n.x() + cx, fy * n.y() + cy); };
  struct View {
    const char* name;
    std::array<Eigen::Vector2d, 4> src;
    double u_m, v_m;
    std::array<Eigen::Vector3d, 4> corners;
  };
  const std::vector<View> views = {
      {"face", {p[0], p[1], p[2], p[3]}, w, h, {{{xl, yf, zr}, {xr, yf, zr}, {xr, yf, zf}, {xl, yf, zf}}}},
      {"roof", {p[0], p[1], q[1], q[0]}, w, d, {{{xl, yf, zr}, {xr, yf, zr}, {xr, yn, zr}, {xl, yn, zr}}}},
      {"floor", {p[3], p[2], q[2], q[3]}, w, d, {{{xl, yf, zf}, {xr, yf, zf}, {xr, yn, zf}, {xl, yn, zf}}}},
      {"left", {q[0], p[0], p[3], q[3]}, d, h, {{{xl, yn, zr}, {xl, yf, zr}, {xl, yf, zf}, {xl, yn, zf}}}},
      {"right", {p[1], q[1], q[2], p[2]}, d, h, {{{xr, yf, zr}, {xr, yn, zr}, {xr, yn, zf}, {xr, yf, zf}}}},
  };
  core::AtomicDirectory dir(output_dir);
  nlohmann::json doc;
  doc["schema_version"] = 1;
  doc["pixels_per_metre"] = options.pixels_per_metre;
  doc["dimensions"] = {{"depth_d_m", d}, {"width_w_m", w}, {"height_h_m", h}};
  doc["planes"] = seg["planes"];
  doc["corner_order"] = "image corners (0,0), (W,0), (W,H), (0,H): top-left, top-right, bottom-right, bottom-left";
  doc["views"] = nlohmann::json::object();
  progress.Start("orthographic views", views.size());
  for (const auto& v : views) {
    const int wpx = static_cast<int>(std::lround(v.u_m * options.pixels_per_metre));
    const int hpx = static_cast<int>(std::lround(v.v_m * options.pixels_per_metre));
    if (wpx < 2 || hpx < 2 || wpx > options.max_side_px || hpx > options.max_side_px) {
      throw Error(std::string("the ") + v.name + " view would be " + std::to_string(wpx) + "x" +
                  std::to_string(hpx) + " px: choose --ppm so that each side is in [2, " +
                  std::to_string(options.max_side_px) + "]");
    }
    std::vector<Eigen::Vector2d> from, to = {{0, 0}, {wpx, 0}, {wpx, hpx}, {0, hpx}};
    for (const auto& s : v.src) from.push_back(ideal(s));
    const Eigen::Matrix3d hm = HomographyDlt(from, to);
    const Eigen::Matrix3d inv = hm.inverse();
    cv::Mat map_x(hpx, wpx, CV_32FC1), map_y(hpx, wpx, CV_32FC1);
    core::ParallelFor(0, hpx, [&](std::int64_t y) {
      for (int x = 0; x < wpx; ++x) {
        const Eigen::Vector2d src = ApplyHomography(inv, Eigen::Vector2d(x + 0.5, static_cast<double>(y) + 0.5));
        const Eigen::Vector2d n((src.x() - cx) / fx, (src.y() - cy) / fy);
        const Eigen::Vector2d px = camera.ImgFromCam(n);
        map_x.at<float>(static_cast<int>(y), x) = static_cast<float>(px.x() - 0.5);
        map_y.at<float>(static_cast<int>(y), x) = static_cast<float>(px.y() - 0.5);
      }
    });
    cv::Mat out;
    cv::remap(image, out, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0, 0, 0));
    const std::string file = std::string(v.name) + ".png";
    if (!cv::imwrite((dir.path() / file).string(), out)) throw Error("cannot write " + (output_dir / file).string());
    nlohmann::json j;
    j["file"] = file;
    j["size_px"] = {wpx, hpx};
    j["size_m"] = {v.u_m, v.v_m};
    j["homography_ideal_to_view"] = {{hm(0, 0), hm(0, 1), hm(0, 2)}, {hm(1, 0), hm(1, 1), hm(1, 2)}, {hm(2, 0), hm(2, 1), hm(2, 2)}};
    j["source_corners_ideal_px"] = nlohmann::json::array();
    for (const auto& s : from) j["source_corners_ideal_px"].push_back({s.x(), s.y()});
    j["corners_roadway_m"] = nlohmann::json::array();
    for (const auto& c : v.corners) j["corners_roadway_m"].push_back({c.x(), c.y(), c.z()});
    doc["views"][v.name] = j;
    progress.Advance();
  }
  progress.Finish();
  core::WriteFileAtomically(dir.path() / "orthoview.json", [&](std::ostream& o) { o << doc.dump(2) << '\n'; });
  dir.Commit();
  return doc;
}

}  // namespace tk::fusion
