#include "tk/sfm/incremental_mapper.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <numeric>
#include <set>

#include "tk/core/error.hpp"
#include "tk/geometry/estimators.hpp"
#include "tk/core/statistics.hpp"
#include "tk/core/timing.hpp"

namespace tk::sfm {
namespace {

using Clock = std::chrono::steady_clock;

using core::Median;
using core::Seconds;
using geometry::AbsolutePose;
using geometry::CountHomographyInliers;
using geometry::EstimateAbsolutePose;
using geometry::EstimateRelativePose;
using geometry::InFront;
using geometry::RansacOptions;
using geometry::RelativePose;
using geometry::TriangulatePoint;
using geometry::TriangulationAngleDeg;

class Mapper {
 public:
  Mapper(const MapperOptions& options, core::Progress& progress, Reconstruction* rec)
      : options_(options), progress_(progress), rec_(*rec) {}

  MapperSummary Run();

 private:
  SfmImage& Image(int i) { return rec_.images[static_cast<std::size_t>(i)]; }
  Track& TrackAt(int t) { return rec_.tracks[static_cast<std::size_t>(t)]; }
  double Focal(int i) { return rec_.CameraOf(Image(i)).MeanFocalLength(); }
  Eigen::Vector3d Center(int i) { return geometry::CameraCenterInWorld(Image(i).cam_from_world); }

  void ChooseAndRegisterInitialPair();
  struct InitialThresholds {
    int min_inliers;
    double min_angle_deg;
    double max_homography_ratio;
  };
  bool PassesInitial(const InitialPairInfo& info, const InitialThresholds& t) const;
  // The pair's relative pose (essential matrix, refined) and its figures; false when none.
  bool TryInitialPair(const ImagePair& pair, std::uint64_t seed_offset, InitialPairInfo* info,
                      geometry::Rigid3d* pose2);
  std::vector<int> RankCandidates();
  bool RegisterImage(int i);
  void ContinueTracks(int i);
  // `two_view`: also tracks of two images only (the initial pair; otherwise as the options say).
  std::size_t TriangulateImage(int i, bool two_view = false);
  bool TriangulateTrack(int t, bool two_view = false);
  // The largest set of a track's observations in registered images that one point fits: DLT
  // on all of them, else on every pair of views (capped), then DLT on the best consensus.
  struct Consensus {
    Eigen::Vector3d point;
    std::vector<std::size_t> inliers;  // element indices
  };
  std::optional<Consensus> FindConsensus(const Track& track);
  // Makes `c` the track's point unless its views meet at less than min_tri_angle_deg (then the
  // track is left as it was and false returned).
  bool AdoptConsensus(Track& track, const Consensus& c);
  std::size_t Filter(const std::set<int>& tracks);
  std::size_t FilterAll();
  void DropTwoViewPoints();
  std::size_t Retriangulate();
  // COLMAP's track merging and completion over the verified matches that BuildTracks refused
  // (they would have put two keypoints of one image in one track): two points that such a match
  // links become one when every observation of both fits their mean, and a linked track's
  // observations join a point they fit. Returns the observations that changed their point.
  std::size_t MergeAndCompleteTracks();
  void FindTrackLinks();
  void MoveElement(int from, std::size_t e, int to, bool in_point);
  // The observation lies in front of its camera and within max_reproj_error_px of point X.
  bool Fits(const Eigen::Vector3d& X, const TrackElement& el);
  void LocalBundleAdjust(int i);
  // `final`: the adjustments after the last registration (final_ba_function_tolerance), else
  // the ones while the model grows (growth_ba_function_tolerance).
  // `last`: the final adjustment, which also estimates the intrinsics' standard deviations.
  void GlobalBundleAdjust(bool final = false, bool last = false);
  // MapperOptions::try_full_camera_model, after the last adjustment (which estimated the
  // intrinsics' standard deviations).
  void TryFullCameraModel();
  // MapperOptions::try_radial_camera_model, after TryFullCameraModel.
  void TryRadialCameraModel();
  // Sum of squared reprojection errors [px^2] over the points' observations, and (when asked) the
  // degrees of freedom of the adjustment that minimised it.
  double SquaredErrorSum(double* degrees_of_freedom = nullptr) const;
  double FocalStdRelative(std::uint32_t camera_id) const;  // infinity when not estimated
  static std::string FocalStdText(double relative);
  double MaxTriangulationAngleDeg(const Track& track);
  std::set<int> TracksOf(const std::vector<int>& images);

