// The densify run: model and images in, views at the working level, PatchMatch, fusion. The one
// translation unit of tk_mvs that includes OpenCV (decoding, undistortion, resizing).
#include "tk/mvs/densify.hpp"

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>

#include "tk/core/error.hpp"
#include "tk/core/parallel.hpp"
#include "tk/core/timing.hpp"
#include "tk/io/colmap_model.hpp"
#include "tk/io/photo_image.hpp"

namespace tk::mvs {

bool DensifyOptions::Check(std::string* why) const {
  if (level < 0 || level > 6) {
    *why = "--level must be between 0 and 6";
    return false;
  }
  if (max_sources < 1 || max_sources > 16) {
    *why = "--max-sources must be between 1 and 16";
    return false;
  }
  if (!(min_source_angle_deg >= 0) || !(source_angle_deg > 0) || min_shared_points < 1) {
    *why = "source-view angles must be positive and --min-shared-points at least 1";
    return false;
  }
  return patch_match.Check(why) && fusion.Check(why);
}

double PeakRssMb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;
}

namespace {

double CpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

// The image undistorted to the pinhole camera with the same focal lengths and principal point,
// then shrunk by 2^level. The view gets the working camera.
View LoadView(const std::filesystem::path& path, const geometry::Camera& camera,
              const geometry::Rigid3d& cam_from_world, int level) {
  // Decoded as match decoded it (stored pixel order, 8 bit), so the camera fits the pixels.
  cv::Mat img = io::ReadPhoto(path, io::PhotoChannels::kBgr);
  if (img.cols != camera.width || img.rows != camera.height) {
    throw Error("image " + path.string() + " is " + std::to_string(img.cols) + " x " +
                std::to_string(img.rows) + " px but its camera is " + std::to_string(camera.width) +
                " x " + std::to_string(camera.height));
  }
  const double fx = camera.FocalLengthX(), fy = camera.FocalLengthY();
  const double cx = camera.PrincipalPointX(), cy = camera.PrincipalPointY();
  if (camera.HasDistortion()) {
    cv::Mat map_x(img.rows, img.cols, CV_32FC1), map_y(img.rows, img.cols, CV_32FC1);
    for (int y = 0; y < img.rows; ++y) {
      float* mx = map_x.ptr<float>(y);
      float* my = map_y.ptr<float>(y);
      for (int x = 0; x < img.cols; ++x) {
        const Eigen::Vector2d normalized((x + 0.5 - cx) / fx, (y + 0.5 - cy) / fy);
        const Eigen::Vector2d distorted = camera.ImgFromCam(normalized);
        mx[x] = static_cast<float>(distorted.x() - 0.5);  // OpenCV pixel convention
        my[x] = static_cast<float>(distorted.y() - 0.5);
      }
    }
    cv::Mat undistorted;
    cv::remap(img, undistorted, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
    img = undistorted;
  }
  View v;
  v.width = std::max(1, camera.width >> level);
  v.height = std::max(1, camera.height >> level);
  const double sx = static_cast<double>(v.width) / camera.width;
  const double sy = static_cast<double>(v.height) / camera.height;
  if (level > 0) {
    cv::Mat small;
    cv::resize(img, small, cv::Size(v.width, v.height), 0, 0, cv::INTER_AREA);
    img = small;
  }
  v.fx = fx * sx;
  v.fy = fy * sy;
  v.cx = cx * sx;
  v.cy = cy * sy;
  v.cam_from_world = cam_from_world;
  const std::size_t n = static_cast<std::size_t>(v.width) * v.height;
  v.gray.resize(n);
  v.rgb.resize(3 * n);
  for (int y = 0; y < v.height; ++y) {
    const cv::Vec3b* row = img.ptr<cv::Vec3b>(y);
    for (int x = 0; x < v.width; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * v.width + x;
      const cv::Vec3b bgr = row[x];
      v.rgb[3 * i] = bgr[2];
      v.rgb[3 * i + 1] = bgr[1];
      v.rgb[3 * i + 2] = bgr[0];
      v.gray[i] = static_cast<float>((0.299 * bgr[2] + 0.587 * bgr[1] + 0.114 * bgr[0]) / 255.0);
    }
  }
  return v;
}

struct ViewPlan {
  std::vector<int> sources;     // for PatchMatch
  std::vector<int> neighbours;  // for fusion
  std::vector<SeedPoint> seeds;
  double depth_min = 0, depth_max = 0;
};

}  // namespace

DensifyRun RunDensify(const DensifyOptions& options, tk::core::Progress& progress) {
  std::string why;
  if (!options.Check(&why)) throw UsageError(why);
  DensifyRun run;
  const auto t0 = std::chrono::steady_clock::now();
  const double cpu0 = CpuSeconds();
  auto lap = [&, last = t0](const std::string& stage) mutable {
    run.stage_seconds[stage] = core::Seconds(last);
    run.stage_peak_rss_mb[stage] = PeakRssMb();
    last = std::chrono::steady_clock::now();
  };

  const io::ColmapModel model = io::ReadColmapModel(options.model);
  run.images_in_model = model.images.size();
  if (model.images.size() < 2) {
    throw Error("model " + options.model.string() + " has " + std::to_string(model.images.size()) +
                " image(s); densify needs at least two registered images");
  }
  if (model.points3D.empty()) {
    throw Error("model " + options.model.string() +
                " has no 3D points; densify needs the sparse points to choose views and depths");
  }
  std::vector<std::uint32_t> ids;
  for (const auto& [id, image] : model.images) {
    ids.push_back(id);
    const auto path = options.images / image.name;
    if (!std::filesystem::is_regular_file(path)) {
      throw Error("image " + path.string() + " listed in model " + options.model.string() +
                  " does not exist");
    }
  }
  const std::size_t n = ids.size();
  std::map<std::uint32_t, std::size_t> index_of;
  for (std::size_t i = 0; i < n; ++i) index_of[ids[i]] = i;

  // Views at the working level (one decoded image per thread at a time).
  std::vector<View> views(n);
  progress.Start("loading images", n);
  core::ParallelFor(0, static_cast<std::int64_t>(n), [&](std::int64_t k) {
    const auto& image = model.images.at(ids[static_cast<std::size_t>(k)]);
    views[static_cast<std::size_t>(k)] = LoadView(options.images / image.name,
                                                  model.cameras.at(image.camera_id),
                                                  image.cam_from_world, options.level);
    progress.Advance();
  });
  progress.Finish();
  run.working_width = views[0].width;
  run.working_height = views[0].height;
  lap("load");

  // Source views from the shared sparse points and the angles between their rays.
  std::vector<Eigen::Vector3d> centers(n);
  for (std::size_t i = 0; i < n; ++i) centers[i] = geometry::CameraCenterInWorld(views[i].cam_from_world);
  std::vector<std::vector<double>> score(n, std::vector<double>(n, 0.0));
  std::vector<std::vector<int>> shared(n, std::vector<int>(n, 0));
  std::vector<ViewPlan> plans(n);
  std::vector<std::vector<double>> depths(n);
  const double min_angle = options.min_source_angle_deg * M_PI / 180.0;
  const double full_angle = options.source_angle_deg * M_PI / 180.0;
  for (const auto& [pid, point] : model.points3D) {
    std::vector<std::size_t> seen;
    for (const auto& el : point.track) {
      const auto it = index_of.find(el.image_id);
      if (it != index_of.end()) seen.push_back(it->second);
    }
    std::sort(seen.begin(), seen.end());
    seen.erase(std::unique(seen.begin(), seen.end()), seen.end());
    for (std::size_t a : seen) {
      const Eigen::Vector3d in_cam = views[a].cam_from_world * point.xyz;
      if (in_cam.z() <= 0) continue;
      depths[a].push_back(in_cam.z());
      const Eigen::Vector3d px = views[a].K() * in_cam;
      plans[a].seeds.push_back({Eigen::Vector2d(px.x() / px.z(), px.y() / px.z()), in_cam.z()});
    }
    for (std::size_t ia = 0; ia < seen.size(); ++ia) {
      for (std::size_t ib = ia + 1; ib < seen.size(); ++ib) {
        const std::size_t a = seen[ia], b = seen[ib];
        const Eigen::Vector3d ra = (point.xyz - centers[a]).normalized();
        const Eigen::Vector3d rb = (point.xyz - centers[b]).normalized();
        const double angle = std::acos(std::clamp(ra.dot(rb), -1.0, 1.0));
        ++shared[a][b];
        ++shared[b][a];
        if (angle < min_angle) continue;
        const double w = std::min(1.0, angle / full_angle);
        score[a][b] += w * w;
        score[b][a] += w * w;
      }
    }
  }
  std::size_t planned = 0;
  for (std::size_t i = 0; i < n; ++i) {
    std::vector<int> order;
    for (std::size_t j = 0; j < n; ++j) {
      if (j != i && shared[i][j] >= options.min_shared_points && score[i][j] > 0) order.push_back(static_cast<int>(j));
    }
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
      return score[i][static_cast<std::size_t>(a)] > score[i][static_cast<std::size_t>(b)];
    });
    ViewPlan& plan = plans[i];
    for (std::size_t k = 0; k < order.size(); ++k) {
      if (static_cast<int>(k) < options.max_sources) plan.sources.push_back(order[k]);
      if (static_cast<int>(k) < 2 * options.max_sources) plan.neighbours.push_back(order[k]);
    }
    auto& d = depths[i];
    const auto& name = model.images.at(ids[i]).name;
    if (d.size() < 3 || plan.sources.empty()) {
      run.warnings.push_back("image " + name + ": " +
                             (d.size() < 3 ? "fewer than 3 sparse points" : "no source view sharing enough points") +
                             "; no depth map");
      plan.sources.clear();
      continue;
    }
    std::sort(d.begin(), d.end());
    const double lo = d[static_cast<std::size_t>(0.01 * static_cast<double>(d.size() - 1))];
    const double hi = d[static_cast<std::size_t>(std::ceil(0.99 * static_cast<double>(d.size() - 1)))];
    plan.depth_min = 0.75 * lo;
    plan.depth_max = 1.33 * hi;
    ++planned;
  }
  if (planned == 0) {
    throw Error("model " + options.model.string() +
                ": no image has a source view sharing enough sparse points (--min-shared-points)");
  }
  lap("view selection");

  // PatchMatch: photometric for every view, then geometric against the photometric maps.
  const bool geometric = options.patch_match.geometric_iterations > 0;
  std::vector<DepthMap> photometric(n), maps(n);
  progress.Start("depth maps", geometric ? 2 * n : n);
  for (std::size_t i = 0; i < n; ++i) {
    if (plans[i].sources.empty()) {
      photometric[i].Resize(views[i].width, views[i].height);
    } else {
      PatchMatchInput in;
      in.ref = &views[i];
      for (int s : plans[i].sources) in.sources.push_back(&views[static_cast<std::size_t>(s)]);
      in.seeds = plans[i].seeds;
      in.depth_min = plans[i].depth_min;
      in.depth_max = plans[i].depth_max;
      in.seed = options.seed;
      in.stream = 2 * i;
      photometric[i] = RunPatchMatch(in, options.patch_match);
    }
    progress.Advance();
    if (progress.Cancelled()) throw Error("cancelled");
  }
  lap("photometric");
  if (geometric) {
    for (std::size_t i = 0; i < n; ++i) {
      if (plans[i].sources.empty()) {
        maps[i].Resize(views[i].width, views[i].height);
      } else {
        PatchMatchInput in;
        in.ref = &views[i];
        for (int s : plans[i].sources) {
          in.sources.push_back(&views[static_cast<std::size_t>(s)]);
          in.source_depths.push_back(&photometric[static_cast<std::size_t>(s)]);
        }
        in.depth_min = plans[i].depth_min;
        in.depth_max = plans[i].depth_max;
        in.initial = &photometric[i];
        in.seed = options.seed;
        in.stream = 2 * i + 1;
        maps[i] = RunPatchMatch(in, options.patch_match);
      }
      // Only the depth of the photometric map is read from here on (by later views).
      photometric[i].normal = {};
      photometric[i].cost = {};
      photometric[i].ncc = {};
      progress.Advance();
      if (progress.Cancelled()) throw Error("cancelled");
    }
    photometric.clear();
    photometric.shrink_to_fit();
    lap("geometric");
  } else {
    maps = std::move(photometric);
  }
  progress.Finish();
  for (std::size_t i = 0; i < n; ++i) {
    maps[i].cost = {};  // not needed by the fusion
    run.depth_pixels_total += maps[i].depth.size();
    for (float d : maps[i].depth) run.depth_pixels_valid += d > 0 ? 1 : 0;
    run.images_used += plans[i].sources.empty() ? 0 : 1;
  }

  std::vector<std::vector<int>> neighbours(n);
  for (std::size_t i = 0; i < n; ++i) neighbours[i] = plans[i].neighbours;
  progress.Start("fusion", 0);
  run.cloud = FuseDepthMaps(views, maps, neighbours, options.fusion, &run.fusion);
  progress.Finish();
  lap("fusion");
  if (run.cloud.empty()) {
    throw Error("no point passed fusion (threshold " + std::to_string(options.fusion.min_ncc) +
                ", min-images " + std::to_string(options.fusion.min_images) + ") for model " +
                options.model.string());
  }
  std::size_t working_pixels = 0;
  for (const auto& v : views) working_pixels += static_cast<std::size_t>(v.width) * v.height;
  run.bound_mb = 35.0 * static_cast<double>(working_pixels) / (1024.0 * 1024.0);
  run.cpu_seconds = CpuSeconds() - cpu0;
  run.peak_rss_mb = PeakRssMb();
  return run;
}

nlohmann::json DensifyResultsJson(const DensifyRun& run) {
  nlohmann::json r;
  r["images_in_model"] = run.images_in_model;
  r["images_with_depth_map"] = run.images_used;
  r["working_width"] = run.working_width;
  r["working_height"] = run.working_height;
  r["depth_pixels_valid"] = run.depth_pixels_valid;
  r["depth_pixels_total"] = run.depth_pixels_total;
  r["fusion_candidates"] = run.fusion.candidates;
  r["fusion_duplicates"] = run.fusion.duplicates;
  r["fusion_too_few_images"] = run.fusion.too_few_images;
  r["points"] = run.cloud.size();
  r["cpu_seconds"] = run.cpu_seconds;
  r["points_per_cpu_second"] = run.cpu_seconds > 0 ? static_cast<double>(run.cloud.size()) / run.cpu_seconds : 0.0;
  r["peak_rss_mb"] = run.peak_rss_mb;
  r["memory_bound_mb"] = run.bound_mb;
  return r;
}

}  // namespace tk::mvs
