#include "tk/sfm/sfm_run.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>

#include "tk/core/error.hpp"
#include "tk/io/camera_yaml.hpp"
#include "tk/io/ply.hpp"
#include "tk/io/text_table.hpp"
#include "tk/report/top_view.hpp"
#include "tk/geometry/estimators.hpp"
#include "tk/core/timing.hpp"

namespace tk::sfm {
namespace {

using Clock = std::chrono::steady_clock;

using core::Seconds;

struct Detection {
  int image = 0;
  Eigen::Vector2d pixel;
};

void LoadDatabase(const SfmOptions& options, SfmRun* run) {
  Reconstruction& rec = run->reconstruction;
  io::ColmapDatabase db(options.database, io::ColmapDatabaseMode::kReadOnly);
  const auto cameras = db.ReadCameras();
  const auto images = db.ReadImages();
  if (images.empty()) {
    throw Error(options.database.string() + ": the database holds no images; run `match` first");
  }
  bool guessed_focal = false;
  for (const auto& c : cameras) {
    rec.cameras[c.camera_id] = c.camera;
    if (!c.prior_focal_length) guessed_focal = true;
  }
  std::map<std::uint32_t, int> index_of;
  for (const auto& image : images) {
    SfmImage out;
    out.image_id = image.image_id;
    out.name = image.name;
    out.camera_id = image.camera_id;
    for (const auto& kp : db.ReadKeypoints(image.image_id)) out.keypoints.emplace_back(kp.x, kp.y);
    index_of[image.image_id] = static_cast<int>(rec.images.size());
    rec.images.push_back(std::move(out));
  }
  if (!options.camera_yaml.empty()) {
    const geometry::Camera camera = io::CameraFromIntrinsics(io::ReadCameraYaml(options.camera_yaml));
    for (auto& [id, c] : rec.cameras) {
      if (c.width != camera.width || c.height != camera.height) {
        throw Error(options.camera_yaml.string() + ": calibrated for " +
                    std::to_string(camera.width) + "x" + std::to_string(camera.height) +
                    " images, but the database's camera " + std::to_string(id) + " is " +
                    std::to_string(c.width) + "x" + std::to_string(c.height) +
                    "; use the calibration of this camera and resolution");
      }
      c = camera;
    }
    run->intrinsics_source = "camera_yaml";
  } else if (options.focal_px > 0) {
    for (auto& [id, c] : rec.cameras) c.SetFocalLength(options.focal_px, options.focal_px);
    run->intrinsics_source = "focal_px";
  } else {
    run->intrinsics_source = guessed_focal ? "database_guess" : "database_prior";
  }
  for (const SfmImage& image : rec.images) rec.CameraOf(image);  // every camera exists
  rec.ComputeNormalized();

  const auto geometries = db.ReadAllTwoViewGeometries();
  std::size_t usable = 0;
  for (const auto& [pair_id, g] : geometries) {
    using C = io::ColmapTwoViewConfig;
    if (g.config == C::kUndefined || g.config == C::kDegenerate || g.config == C::kWatermark) continue;
    if (g.inlier_matches.empty()) continue;
    const auto [id1, id2] = io::ColmapImageIdsFromPairId(pair_id);
    if (!index_of.count(id1) || !index_of.count(id2)) {
      throw Error(options.database.string() + ": two-view geometry of pair " +
                  std::to_string(pair_id) + " refers to a missing image");
    }
    ImagePair pair;
    pair.image1 = index_of[id1];
    pair.image2 = index_of[id2];
    pair.matches = g.inlier_matches;
    if (static_cast<int>(pair.matches.size()) >= options.mapper.min_num_matches) ++usable;
    rec.pairs.push_back(std::move(pair));
  }
  if (rec.pairs.empty()) {
    if (!db.ReadAllMatches().empty()) {
      throw Error(options.database.string() +
                  ": the database has raw matches but no verified two-view geometries; run "
                  "`match` (it verifies) or colmap's matcher with geometric verification first");
    }
    throw Error(options.database.string() +
                ": too few matches: the database holds no verified matches; capture with more "
                "overlap between neighbouring images and run `match`");
  }
  if (usable == 0) {
    throw Error(options.database.string() + ": too few matches: no pair has " +
                std::to_string(options.mapper.min_num_matches) +
                " or more verified matches; capture with more overlap (60-80 %) or lower "
                "--min-num-matches");
  }
}

void TransformReconstruction(const geometry::Sim3d& t, SfmRun* run) {
  for (Track& track : run->reconstruction.tracks) {
    if (track.triangulated) track.point_in_world = t * track.point_in_world;
  }
  for (SfmImage& image : run->reconstruction.images) {
    if (image.registered) image.cam_from_world = t.TransformPose(image.cam_from_world);
  }
  for (MarkerResult& m : run->markers) {
    if (m.triangulated) m.point = t * m.point;
  }
  run->output_from_model = t * run->output_from_model;
}

void Markers(const SfmOptions& options, SfmRun* run) {
  const Reconstruction& rec = run->reconstruction;
  std::map<std::string, int> index_of;
  for (std::size_t i = 0; i < rec.images.size(); ++i) index_of[rec.images[i].name] = static_cast<int>(i);
  const std::vector<MarkerObservation> observations =
      options.use_marker_observations ? options.marker_observations : ReadMarkerDetections(options.detections_csv);
  std::map<std::string, std::vector<Detection>> detections;
  for (const MarkerObservation& o : observations) {
    const auto it = index_of.find(o.image);
    if (it == index_of.end()) continue;  // an image outside the database
    detections[o.id].push_back({it->second, o.pixel});
  }
  for (const auto& [id, list] : detections) {
    MarkerResult m;
    m.id = id;
    std::vector<geometry::Matrix3x4d> P;
    std::vector<Eigen::Vector2d> x;
    std::vector<std::pair<int, Eigen::Vector2d>> obs;
    for (const Detection& d : list) {
      const SfmImage& image = rec.images[static_cast<std::size_t>(d.image)];
      if (!image.registered) continue;
      const auto n = rec.CameraOf(image).TryCamFromImg(d.pixel);
      if (!n) continue;
      P.push_back(image.cam_from_world.ToMatrix3x4());
      x.push_back(*n);
      obs.emplace_back(d.image, d.pixel);
    }
    m.num_views = obs.size();
    if (obs.size() >= 2) {
      if (auto X = geometry::TriangulatePoint(P, x)) {
        Eigen::Vector3d point = *X;
        if (RefinePoint(rec, obs, &point)) {
          m.triangulated = true;
          m.point = point;
          double sum = 0;
          for (const auto& [i, pixel] : obs) {
            const SfmImage& image = rec.images[static_cast<std::size_t>(i)];
            const auto p = geometry::ProjectPoint(rec.CameraOf(image), image.cam_from_world, point);
            sum += p ? (*p - pixel).norm() : 1e9;
          }
          m.mean_reproj_error_px = sum / static_cast<double>(obs.size());
        }
      }
    }
    if (!m.triangulated) {
      run->warnings.push_back("marker " + id + " is seen in " + std::to_string(obs.size()) +
                              " registered image(s) and could not be triangulated");
    }
    run->markers.push_back(m);
  }
}

MarkerResult* FindMarker(SfmRun* run, const std::string& id) {
  for (MarkerResult& m : run->markers) {
    if (m.id == id) return &m;
  }
  return nullptr;
}

// Where the marker observations came from, for messages.
std::string DetectionsSource(const SfmOptions& options) {
  return options.use_marker_observations ? options.detections_source
                                         : options.detections_csv.string();
}

void ScaleAndFrame(const SfmOptions& options, SfmRun* run) {
  if (options.detections_csv.empty() && !options.use_marker_observations) return;
  Markers(options, run);
  const auto marker_point = [&](const std::string& id, const char* use) -> Eigen::Vector3d {
    MarkerResult* m = FindMarker(run, id);
    if (!m) {
      throw Error(std::string(use) + ": marker '" + id + "' has no detection in " +
                  DetectionsSource(options));
    }
    if (!m->triangulated) {
      throw Error(std::string(use) + ": marker '" + id + "' is seen in " +
                  std::to_string(m->num_views) +
                  " registered image(s), at least 2 are needed; photograph it from more positions");
    }
    return m->point;
  };
  if (!options.control_points_csv.empty()) {
    std::vector<Eigen::Vector3d> model, known;
    std::vector<std::string> ids;
    for (const ControlPoint& control : ReadControlPoints(options.control_points_csv)) {
      MarkerResult* m = FindMarker(run, control.id);
      if (!m || !m->triangulated) continue;
      m->is_control_point = true;
      model.push_back(m->point);
      known.push_back(control.position);
      ids.push_back(control.id);
    }
    if (model.size() < 3) {
      throw Error(options.control_points_csv.string() + ": only " + std::to_string(model.size()) +
                  " control point(s) were triangulated from " + DetectionsSource(options) +
                  "; at least 3 (not collinear) are needed to fix the tunnel frame");
    }
    const geometry::Sim3d output_from_model = geometry::EstimateSim3d(model, known, true);
    TransformReconstruction(output_from_model, run);
    double sq = 0;
    for (std::size_t j = 0; j < ids.size(); ++j) {
      MarkerResult* m = FindMarker(run, ids[j]);
      m->control_residual_m = (m->point - known[j]).norm();
      sq += m->control_residual_m * m->control_residual_m;
    }
    run->control_rms_m = std::sqrt(sq / static_cast<double>(ids.size()));
    run->frame = "control_points";
  } else if (!options.scale_bars.empty()) {
    double sum = 0;
    for (const ScaleBar& bar : options.scale_bars) {
      const double d = (marker_point(bar.id_a, "--scale-bar") - marker_point(bar.id_b, "--scale-bar")).norm();
      if (!(d > 0)) throw Error("--scale-bar: markers '" + bar.id_a + "' and '" + bar.id_b + "' coincide in the model");
      sum += bar.length_m / d;
    }
    TransformReconstruction(geometry::Sim3d(sum / static_cast<double>(options.scale_bars.size()),
                                            Eigen::Quaterniond::Identity(), Eigen::Vector3d::Zero()),
                            run);
    run->frame = "scale_bar";
  }
  for (const ScaleBar& bar : options.scale_bars) {
    ScaleBarResult r;
    r.bar = bar;
    r.model_length = (marker_point(bar.id_a, "--scale-bar") - marker_point(bar.id_b, "--scale-bar")).norm();
    r.relative_error = (r.model_length - bar.length_m) / bar.length_m;
    run->scale_bars.push_back(r);
  }
}

// The images `keep` of `full` (unregistered, no tracks yet) with the pairs among them.
Reconstruction SubsetOf(const Reconstruction& full, const std::vector<int>& keep) {
  Reconstruction sub;
  std::map<int, int> index_of;
  for (int i : keep) {
    SfmImage image = full.images[static_cast<std::size_t>(i)];
    image.registered = false;
    image.cam_from_world = geometry::Rigid3d();
    image.track_of_keypoint.clear();
    sub.cameras[image.camera_id] = full.cameras.at(image.camera_id);
    index_of[i] = static_cast<int>(sub.images.size());
    sub.images.push_back(std::move(image));
  }
  for (const ImagePair& pair : full.pairs) {
    const auto a = index_of.find(pair.image1), b = index_of.find(pair.image2);
    if (a == index_of.end() || b == index_of.end()) continue;
    ImagePair copy = pair;
    copy.image1 = a->second;
    copy.image2 = b->second;
    sub.pairs.push_back(std::move(copy));
  }
  return sub;
}

// Starts further models from the images no model holds yet, as long as one can be started.
void SplitModels(const MapperOptions& first_mapper, core::Progress& progress, SfmRun* run) {
  MapperOptions mapper = first_mapper;
  mapper.init_pair.reset();  // the named pair started the first model; the others choose their own
  const Reconstruction& first = run->reconstruction;
  std::vector<std::string> remaining_names;
  for (const SfmImage& image : first.images) {
    if (!image.registered) remaining_names.push_back(image.name);
  }
  std::map<std::string, int> index_of;
  for (std::size_t i = 0; i < first.images.size(); ++i) index_of[first.images[i].name] = static_cast<int>(i);
  while (remaining_names.size() >= 2) {
    std::vector<int> keep;
    for (const std::string& name : remaining_names) keep.push_back(index_of.at(name));
    SfmSplitModel model;
    model.reconstruction = SubsetOf(first, keep);
    bool usable = false;
    for (const ImagePair& pair : model.reconstruction.pairs) {
      usable = usable || static_cast<int>(pair.matches.size()) >= mapper.min_num_matches;
    }
    if (!usable) break;
    model.track_stats = BuildTracks(&model.reconstruction);
    try {
      model.mapper = RunIncrementalMapper(mapper, progress, &model.reconstruction);
    } catch (const UsageError&) {
      throw;
    } catch (const Error& e) {
      run->warnings.push_back("the " + std::to_string(remaining_names.size()) +
                              " images outside the models form no further model: " + e.what());
      break;
    }
    if (model.reconstruction.NumRegistered() == 0) break;
    remaining_names = model.mapper.unregistered_images;
    run->other_models.push_back(std::move(model));
  }
  run->images_in_no_model = remaining_names;
}

// Pairs whose verified matches sit at the same pixel in both images (median shift below
// kSameViewShiftPx): the same photograph twice, or a copy. They have no baseline; the initial
// pair tests refuse them and the copy registers at its twin's pose.
std::vector<std::string> SameViewPairs(const Reconstruction& rec) {
  constexpr double kSameViewShiftPx = 0.5;  // real pairs move by many pixels
  constexpr std::size_t kMinMatches = 30;    // enough matches for the median to mean something
  std::vector<std::string> out;
  for (const ImagePair& pair : rec.pairs) {
    if (pair.matches.size() < kMinMatches) continue;
    const SfmImage& a = rec.images[static_cast<std::size_t>(pair.image1)];
    const SfmImage& b = rec.images[static_cast<std::size_t>(pair.image2)];
    std::vector<double> shift;
    for (const auto& m : pair.matches) {
      shift.push_back((a.keypoints[m.point2D_idx1] - b.keypoints[m.point2D_idx2]).norm());
    }
    const auto mid = shift.begin() + static_cast<std::ptrdiff_t>(shift.size() / 2);
    std::nth_element(shift.begin(), mid, shift.end());
    if (*mid < kSameViewShiftPx) out.push_back("'" + a.name + "' and '" + b.name + "'");
  }
  return out;
}

// The unregistered images without one verified match to a registered image: not a weak link to
// the model but none (another scene, or another part of the site).
std::vector<std::string> UnlinkedImages(const Reconstruction& rec) {
  std::vector<char> linked(rec.images.size(), 0);
  for (const ImagePair& pair : rec.pairs) {
    if (pair.matches.empty()) continue;
    const auto i = static_cast<std::size_t>(pair.image1), j = static_cast<std::size_t>(pair.image2);
    if (rec.images[i].registered) linked[j] = 1;
    if (rec.images[j].registered) linked[i] = 1;
  }
  std::vector<std::string> out;
  for (std::size_t i = 0; i < rec.images.size(); ++i) {
    if (!rec.images[i].registered && !linked[i]) out.push_back(rec.images[i].name);
  }
  return out;
}

std::vector<double> AllErrors(const Reconstruction& rec) {
  std::vector<double> errors;
  for (const Track& track : rec.tracks) {
    if (!track.triangulated) continue;
    for (std::size_t e = 0; e < track.elements.size(); ++e) {
      if (track.in_point[e]) errors.push_back(ReprojectionErrorPx(rec, track, track.elements[e]));
    }
  }
  return errors;
}

// A warning for every camera whose refined focal length the images determine poorly.
std::vector<std::string> FocalPrecisionWarnings(const SfmRun& run) {
  std::vector<std::string> out;
  for (const auto& [id, std_of] : run.mapper.intrinsics_std) {
    if (std_of.empty()) continue;
    const double focal = run.reconstruction.cameras.at(id).params[0];
    const double relative = std_of[0] / focal;
    if (relative <= kMaxFocalStdRelative) continue;
    char figure[96];
    if (std::isfinite(relative)) {
      std::snprintf(figure, sizeof figure, "+-%.2f px (%.2f %%)", std_of[0], 100 * relative);
    } else {
      std::snprintf(figure, sizeof figure, "not determined at all");
    }
    out.push_back("camera " + std::to_string(id) + ": the refined focal length is poorly "
                  "determined by these images (" + figure + "): with views that all look the "
                  "same way at a near-flat face, focal length and camera distance trade against "
                  "each other and the model's scale follows the focal length's error; give "
                  "--camera camera.yml from `calibrate`, or take convergent views (turned "
                  "10-20 deg toward the middle of the face)");
  }
  return out;
}

}  // namespace

ScaleBar ParseScaleBar(const std::string& text) {
  const auto fields = io::SplitTableLine(text, io::TextTableFormat{});
  if (fields.size() != 3 || fields[0].empty() || fields[1].empty()) {
    throw UsageError("--scale-bar '" + text + "': expected a,b,length (two marker ids, metres)");
  }
  ScaleBar bar{fields[0], fields[1], 0.0};
  try {
    bar.length_m = std::stod(fields[2]);
  } catch (const std::exception&) {
    bar.length_m = -1;
  }
  if (!(bar.length_m > 0) || !std::isfinite(bar.length_m)) {
    throw UsageError("--scale-bar '" + text + "': the length must be a positive number of metres");
  }
  if (bar.id_a == bar.id_b) throw UsageError("--scale-bar '" + text + "': the two ids are equal");
  return bar;
}

bool SfmOptions::Check(std::string* why) const {
  if (database.empty()) {
    *why = "no database given";
    return false;
  }
  if (focal_px < 0 || !std::isfinite(focal_px)) {
    *why = "--focal-px must be a positive number of pixels";
    return false;
  }
  if (!detections_csv.empty() && use_marker_observations) {
    *why = "--detections and --detect-markers exclude each other: give the markers' image "
           "positions as a CSV or detect them in the images, not both";
    return false;
  }
  if ((!scale_bars.empty() || !control_points_csv.empty()) && detections_csv.empty() &&
      !use_marker_observations) {
    *why = "--scale-bar and --control-points need --detections or --detect-markers (the "
           "markers' image positions)";
    return false;
  }
  return mapper.Check(why);
}

double SfmRun::MeanReprojectionErrorPx() const {
  const auto e = AllErrors(reconstruction);
  if (e.empty()) return 0.0;
  double s = 0;
  for (double v : e) s += v;
  return s / static_cast<double>(e.size());
}

double SfmRun::MedianReprojectionErrorPx() const {
  auto e = AllErrors(reconstruction);
  if (e.empty()) return 0.0;
  const auto mid = e.begin() + static_cast<std::ptrdiff_t>(e.size() / 2);
  std::nth_element(e.begin(), mid, e.end());
  return *mid;
}

double SfmRun::MeanTrackLength() const {
  std::size_t obs = 0, points = 0;
  for (const Track& track : reconstruction.tracks) {
    if (!track.triangulated) continue;
    obs += track.NumObservations();
    ++points;
  }
  return points ? static_cast<double>(obs) / static_cast<double>(points) : 0.0;
}

SfmRun RunSfm(const SfmOptions& options, core::Progress& progress) {
  std::string why;
  if (!options.Check(&why)) throw UsageError(why);
  SfmRun run;
  auto start = Clock::now();
  LoadDatabase(options, &run);
  run.stage_seconds.emplace_back("load", Seconds(start));

  start = Clock::now();
  run.track_stats = BuildTracks(&run.reconstruction);
  run.stage_seconds.emplace_back("tracks", Seconds(start));

  MapperOptions mapper = options.mapper;
  if (options.refine_intrinsics || run.intrinsics_source == "database_guess") {
    // A guessed focal length comes with distortion held at 0 that no lens has: both are refined
    // (COLMAP's default too). The focal alone absorbs the distortion: on a 12-image synthetic
    // face with k1 = -0.06 it went to 559 px (true 628) and the centres 11 cm off, against 623 px
    // and 9 mm with the distortion refined.
    mapper.ba.refine_focal_length = true;
    mapper.ba.refine_distortion = true;
    mapper.try_full_camera_model = options.try_full_camera_model;
    mapper.try_radial_camera_model = options.try_radial_camera_model;
    if (!options.refine_intrinsics) {
      run.warnings.push_back(
          "the database's focal lengths are guesses (prior_focal_length = 0): focal length and "
          "distortion are refined; give --camera camera.yml from `calibrate` (or --focal-px) for a "
          "reliable model");
    }
  }
  for (const auto& same : SameViewPairs(run.reconstruction)) {
    run.warnings.push_back("images " + same +
                           " show the same view (their matches do not move: the same photograph "
                           "twice?): no baseline between them, the pair is not used to start");
  }
  start = Clock::now();
  run.mapper = RunIncrementalMapper(mapper, progress, &run.reconstruction);
  run.stage_seconds.emplace_back("mapper", Seconds(start));
  for (const auto& w : run.mapper.warnings) run.warnings.push_back(w);
  for (const auto& w : FocalPrecisionWarnings(run)) run.warnings.push_back(w);
  run.images_in_no_model = run.mapper.unregistered_images;
  if (!run.mapper.unregistered_images.empty()) {
    if (options.split_models) {
      start = Clock::now();
      SplitModels(mapper, progress, &run);
      run.stage_seconds.emplace_back("split_models", Seconds(start));
    }
    const auto list_of = [](const std::vector<std::string>& names) {
      std::string list;
      for (std::size_t i = 0; i < names.size() && i < 10; ++i) list += (i ? ", " : "") + names[i];
      return list + (names.size() > 10 ? ", ..." : "");
    };
    std::string message =
        "the model split: " + std::to_string(run.mapper.unregistered_images.size()) + " of " +
        std::to_string(run.reconstruction.images.size()) +
        " images could not be registered to the first model (" +
        list_of(run.mapper.unregistered_images) + ")";
    if (!run.other_models.empty()) {
      message += "; they form " + std::to_string(run.other_models.size()) +
                 " further model(s) (";
      for (std::size_t m = 0; m < run.other_models.size(); ++m) {
        message += (m ? ", " : "") + std::string("model ") + std::to_string(m + 1) + ": " +
                   std::to_string(run.other_models[m].reconstruction.NumRegistered()) + " images";
      }
      message += ", in arbitrary units)";
    }
    if (!run.images_in_no_model.empty()) {
      message += "; " + std::to_string(run.images_in_no_model.size()) + " image(s) are in no model (" +
                 list_of(run.images_in_no_model) + ")";
    }
    const auto unlinked = UnlinkedImages(run.reconstruction);
    if (unlinked.size() == run.mapper.unregistered_images.size()) {
      message += ": they have no verified match with any image of the first model (another "
                 "scene, or a gap in the capture); if it is a gap, take more overlapping images "
                 "across it (60-80 % overlap) so that one model holds every image";
    } else {
      message +=
          ": they share too few points with the rest; take more overlapping images between them "
          "and the rest (60-80 % overlap) so that one model holds every image";
      if (!unlinked.empty()) {
        message += "; of them " + list_of(unlinked) +
                   " have no verified match with any image of the first model";
      }
    }
    run.warnings.push_back(message);
  }

  start = Clock::now();
  if (!options.image_path.empty()) ExtractColors(options.image_path, &run.reconstruction);
  ScaleAndFrame(options, &run);
  if (run.frame == "arbitrary") {
    run.warnings.push_back(
        "no scale bar or control points: the model is in arbitrary units (give --scale-bar or "
        "--control-points with --detections or --detect-markers for metres)");
  }
  run.stage_seconds.emplace_back("scale_and_frame", Seconds(start));
  return run;
}

nlohmann::json SfmResultsJson(const SfmRun& run) {
  using nlohmann::json;
  const Reconstruction& rec = run.reconstruction;
  json r;
  r["images_total"] = rec.images.size();
  r["images_registered"] = rec.NumRegistered();
  r["unregistered_images"] = run.mapper.unregistered_images;
  r["model_split"] = !run.mapper.unregistered_images.empty();  // see "models"
  r["images_in_no_model"] = run.images_in_no_model;
  json models = json::array();
  const auto describe = [&](const Reconstruction& model, const std::string& path, bool first) {
    json names = json::array();
    for (const SfmImage& image : model.images) {
      if (image.registered) names.push_back(image.name);
    }
    const auto e = AllErrors(model);
    double sum = 0.0;
    for (double v : e) sum += v;
    models.push_back({{"path", path},
                      {"images_registered", model.NumRegistered()},
                      {"points3D", model.NumPoints()},
                      {"mean_reprojection_error_px", e.empty() ? 0.0 : sum / static_cast<double>(e.size())},
                      {"units", first && run.frame != "arbitrary" ? "m" : "arbitrary"},
                      {"images", names}});
  };
  describe(rec, ".", true);
  for (std::size_t m = 0; m < run.other_models.size(); ++m) {
    describe(run.other_models[m].reconstruction, std::to_string(m + 1), false);
  }
  r["models"] = models;
  r["points3D"] = rec.NumPoints();
  std::size_t observations = 0;
  for (const Track& t : rec.tracks) observations += t.triangulated ? t.NumObservations() : 0;
  r["observations"] = observations;
  r["mean_track_length"] = run.MeanTrackLength();
  r["mean_reprojection_error_px"] = run.MeanReprojectionErrorPx();
  r["median_reprojection_error_px"] = run.MedianReprojectionErrorPx();
  // COLMAP's model_analyzer figure: the mean over points of each point's mean error.
  double point_error_sum = 0.0;
  for (const Track& t : rec.tracks) point_error_sum += t.triangulated ? t.mean_error_px : 0.0;
  r["mean_point_error_px"] = rec.NumPoints() ? point_error_sum / static_cast<double>(rec.NumPoints()) : 0.0;
  r["intrinsics_source"] = run.intrinsics_source;
  r["frame"] = run.frame;
  r["units"] = run.frame == "arbitrary" ? "arbitrary" : "m";
  r["tracks"] = {{"built", run.track_stats.num_tracks},
                 {"matches", run.track_stats.num_matches},
                 {"unsupported_matches", run.track_stats.num_unsupported_matches},
                 {"conflicting_matches_refused", run.track_stats.num_conflicting_matches},
                 {"same_pixel_keypoints_joined", run.track_stats.num_same_pixel_keypoints_joined}};
  r["image_pairs"] = rec.pairs.size();
  const InitialPairInfo& ip = run.mapper.initial_pair;
  r["initial_pair"] = {{"image1", ip.image1},
                       {"image2", ip.image2},
                       {"matches", ip.num_matches},
                       {"essential_inliers", ip.num_essential_inliers},
                       {"homography_ratio", ip.homography_ratio},
                       {"median_triangulation_angle_deg", ip.median_tri_angle_deg},
                       {"points", ip.num_points}};
  const MapperSummary& m = run.mapper;
  r["bundle_adjustment"] = {{"local_runs", m.local_ba_runs},
                            {"local_iterations", m.local_ba_iterations},
                            {"local_seconds", m.local_ba_seconds},
                            {"global_runs", m.global_ba_runs},
                            {"global_iterations", m.global_ba_iterations},
                            {"global_seconds", m.global_ba_seconds},
                            {"intrinsics_std_seconds", m.intrinsics_std_seconds}};
  r["filtered_observations"] = m.num_filtered_observations;
  r["retriangulated_points"] = m.num_retriangulated;
  r["points_triangulated_again"] = m.num_points_retriangulated_whole;
  r["merged_observations"] = m.num_merged_observations;
  r["two_view_points_dropped"] = m.num_two_view_points_dropped;
  // Camera id -> verdict of a camera-model trial.
  const auto add_verdicts = [&r](const char* key, const std::map<std::uint32_t, std::string>& verdicts) {
    if (verdicts.empty()) return;
    json out = json::object();
    for (const auto& [id, v] : verdicts) out[std::to_string(id)] = v;
    r[key] = out;
  };
  add_verdicts("full_camera_model", m.full_camera_model);
  add_verdicts("radial_camera_model", m.radial_camera_model);
  json cameras = json::array();
  for (const auto& [id, c] : rec.cameras) {
    cameras.push_back({{"camera_id", id}, {"model", geometry::CameraModelName(c.model)},
                       {"width", c.width}, {"height", c.height}, {"params", c.params}});
    const auto it = run.mapper.intrinsics_std.find(id);
    if (it != run.mapper.intrinsics_std.end() && !it->second.empty()) {
      // The standard deviation of the refined focal length (the first intrinsic of every model).
      const double std_px = it->second[0];
      cameras.back()["focal_std_px"] = std::isfinite(std_px) ? json(std_px) : json(nullptr);
      cameras.back()["focal_std_relative"] =
          std::isfinite(std_px) ? json(std_px / c.params[0]) : json(nullptr);
      cameras.back()["params_std"] = it->second;
    }
  }
  r["cameras"] = cameras;
  json markers = json::array();
  for (const MarkerResult& mk : run.markers) {
    json j = {{"id", mk.id}, {"views", mk.num_views}, {"triangulated", mk.triangulated}};
    if (mk.triangulated) {
      j["xyz"] = {mk.point.x(), mk.point.y(), mk.point.z()};
      j["mean_reprojection_error_px"] = mk.mean_reproj_error_px;
    }
    if (mk.is_control_point) j["control_residual_m"] = mk.control_residual_m;
    markers.push_back(j);
  }
  r["markers"] = markers;
  json bars = json::array();
  for (const ScaleBarResult& b : run.scale_bars) {
    bars.push_back({{"a", b.bar.id_a}, {"b", b.bar.id_b}, {"length_m", b.bar.length_m},
                    {"model_length", b.model_length}, {"relative_error", b.relative_error}});
  }
  r["scale_bars"] = bars;
  if (run.frame == "control_points") r["control_points_rms_m"] = run.control_rms_m;
  const geometry::Sim3d& t = run.output_from_model;
  r["output_from_model"] = {{"scale", t.scale},
                            {"qvec", {t.rotation.w(), t.rotation.x(), t.rotation.y(), t.rotation.z()}},
                            {"tvec", {t.translation.x(), t.translation.y(), t.translation.z()}}};
  json stages = json::object();
  for (const auto& [name, s] : run.stage_seconds) stages[name] = s;
  stages["registration"] = m.registration_seconds;
  stages["triangulation_and_filtering"] = m.triangulation_seconds;
  stages["local_ba"] = m.local_ba_seconds;
  stages["global_ba"] = m.global_ba_seconds;
  r["stage_seconds"] = stages;
  return r;
}

void WriteSparsePly(const std::filesystem::path& path, const SfmRun& run) {
  io::PointCloud cloud;
  std::vector<double> length, error;
  for (const Track& t : run.reconstruction.tracks) {
    if (!t.triangulated) continue;
    cloud.positions.push_back(t.point_in_world);
    cloud.colors.push_back({t.rgb[0], t.rgb[1], t.rgb[2]});
    length.push_back(static_cast<double>(t.NumObservations()));
    error.push_back(t.mean_error_px);
  }
  cloud.coordinate_type = io::ScalarType::kFloat64;
  cloud.fields.push_back({"track_length", io::ScalarType::kUInt16, length});
  cloud.fields.push_back({"error", io::ScalarType::kFloat32, error});
  io::PlyWriteOptions options;
  options.comments.push_back(std::string("tunnelkit sfm, frame: ") + run.frame);
  io::WritePly(path, cloud, options);
}

void WriteSfmTopViewPng(const std::filesystem::path& path, const SfmRun& run) {
  report::TopView view;
  Eigen::Vector3d up = Eigen::Vector3d::Zero(), forward = Eigen::Vector3d::Zero();
  for (const SfmImage& image : run.reconstruction.images) {
    if (!image.registered) continue;
    const Eigen::Matrix3d R_world_from_cam = image.cam_from_world.rotation.toRotationMatrix().transpose();
    up -= R_world_from_cam.col(1);  // image y points down
    forward += R_world_from_cam.col(2);
    view.camera_centers.push_back(geometry::CameraCenterInWorld(image.cam_from_world));
    view.camera_directions.push_back(R_world_from_cam.col(2));
  }
  if (up.norm() < 1e-9) up = Eigen::Vector3d::UnitZ();
  up.normalize();
  forward -= forward.dot(up) * up;
  if (forward.norm() < 1e-9) forward = up.unitOrthogonal();
  forward.normalize();
  view.forward = forward;
  view.right = forward.cross(up);
  for (const Track& t : run.reconstruction.tracks) {
    if (!t.triangulated) continue;
    view.points.push_back(t.point_in_world);
    view.point_colours.push_back({t.rgb[0], t.rgb[1], t.rgb[2]});
  }
  view.unit = run.frame == "arbitrary" ? "units" : "m";
  view.title = "sfm: " + std::to_string(run.reconstruction.NumRegistered()) + " cameras, " +
               std::to_string(view.points.size()) + " points, seen from above (" + view.unit + ")";
  report::WriteTopViewPng(path, view);
}

}  // namespace tk::sfm