  const MapperOptions& options_;
  core::Progress& progress_;
  Reconstruction& rec_;
  MapperSummary summary_;
  int init1_ = -1, init2_ = -1;
  std::uint64_t ransac_calls_ = 0;
  std::vector<std::pair<TrackElement, TrackElement>> links_;  // the refused matches' keypoints
  bool refine_principal_point_ = false;  // TryFullCameraModel's adjustments
};

bool Mapper::TryInitialPair(const ImagePair& pair, std::uint64_t seed_offset,
                            InitialPairInfo* info, geometry::Rigid3d* pose2) {
  const SfmImage& a = Image(pair.image1);
  const SfmImage& b = Image(pair.image2);
  std::vector<Eigen::Vector2d> p1, p2;
  for (const io::ColmapMatch& m : pair.matches) {
    const Eigen::Vector2d& x1 = a.normalized[m.point2D_idx1];
    const Eigen::Vector2d& x2 = b.normalized[m.point2D_idx2];
    if (!x1.allFinite() || !x2.allFinite()) continue;
    p1.push_back(x1);
    p2.push_back(x2);
  }
  info->image1 = a.name;
  info->image2 = b.name;
  info->num_matches = pair.matches.size();
  RansacOptions ransac;
  ransac.max_error =
      options_.essential_max_error_px / (0.5 * (Focal(pair.image1) + Focal(pair.image2)));
  ransac.seed = options_.seed + seed_offset;
  const auto relative = EstimateRelativePose(p1, p2, ransac);
  if (!relative) return false;
  info->num_essential_inliers = relative->num_inliers;
  const std::size_t h_inliers = CountHomographyInliers(p1, p2, ransac);
  info->homography_ratio =
      static_cast<double>(h_inliers) / static_cast<double>(std::max<std::size_t>(1, relative->num_inliers));
  const geometry::Rigid3d identity;
  const std::vector<geometry::Matrix3x4d> P = {identity.ToMatrix3x4(),
                                               relative->cam2_from_cam1.ToMatrix3x4()};
  const Eigen::Vector3d c2 = geometry::CameraCenterInWorld(relative->cam2_from_cam1);
  std::vector<double> angles;
  for (std::size_t j = 0; j < p1.size(); ++j) {
    if (!relative->inlier_mask[j]) continue;
    const auto X = TriangulatePoint(P, {p1[j], p2[j]});
    if (!X || !InFront(identity, *X) || !InFront(relative->cam2_from_cam1, *X)) continue;
    angles.push_back(TriangulationAngleDeg(Eigen::Vector3d::Zero(), c2, *X));
  }
  info->num_points = angles.size();
  info->median_tri_angle_deg = Median(angles);
  *pose2 = relative->cam2_from_cam1;
  return true;
}

bool Mapper::PassesInitial(const InitialPairInfo& info, const InitialThresholds& t) const {
  return static_cast<int>(info.num_essential_inliers) >= t.min_inliers &&
         info.median_tri_angle_deg >= t.min_angle_deg &&
         info.homography_ratio <= t.max_homography_ratio;
}

void Mapper::ChooseAndRegisterInitialPair() {
  std::vector<const ImagePair*> candidates;
  for (const ImagePair& pair : rec_.pairs) {
    if (static_cast<int>(pair.matches.size()) >= options_.min_num_matches) candidates.push_back(&pair);
  }
  if (candidates.empty()) {
    throw Error("too few matches: no image pair has " + std::to_string(options_.min_num_matches) +
                " or more verified matches; capture the face with more overlap (60-80 % between "
                "neighbouring images) or check the matching step");
  }
  if (options_.init_pair) {
    const auto& [n1, n2] = *options_.init_pair;
    const ImagePair* chosen = nullptr;
    for (const ImagePair* pair : candidates) {
      const std::string& a = Image(pair->image1).name;
      const std::string& b = Image(pair->image2).name;
      if ((a == n1 && b == n2) || (a == n2 && b == n1)) chosen = pair;
    }
    if (!chosen) {
      throw Error("--init-pair " + n1 + "," + n2 + ": these images are not a pair with " +
                  std::to_string(options_.min_num_matches) +
                  " or more verified matches in the database; choose another pair");
    }
    candidates = {chosen};
  } else {
    std::stable_sort(candidates.begin(), candidates.end(),
                     [](const ImagePair* x, const ImagePair* y) {
                       return x->matches.size() > y->matches.size();
                     });
    if (static_cast<int>(candidates.size()) > options_.init_max_pairs_tried) {
      candidates.resize(static_cast<std::size_t>(options_.init_max_pairs_tried));
    }
  }
  // COLMAP's relaxation when no pair passes: the inlier count halved, then the angle too; at
  // that last level a homography may explain the matches as well as E does (ratio up to 1; more
  // is a pair E explains worse than a homography). A guessed focal length longer than the lens's
  // shrinks every measured angle by their ratio, and a flatter face raises every pair's ratio: a
  // 4-image 480 px capture of a synthetic face, guessed focal 1.5x the true one, measured
  // 3.7-4.0 deg and ratios 0.96-1.00 on every pair.
  const double h_ratio = options_.init_max_homography_ratio;
  std::vector<InitialThresholds> levels = {
      {options_.init_min_num_inliers, options_.init_min_tri_angle_deg, h_ratio},
      {std::max(5, options_.init_min_num_inliers / 2), options_.init_min_tri_angle_deg, h_ratio},
      {std::max(5, options_.init_min_num_inliers / 2), 0.5 * options_.init_min_tri_angle_deg,
       std::max(1.0, h_ratio)}};
  // A pair the user named is taken below the relaxed thresholds too (with a warning), as long as
  // its points can stand: a median angle of at least what any point needs (--min-tri-angle).
  const std::size_t relaxed_levels = levels.size();
  if (options_.init_pair) {
    levels.push_back({5, options_.min_tri_angle_deg, std::numeric_limits<double>::infinity()});
  }
  struct Tried {
    const ImagePair* pair;
    InitialPairInfo info;
    geometry::Rigid3d pose;
  };
  std::vector<Tried> tried;
  double best_score = -1.0;
  const Tried* best = nullptr;
  InitialPairInfo last_info;
  // A pair's score is at most its number of matches (points <= matches, the angle factor <= 1)
  // and the candidates come by matches, most first: once a pair has fewer matches than the best
  // score, no later pair can beat it. Each candidate's RANSAC seed is its rank, and the later
  // draws start after all of them, so the pairs left untried change nothing. Only when no pair
  // passed have all been tried, so the relaxed levels choose among the same estimates.
  const std::uint64_t first_seed = ransac_calls_;
  ransac_calls_ += candidates.size();
  tried.reserve(candidates.size());
  std::size_t level = 0;
  for (; level < levels.size() && !best; ++level) {
    const InitialThresholds& t = levels[level];
    const auto consider = [&](const Tried& c) {
      if (!PassesInitial(c.info, t)) return;
      // Many well-triangulated points, saturating in angle at twice the minimum.
      const double score = static_cast<double>(c.info.num_points) *
                           std::min(1.0, c.info.median_tri_angle_deg / (2.0 * t.min_angle_deg));
      if (score > best_score) {
        best_score = score;
        best = &c;
      }
    };
    if (level == 0) {
      for (std::size_t rank = 0; rank < candidates.size(); ++rank) {
        const ImagePair* pair = candidates[rank];
        if (static_cast<double>(pair->matches.size()) <= best_score) break;
        Tried c{pair, {}, {}};
        const bool estimated = TryInitialPair(*pair, first_seed + rank, &c.info, &c.pose);
        last_info = c.info;
        if (!estimated) continue;
        tried.push_back(c);
        consider(tried.back());
      }
    } else {
      for (const Tried& c : tried) consider(c);
    }
  }
  if (!best && options_.init_pair) {
    char buf[512];
    if (tried.empty()) {
      std::snprintf(buf, sizeof buf,
                    "--init-pair %s,%s: no relative pose fits the pair's %zu verified matches; "
                    "choose another pair",
                    last_info.image1.c_str(), last_info.image2.c_str(), last_info.num_matches);
    } else {
      std::snprintf(buf, sizeof buf,
                    "--init-pair %s,%s: the pair's points are seen under a median angle of %.2f deg "
                    "(%zu essential inliers), under the %.1f deg any point needs "
                    "(--min-tri-angle): the two images have too little baseline; choose a pair "
                    "taken further apart",
                    last_info.image1.c_str(), last_info.image2.c_str(), last_info.median_tri_angle_deg,
                    last_info.num_essential_inliers, options_.min_tri_angle_deg);
    }
    throw Error(buf);
  }
  if (!best) {
    const InitialThresholds& t = levels[relaxed_levels - 1];
    char buf[640];
    std::snprintf(buf, sizeof buf,
                  "no initial pair: none of the %zu pairs tried has >= %d essential inliers, a "
                  "median triangulation angle >= %.1f deg and a homography/essential inlier "
                  "ratio <= %.2f, even relaxed to %d, %.1f deg and %.2f (last tried %s-%s: %zu "
                  "inliers, %.2f deg, ratio %.2f); take images from further apart (more "
                  "baseline), or name a pair with --init-pair",
                  candidates.size(), options_.init_min_num_inliers, options_.init_min_tri_angle_deg,
                  options_.init_max_homography_ratio, t.min_inliers, t.min_angle_deg, t.max_homography_ratio,
                  last_info.image1.c_str(), last_info.image2.c_str(), last_info.num_essential_inliers,
                  last_info.median_tri_angle_deg, last_info.homography_ratio);
    throw Error(buf);
  }
  if (level > relaxed_levels) {
    char buf[400];
    std::snprintf(buf, sizeof buf,
                  "--init-pair %s,%s fails even the relaxed initial-pair thresholds (%zu essential "
                  "inliers, median triangulation angle %.1f deg, homography/essential ratio %.2f; "
                  "relaxed: %d, %.1f deg, %.2f): used as named, the model may be weak",
                  best->info.image1.c_str(), best->info.image2.c_str(), best->info.num_essential_inliers,
                  best->info.median_tri_angle_deg, best->info.homography_ratio,
                  levels[relaxed_levels - 1].min_inliers, levels[relaxed_levels - 1].min_angle_deg,
                  levels[relaxed_levels - 1].max_homography_ratio);
    summary_.warnings.push_back(buf);
  } else if (level > 1) {
    char buf[320];
    std::snprintf(buf, sizeof buf,
                  "initial pair %s-%s passed only relaxed thresholds (%d essential inliers, median "
                  "triangulation angle %.1f deg, homography/essential ratio %.2f): little "
                  "baseline, or a guessed focal length longer than the lens's; the model may be "
                  "weak",
                  best->info.image1.c_str(), best->info.image2.c_str(), levels[level - 1].min_inliers,
                  levels[level - 1].min_angle_deg, levels[level - 1].max_homography_ratio);
    summary_.warnings.push_back(buf);
  }
  const geometry::Rigid3d best_pose = best->pose;
  InitialPairInfo best_info = best->info;
  const ImagePair* best_pair = best->pair;
  init1_ = best_pair->image1;
  init2_ = best_pair->image2;
  Image(init1_).cam_from_world = geometry::Rigid3d();
  Image(init1_).registered = true;
  Image(init2_).cam_from_world = best_pose;
  Image(init2_).registered = true;
  TriangulateImage(init2_, true);
  best_info.num_points = rec_.NumPoints();
  summary_.initial_pair = best_info;
  GlobalBundleAdjust();
  FilterAll();
  progress_.Advance(2);
}

double Mapper::MaxTriangulationAngleDeg(const Track& track) {
  std::vector<Eigen::Vector3d> centers;
  for (std::size_t e = 0; e < track.elements.size(); ++e) {
    if (track.in_point[e]) centers.push_back(Center(track.elements[e].image));
  }
  double best = 0.0;
  const std::size_t n = std::min<std::size_t>(centers.size(), 24);
  for (std::size_t a = 0; a < n; ++a) {
    for (std::size_t b = a + 1; b < centers.size(); ++b) {
      best = std::max(best, TriangulationAngleDeg(centers[a], centers[b], track.point_in_world));
    }
  }
  return best;
}

std::optional<Mapper::Consensus> Mapper::FindConsensus(const Track& track) {
  std::vector<std::size_t> obs;
  for (std::size_t e = 0; e < track.elements.size(); ++e) {
    const TrackElement& el = track.elements[e];
    if (Image(el.image).registered &&
        Image(el.image).normalized[static_cast<std::size_t>(el.keypoint)].allFinite()) {
      obs.push_back(e);
    }
  }
  if (obs.size() < 2) return std::nullopt;
  const auto inliers_of = [&](const Eigen::Vector3d& X) {
    std::vector<std::size_t> in;
    for (std::size_t e : obs) {
      if (Fits(X, track.elements[e])) in.push_back(e);
    }
    return in;
  };
  const auto dlt = [&](const std::vector<std::size_t>& use) -> std::optional<Eigen::Vector3d> {
    std::vector<geometry::Matrix3x4d> P;
    std::vector<Eigen::Vector2d> x;
    for (std::size_t e : use) {
      const TrackElement& el = track.elements[e];
      P.push_back(Image(el.image).cam_from_world.ToMatrix3x4());
      x.push_back(Image(el.image).normalized[static_cast<std::size_t>(el.keypoint)]);
    }
    return TriangulatePoint(P, x);
  };
  std::vector<std::size_t> best_inliers;
  if (const auto X = dlt(obs)) best_inliers = inliers_of(*X);
  if (best_inliers.size() < obs.size()) {
    // Some observation is wrong: try every pair of views (capped) and keep the largest consensus.
    const std::size_t n = std::min<std::size_t>(obs.size(), 12);
    for (std::size_t a = 0; a < n; ++a) {
      for (std::size_t b = a + 1; b < n; ++b) {
        const auto X = dlt({obs[a], obs[b]});
        if (!X) continue;
        auto in = inliers_of(*X);
        if (in.size() > best_inliers.size()) best_inliers = std::move(in);
      }
    }
  }
  if (best_inliers.size() < 2) return std::nullopt;
  const auto X = dlt(best_inliers);
  if (!X) return std::nullopt;
  Consensus c{*X, inliers_of(*X)};
  if (c.inliers.size() < 2) return std::nullopt;
  return c;
}

bool Mapper::AdoptConsensus(Track& track, const Consensus& c) {
  const Eigen::Vector3d old_point = track.point_in_world;
  const std::vector<char> old_in = track.in_point;
  std::fill(track.in_point.begin(), track.in_point.end(), 0);
  for (std::size_t e : c.inliers) track.in_point[e] = 1;
  track.point_in_world = c.point;
  if (MaxTriangulationAngleDeg(track) < options_.min_tri_angle_deg) {
    track.point_in_world = old_point;
    track.in_point = old_in;
    return false;
  }
  return true;
}

bool Mapper::TriangulateTrack(int t, bool two_view) {
  Track& track = TrackAt(t);
  if (options_.ignore_two_view_tracks && !two_view && track.elements.size() < 3) return false;
  const auto c = FindConsensus(track);
  if (!c || !AdoptConsensus(track, *c)) return false;
  track.triangulated = true;
  return true;
}

std::size_t Mapper::TriangulateImage(int i, bool two_view) {
  std::size_t added = 0;
  for (int t : Image(i).track_of_keypoint) {
    if (t < 0 || TrackAt(t).triangulated) continue;
    if (TriangulateTrack(t, two_view)) ++added;
  }
  return added;
}

void Mapper::ContinueTracks(int i) {
  const SfmImage& image = Image(i);
  for (std::size_t k = 0; k < image.keypoints.size(); ++k) {
    const int t = image.track_of_keypoint[k];
    if (t < 0 || !TrackAt(t).triangulated) continue;
    Track& track = TrackAt(t);
    for (std::size_t e = 0; e < track.elements.size(); ++e) {
      if (track.elements[e].image == i && Fits(track.point_in_world, track.elements[e])) {
        track.in_point[e] = 1;
      }
    }
  }
}

std::vector<int> Mapper::RankCandidates() {
  std::vector<std::pair<double, int>> scored;
  for (std::size_t i = 0; i < rec_.images.size(); ++i) {
    const SfmImage& image = rec_.images[i];
    if (image.registered) continue;
    const geometry::Camera& camera = rec_.CameraOf(image);
    std::set<int> cells[3];
    int visible = 0;
    for (std::size_t k = 0; k < image.keypoints.size(); ++k) {
      const int t = image.track_of_keypoint[k];
      if (t < 0 || !TrackAt(t).triangulated) continue;
      ++visible;
      for (int l = 0; l < 3; ++l) {
        const int dim = 2 << l;  // 2, 4, 8 cells per side
        const int cx = std::clamp(static_cast<int>(image.keypoints[k].x() / camera.width * dim), 0, dim - 1);
        const int cy = std::clamp(static_cast<int>(image.keypoints[k].y() / camera.height * dim), 0, dim - 1);
        cells[l].insert(cy * dim + cx);
      }
    }
    if (visible < options_.abs_pose_min_num_inliers) continue;
    // COLMAP-like visibility pyramid: occupied cells weighted by the level's resolution.
    double score = 0.0;
    for (int l = 0; l < 3; ++l) score += static_cast<double>(cells[l].size()) * (2 << l);
    scored.emplace_back(score + 1e-6 * visible, static_cast<int>(i));
  }
  std::stable_sort(scored.begin(), scored.end(),
                   [](const auto& a, const auto& b) { return a.first > b.first; });
  std::vector<int> order;
  for (const auto& s : scored) order.push_back(s.second);
  return order;
}

bool Mapper::RegisterImage(int i) {
  SfmImage& image = Image(i);
  std::vector<Eigen::Vector2d> x;
  std::vector<Eigen::Vector3d> X;
  for (std::size_t k = 0; k < image.keypoints.size(); ++k) {
    const int t = image.track_of_keypoint[k];
    if (t < 0 || !TrackAt(t).triangulated || !image.normalized[k].allFinite()) continue;
    x.push_back(image.normalized[k]);
    X.push_back(TrackAt(t).point_in_world);
  }
  if (static_cast<int>(x.size()) < options_.abs_pose_min_num_inliers) return false;
  RansacOptions ransac;
  ransac.max_error = options_.abs_pose_max_error_px / Focal(i);
  ransac.seed = options_.seed + ransac_calls_++;
  const auto pose = EstimateAbsolutePose(x, X, ransac);
  if (!pose) return false;
  if (static_cast<int>(pose->num_inliers) < options_.abs_pose_min_num_inliers ||
      static_cast<double>(pose->num_inliers) <
          options_.abs_pose_min_inlier_ratio * static_cast<double>(x.size())) {
    return false;
  }
  image.cam_from_world = pose->cam_from_world;
  image.registered = true;
  return true;
}

std::set<int> Mapper::TracksOf(const std::vector<int>& images) {
  std::set<int> out;
  for (int i : images) {
    for (int t : Image(i).track_of_keypoint) {
      if (t >= 0 && TrackAt(t).triangulated) out.insert(t);
    }
  }
  return out;
}

std::size_t Mapper::Filter(const std::set<int>& tracks) {
  std::size_t removed = 0;
  for (int t : tracks) {
    Track& track = TrackAt(t);
    if (!track.triangulated) continue;
    for (std::size_t e = 0; e < track.elements.size(); ++e) {
      if (!track.in_point[e]) continue;
      const TrackElement& el = track.elements[e];
      if (!InFront(Image(el.image).cam_from_world, track.point_in_world) ||
          ReprojectionErrorPx(rec_, track, el) > options_.max_reproj_error_px) {
        track.in_point[e] = 0;
        ++removed;
      }
    }
    if (track.NumObservations() < 2 || MaxTriangulationAngleDeg(track) < options_.min_tri_angle_deg) {
      removed += track.NumObservations();
      std::fill(track.in_point.begin(), track.in_point.end(), 0);
      track.triangulated = false;
    }
  }
  summary_.num_filtered_observations += removed;
  return removed;
}

// The initial pair's points that no third image ever saw: they started the model, but a track of
// two images only has no third view to check it, the reason such tracks are not triangulated
// elsewhere. On a 12-image synthetic face they were 258 of 4,180 points (COLMAP kept 17 two-view
// points on the same database).
void Mapper::DropTwoViewPoints() {
  for (Track& track : rec_.tracks) {
    if (!track.triangulated || track.elements.size() >= 3) continue;
    std::fill(track.in_point.begin(), track.in_point.end(), 0);
    track.triangulated = false;
    ++summary_.num_two_view_points_dropped;
  }
}

std::size_t Mapper::FilterAll() {
  std::set<int> all;
  for (std::size_t t = 0; t < rec_.tracks.size(); ++t) all.insert(static_cast<int>(t));
  return Filter(all);
}

void Mapper::FindTrackLinks() {
  for (const ImagePair& pair : rec_.pairs) {
    for (const io::ColmapMatch& m : pair.matches) {
      const TrackElement a{pair.image1, static_cast<int>(m.point2D_idx1)};
      const TrackElement b{pair.image2, static_cast<int>(m.point2D_idx2)};
      const int ta = Image(a.image).track_of_keypoint[static_cast<std::size_t>(a.keypoint)];
      const int tb = Image(b.image).track_of_keypoint[static_cast<std::size_t>(b.keypoint)];
      if (ta >= 0 && tb >= 0 && ta != tb) links_.emplace_back(a, b);
    }
  }
}

void Mapper::MoveElement(int from, std::size_t e, int to, bool in_point) {
  Track& source = TrackAt(from);
  Track& target = TrackAt(to);
  const TrackElement el = source.elements[e];
  target.elements.push_back(el);
  target.in_point.push_back(in_point ? 1 : 0);
  Image(el.image).track_of_keypoint[static_cast<std::size_t>(el.keypoint)] = to;
  source.elements.erase(source.elements.begin() + static_cast<std::ptrdiff_t>(e));
  source.in_point.erase(source.in_point.begin() + static_cast<std::ptrdiff_t>(e));
}

bool Mapper::Fits(const Eigen::Vector3d& X, const TrackElement& el) {
  Track probe;
  probe.point_in_world = X;
  return InFront(Image(el.image).cam_from_world, X) &&
         ReprojectionErrorPx(rec_, probe, el) <= options_.max_reproj_error_px;
}

std::size_t Mapper::MergeAndCompleteTracks() {
  const auto fits = [&](const Eigen::Vector3d& X, const TrackElement& el) {
    return Image(el.image).registered && Fits(X, el);
  };
  std::size_t changed = 0;
  for (const auto& [a, b] : links_) {
    int ta = Image(a.image).track_of_keypoint[static_cast<std::size_t>(a.keypoint)];
    int tb = Image(b.image).track_of_keypoint[static_cast<std::size_t>(b.keypoint)];
    if (ta < 0 || tb < 0 || ta == tb) continue;
    if (!TrackAt(ta).triangulated) std::swap(ta, tb);
    Track& A = TrackAt(ta);
    Track& B = TrackAt(tb);
    if (!A.triangulated) continue;
    if (B.triangulated) {
      // Merge: the mean of the two points weighted by their observations (COLMAP's rule).
      const double na = static_cast<double>(A.NumObservations());
      const double nb = static_cast<double>(B.NumObservations());
      const Eigen::Vector3d X = (na * A.point_in_world + nb * B.point_in_world) / (na + nb);
      bool all_fit = true;
      for (const Track* t : {&A, &B}) {
        for (std::size_t e = 0; e < t->elements.size() && all_fit; ++e) {
          if (t->in_point[e]) all_fit = fits(X, t->elements[e]);
        }
      }
      if (!all_fit) continue;
      A.point_in_world = X;
      changed += B.elements.size();
      while (!B.elements.empty()) MoveElement(tb, B.elements.size() - 1, ta, false);
      // Every observation that fits the merged point is in it.
      for (std::size_t e = 0; e < A.elements.size(); ++e) A.in_point[e] = fits(X, A.elements[e]);
      B.triangulated = false;
    } else {
      // Completion: B's observations that fit A's point move to A.
      for (std::size_t e = B.elements.size(); e-- > 0;) {
        if (!fits(A.point_in_world, B.elements[e])) continue;
        MoveElement(tb, e, ta, true);
        ++changed;
      }
    }
  }
  return changed;
}

std::size_t Mapper::Retriangulate() {
  std::size_t count = 0;
  for (std::size_t t = 0; t < rec_.tracks.size(); ++t) {
    Track& track = rec_.tracks[t];
    if (track.triangulated) {
      // Re-admit observations that fit the adjusted point.
      std::size_t left_out = 0;
      for (std::size_t e = 0; e < track.elements.size(); ++e) {
        const TrackElement& el = track.elements[e];
        if (track.in_point[e] || !Image(el.image).registered) continue;
        if (Fits(track.point_in_world, el)) {
          track.in_point[e] = 1;
        } else {
          ++left_out;
        }
      }
      // A point made from its first few views can be wrong while the track's other views agree
      // on another point: a larger consensus of all its registered views then replaces it. Tried
      // only where at least half as many views are left out as the point holds (a well-held
      // point with a few wrong matches left out keeps its place): on the 60-image synthetic
      // capture, trying every point with one left out cost 40 % of the mapper's time for 12 %
      // more points made again; on a 12-image synthetic face it made 264 points again, 172 with
      // the rule, for the same track length within 0.03 %.
      if (options_.retriangulate_points && left_out > 0 && 2 * left_out >= track.NumObservations()) {
        const auto c = FindConsensus(track);
        if (c && c->inliers.size() > track.NumObservations() && AdoptConsensus(track, *c)) {
          ++summary_.num_points_retriangulated_whole;
        }
      }
    } else if (TriangulateTrack(static_cast<int>(t))) {
      ++count;
    }
  }
  summary_.num_retriangulated += count;
  summary_.num_merged_observations += MergeAndCompleteTracks();
  return count;
}

void Mapper::LocalBundleAdjust(int i) {
  // Neighbours: the registered images sharing the most points with image i.
  std::map<int, int> shared;
  for (int t : Image(i).track_of_keypoint) {
    if (t < 0 || !TrackAt(t).triangulated) continue;
    const Track& track = TrackAt(t);
    for (std::size_t e = 0; e < track.elements.size(); ++e) {
      if (track.in_point[e] && track.elements[e].image != i) ++shared[track.elements[e].image];
    }
  }
  std::vector<std::pair<int, int>> ranked;
  for (const auto& [image, count] : shared) ranked.emplace_back(count, image);
  std::stable_sort(ranked.begin(), ranked.end(),
                   [](const auto& a, const auto& b) { return a.first > b.first; });
  BundleAdjustmentConfig config;
  config.variable_images.push_back(i);
  for (const auto& r : ranked) {
    if (static_cast<int>(config.variable_images.size()) >= options_.local_ba_num_images) break;
    config.variable_images.push_back(r.second);
  }
  config.constant_images.push_back(init1_);
  config.scale_image = init2_;
  BundleAdjustmentOptions ba = options_.ba;
  ba.max_iterations = options_.local_ba_max_iterations;
  ba.function_tolerance = options_.growth_ba_function_tolerance;
  // Intrinsics are refined only in global adjustment (a local window would bias them).
  ba.refine_focal_length = ba.refine_principal_point = ba.refine_distortion = false;
  const auto result = BundleAdjust(config, ba, &rec_);
  ++summary_.local_ba_runs;
  summary_.local_ba_iterations += result.iterations;
  summary_.local_ba_seconds += result.seconds;
  const auto start = Clock::now();
  Filter(TracksOf(config.variable_images));
  summary_.triangulation_seconds += Seconds(start);
}

void Mapper::GlobalBundleAdjust(bool final, bool last) {
  BundleAdjustmentConfig config;
  for (std::size_t i = 0; i < rec_.images.size(); ++i) {
    if (rec_.images[i].registered) config.variable_images.push_back(static_cast<int>(i));
  }
  config.constant_images.push_back(init1_);
  config.scale_image = init2_;
  BundleAdjustmentOptions ba = options_.ba;
  ba.loss = options_.global_ba_loss;
  ba.max_iterations = options_.global_ba_max_iterations;
  ba.function_tolerance =
      final ? options_.final_ba_function_tolerance : options_.growth_ba_function_tolerance;
  ba.estimate_intrinsics_std = last;
  if (refine_principal_point_) ba.refine_principal_point = true;
  const auto result = BundleAdjust(config, ba, &rec_);
  if (last) {
    summary_.intrinsics_std = result.intrinsics_std;
    summary_.intrinsics_std_seconds = result.std_seconds;
  }
  ++summary_.global_ba_runs;
  summary_.global_ba_iterations += result.iterations;
  summary_.global_ba_seconds += result.seconds;
  if (!result.usable) summary_.warnings.push_back("global bundle adjustment: " + result.message);
}

void Mapper::TryFullCameraModel() {
  using geometry::CameraModel;
  std::vector<std::uint32_t> tried;
  std::map<std::uint32_t, std::string> verdict;
  for (const auto& [id, camera] : rec_.cameras) {
    if (camera.model != CameraModel::kSimpleRadial && camera.model != CameraModel::kRadial) continue;
    // Adding parameters never shrinks the (linearised) standard deviation of those already
    // there: a focal length the simpler camera leaves poorly determined stays so.
    const double simple = FocalStdRelative(id);
    if (simple <= options_.full_camera_max_focal_std) {
      tried.push_back(id);
    } else {
      verdict[id] = std::isfinite(simple) ? "not tried: " + FocalStdText(simple) + " already"
                                          : "not tried: the focal length's precision could not be estimated";
    }
  }
  if (tried.empty()) {
    summary_.full_camera_model = verdict;
    return;
  }
  // The model as it was, to go back to (copied only when a camera is tried).
  const Reconstruction before = rec_;
  const MapperSummary summary_before = summary_;
  for (std::uint32_t id : tried) {
    geometry::Camera& camera = rec_.cameras.at(id);
    const std::vector<double> p = camera.params;  // f, cx, cy, k1 [, k2]
    geometry::Camera full = geometry::Camera::Create(CameraModel::kOpenCV, p[0], camera.width, camera.height);
    full.params = {p[0], p[0], p[1], p[2], p[3], camera.model == CameraModel::kRadial ? p[4] : 0.0, 0.0, 0.0};
    camera = full;
  }
  rec_.ComputeNormalized();
  refine_principal_point_ = true;
  GlobalBundleAdjust(true);
  FilterAll();
  GlobalBundleAdjust(true, true);
  refine_principal_point_ = false;
  bool keep = true;
  for (std::uint32_t id : tried) {
    const double relative = FocalStdRelative(id);
    const bool fine = relative <= options_.full_camera_max_focal_std;
    verdict[id] = fine ? "kept" : "not kept: " + FocalStdText(relative);
    keep = keep && fine;
  }
  if (!keep) {
    rec_ = before;
    summary_ = summary_before;
    for (std::uint32_t id : tried) {
      if (verdict[id] == "kept") verdict[id] = "not kept: another camera was refused";
    }
  }
  summary_.full_camera_model = verdict;
}

double Mapper::SquaredErrorSum(double* degrees_of_freedom) const {
  double sum = 0.0, observations = 0.0, points = 0.0;
  for (const Track& track : rec_.tracks) {
    if (!track.triangulated) continue;
    points += 1.0;
    for (std::size_t e = 0; e < track.elements.size(); ++e) {
      if (!track.in_point[e]) continue;
      const double error = ReprojectionErrorPx(rec_, track, track.elements[e]);
      sum += error * error;
      observations += 1.0;
    }
  }
  if (degrees_of_freedom == nullptr) return sum;
  double intrinsics = 0.0;
  for (const auto& [id, camera] : rec_.cameras) intrinsics += static_cast<double>(camera.params.size());
  // Two residuals an observation; three unknowns a point, six a pose, less the similarity gauge.
  *degrees_of_freedom = 2.0 * observations - 3.0 * points -
                        6.0 * static_cast<double>(rec_.NumRegistered()) - intrinsics + 7.0;
  return sum;
}

void Mapper::TryRadialCameraModel() {
  using geometry::CameraModel;
  std::vector<std::uint32_t> tried;
  for (const auto& [id, camera] : rec_.cameras) {
    if (camera.model == CameraModel::kSimpleRadial) tried.push_back(id);
  }
  if (tried.empty() || !options_.ba.refine_distortion) return;
  const Reconstruction before = rec_;
  const MapperSummary summary_before = summary_;
  const double simple = SquaredErrorSum();
  for (std::uint32_t id : tried) {
    geometry::Camera& camera = rec_.cameras.at(id);
    const std::vector<double> p = camera.params;  // f, cx, cy, k1
    camera.model = CameraModel::kRadial;
    camera.params = {p[0], p[1], p[2], p[3], 0.0};
  }
  rec_.ComputeNormalized();
  // The same observations as the simpler camera's sum: no filtering before the comparison.
  GlobalBundleAdjust(true);
  double dof_radial = 0.0;
  const double radial = SquaredErrorSum(&dof_radial);
  const double chi2 = dof_radial > 0 && radial > 0 ? (simple - radial) / (radial / dof_radial) : 0.0;
  const bool keep = chi2 > options_.radial_camera_min_chi2;
  std::map<std::uint32_t, std::string> verdict;
  for (std::uint32_t id : tried) {
    char text[160];
    std::snprintf(text, sizeof text, "%s: k2 %.4g, squared error %.6g -> %.6g px^2, chi-square %.1f (%s %.2f)",
                  keep ? "kept" : "not kept", rec_.cameras.at(id).params[4], simple, radial, chi2,
                  keep ? "above" : "at most", options_.radial_camera_min_chi2);
    verdict[id] = text;
  }
  if (keep) {
    FilterAll();
    GlobalBundleAdjust(true, true);
  } else {
    rec_ = before;
    summary_ = summary_before;
  }
  summary_.radial_camera_model = verdict;
}

double Mapper::FocalStdRelative(std::uint32_t camera_id) const {
  const auto it = summary_.intrinsics_std.find(camera_id);
  if (it == summary_.intrinsics_std.end() || it->second.empty()) return std::numeric_limits<double>::infinity();
  return it->second[0] / rec_.cameras.at(camera_id).params[0];
}

std::string Mapper::FocalStdText(double relative) {
  char text[64];
  std::snprintf(text, sizeof text, "focal length +-%.3f %%", 100 * relative);
  return text;
}

MapperSummary Mapper::Run() {
  progress_.Start("register images", rec_.images.size());
  FindTrackLinks();
  ChooseAndRegisterInitialPair();
  std::vector<int> failures(rec_.images.size(), 0);
  std::size_t registered_at_last_global = rec_.NumRegistered();
  while (true) {
    if (progress_.Cancelled()) throw Error("cancelled");
    auto start = Clock::now();
    int next = -1;
    for (int i : RankCandidates()) {
      if (failures[static_cast<std::size_t>(i)] >= options_.max_registration_trials) continue;
      if (RegisterImage(i)) {
        next = i;
        break;
      }
      ++failures[static_cast<std::size_t>(i)];
    }
    summary_.registration_seconds += Seconds(start);
    if (next < 0) break;
    progress_.Advance();
    start = Clock::now();
    ContinueTracks(next);
    TriangulateImage(next);
    summary_.triangulation_seconds += Seconds(start);
    LocalBundleAdjust(next);
    const std::size_t n = rec_.NumRegistered();
    if (static_cast<double>(n) >= options_.global_ba_images_ratio * static_cast<double>(registered_at_last_global) ||
        static_cast<int>(n - registered_at_last_global) >= options_.global_ba_min_new_images) {
      GlobalBundleAdjust();
      start = Clock::now();
      FilterAll();
      Retriangulate();
      summary_.triangulation_seconds += Seconds(start);
      registered_at_last_global = n;
      // Images that failed before may succeed on the grown model.
      std::fill(failures.begin(), failures.end(), 0);
    }
  }
  progress_.Finish();
  // With two images the initial pair's points are the whole model: no third view could check them.
  if (options_.ignore_two_view_tracks && rec_.NumRegistered() > 2) DropTwoViewPoints();
  for (int round = 0; round < std::max(1, options_.retriangulate_rounds); ++round) {
    auto start = Clock::now();
    Retriangulate();
    summary_.triangulation_seconds += Seconds(start);
    GlobalBundleAdjust(true);
    start = Clock::now();
    FilterAll();
    summary_.triangulation_seconds += Seconds(start);
  }
  GlobalBundleAdjust(true, true);
  if (options_.try_full_camera_model && options_.ba.refine_focal_length) TryFullCameraModel();
  if (options_.try_radial_camera_model && options_.ba.refine_focal_length) TryRadialCameraModel();
  for (Track& track : rec_.tracks) {
    if (!track.triangulated) continue;
    double sum = 0.0;
    std::size_t n = 0;
    for (std::size_t e = 0; e < track.elements.size(); ++e) {
      if (!track.in_point[e]) continue;
      sum += ReprojectionErrorPx(rec_, track, track.elements[e]);
      ++n;
    }
    track.mean_error_px = n ? sum / static_cast<double>(n) : -1.0;
  }
  for (const SfmImage& image : rec_.images) {
    if (!image.registered) summary_.unregistered_images.push_back(image.name);
  }
  return summary_;
}

}  // namespace

bool MapperOptions::Check(std::string* why) const {
  const auto fail = [&](const std::string& w) {
    *why = w;
    return false;
  };
  if (min_num_matches < 5) return fail("--min-num-matches must be at least 5");
  if (init_min_num_inliers < 5) return fail("--init-min-inliers must be at least 5");
  if (!(init_min_tri_angle_deg >= 0 && init_min_tri_angle_deg < 90)) return fail("--init-min-angle must be in [0, 90) deg");
  if (!(max_reproj_error_px > 0)) return fail("--max-reproj-error must be positive");
  if (!(abs_pose_max_error_px > 0)) return fail("--pnp-max-error must be positive");
  if (!(essential_max_error_px > 0)) return fail("--essential-max-error must be positive");
  if (!(min_tri_angle_deg >= 0 && min_tri_angle_deg < 90)) return fail("--min-tri-angle must be in [0, 90) deg");
  if (abs_pose_min_num_inliers < 4) return fail("--pnp-min-inliers must be at least 4");
  if (local_ba_num_images < 1) return fail("--local-ba-images must be at least 1");
  if (!(global_ba_images_ratio > 1.0)) return fail("--global-ba-ratio must be above 1");
  if (!(growth_ba_function_tolerance > 0.0) || !(growth_ba_function_tolerance < 1.0)) {
    return fail("--ba-growth-tolerance must lie between 0 and 1");
  }
  if (!(final_ba_function_tolerance > 0.0) || !(final_ba_function_tolerance < 1.0)) {
    return fail("--ba-final-tolerance must lie between 0 and 1");
  }
  return ba.Check(why);
}

MapperSummary RunIncrementalMapper(const MapperOptions& options, core::Progress& progress,
                                   Reconstruction* reconstruction) {
  std::string why;
  if (!options.Check(&why)) throw UsageError(why);
  if (reconstruction->images.size() < 2) {
    throw Error("structure from motion needs at least two images; the database holds " +
                std::to_string(reconstruction->images.size()));
  }
  Mapper mapper(options, progress, reconstruction);
  return mapper.Run();
}

}  // namespace tk::sfm
