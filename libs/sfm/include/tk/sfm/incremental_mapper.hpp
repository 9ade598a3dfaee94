// Incremental structure from motion ([face-blasting] §2.5(1)): initial pair by the essential matrix,
// then one image at a time by PnP, triangulation of the new tracks, local bundle adjustment after
// each registration and global adjustment as the model grows and at the end, with outlier
// filtering by reprojection error and triangulation angle and retriangulation of the tracks that
// failed earlier.
//
// Works on a Reconstruction whose images, keypoints, cameras and pairs are filled and whose tracks
// were built (BuildTracks). Failure: throws tk::Error with what to do when there is no pair with
// enough verified matches or no pair passes the initial-pair tests; images that cannot be
// registered are left unregistered and listed in the summary (the model split).
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "tk/core/progress.hpp"
#include "tk/sfm/bundle_adjustment.hpp"
#include "tk/sfm/reconstruction.hpp"

namespace tk::sfm {

// The refined focal length is poorly determined above this relative standard deviation (sfm
// warns, and a fuller camera is not kept). The relative error of the focal length goes almost one
// to one into the distance of the cameras from a near-flat face, so into the model's scale: at
// 0.2 % the 2-sigma band stays inside a 0.5 % scale tolerance. On the synthetic 12-image face
// (docs/sfm.md) straight views gave 0.39 % (true error 0.73 %), views turned 15 deg toward the
// middle 0.04 % (true error 0.01 %).
inline constexpr double kMaxFocalStdRelative = 0.002;

struct MapperOptions {
  int min_num_matches = 15;            // pairs with fewer verified matches are ignored
  // Initial pair.
  int init_min_num_inliers = 100;      // essential-matrix inliers
  double init_min_tri_angle_deg = 4.0; // median triangulation angle of the pair's points
  double init_max_homography_ratio = 0.95;  // H inliers / E inliers above this: no baseline
  int init_max_pairs_tried = 40;       // candidate pairs, most matches first
  std::optional<std::pair<std::string, std::string>> init_pair;  // image names given by the user
  // Registration.
  double abs_pose_max_error_px = 8.0;  // PnP RANSAC threshold
  int abs_pose_min_num_inliers = 30;
  double abs_pose_min_inlier_ratio = 0.25;
  int max_registration_trials = 2;     // failed PnP attempts per image before it is given up
  // Triangulation and filtering.
  double max_reproj_error_px = 4.0;    // an observation further from its point is an outlier
  double min_tri_angle_deg = 1.5;      // a point seen under less (max over its views) is dropped
  // Tracks that only two images share are not triangulated, except between the initial pair
  // (COLMAP's tri_ignore_two_view_tracks): no third view checks them, and they add points and
  // bundle-adjustment time but little constraint.
  bool ignore_two_view_tracks = true;
  double essential_max_error_px = 4.0; // RANSAC threshold of the initial essential matrix
  // Bundle adjustment.
  int local_ba_num_images = 6;         // the new image and its best-connected neighbours
  double global_ba_images_ratio = 1.1; // global BA when the model grew by this factor
  int global_ba_min_new_images = 5;    // ... or by this many images
  int local_ba_max_iterations = 25;
  int global_ba_max_iterations = 50;
  // Bundle adjustment stops once an iteration changes the cost by less than this fraction: the
  // local and global adjustments while the model grows at the first (the next registration needs
  // a good model, not a converged one), the global ones after the last registration at the
  // second; ba.function_tolerance is not used. The growth tolerance was chosen on two 12-image
  // synthetic faces and a 60-image synthetic capture (1e-3 against 1e-6: the mapper's time down
  // by a third to a half, the camera centres within 0.2 % of their error) and held on a third
  // face. A final 1e-5 saved another 0.4 s on the faces but left a held-out face's centres 33 %
  // worse (a near-planar face seen straight on converges slowly along its focal-distance valley).
  double growth_ba_function_tolerance = 1e-3;
  double final_ba_function_tolerance = 1e-6;
  int retriangulate_rounds = 2;        // final rounds of retriangulation + global BA
  // Retriangulation also makes a triangulated point anew when a larger consensus of its
  // track's registered views agrees on another point (COLMAP leaves such a point as it is).
  bool retriangulate_points = true;
  // After the last adjustment, a SIMPLE_RADIAL or RADIAL camera whose intrinsics are refined is
  // tried as OPENCV (fx, fy, the principal point, k1, k2, p1, p2, all refined) and kept when its
  // focal length's relative standard deviation stays within full_camera_max_focal_std: a guessed
  // camera holds the principal point at the image centre, which turns every camera by the
  // angle the offset subtends, and only views that determine the focal length determine it too.
  bool try_full_camera_model = false;
  double full_camera_max_focal_std = kMaxFocalStdRelative;
  // Then (or when the OPENCV camera was not kept) a SIMPLE_RADIAL camera whose intrinsics are
  // refined is tried as RADIAL (k2 added) on the same observations, and kept when k2 lowers the
  // squared reprojection error by more than chance would: (SSR_simple - SSR_radial) / sigma^2
  // above radial_camera_min_chi2, sigma^2 = SSR_radial / its degrees of freedom. A lens with a
  // fourth-order term leaves SIMPLE_RADIAL's residuals in the image corners, and the focal length
  // then bends to fit them. The level is stricter than a textbook 0.001 (10.83) since real
  // residuals carry more than a lens's radial terms: on a real two-photo pair (289 points) 0.001
  // kept k1 = 0.074 with k2 = -0.109 at 11.9, a fit to noise (docs/sfm.md).
  bool try_radial_camera_model = false;
  double radial_camera_min_chi2 = 23.93;  // chi-square, one degree of freedom, p = 1e-6
  BundleAdjustmentOptions ba;  // ba.loss: the local adjustments' loss
  // The global adjustments' loss. Their observations all passed a max_reproj_error_px check
  // (at triangulation and after the local adjustments), so least squares weighs every one alike;
  // a robust loss there weighs down the image corners, where a camera model short of the lens
  // leaves residuals of about a pixel, and the focal length then rests on the image centre.
  // Chosen on 11 synthetic faces, held on 3 more and a 60-image capture (docs/sfm.md).
  RobustLoss global_ba_loss = RobustLoss::kTrivial;
  std::uint64_t seed = 1;

  bool Check(std::string* why) const;
};

struct InitialPairInfo {
  std::string image1, image2;
  std::size_t num_matches = 0;
  std::size_t num_essential_inliers = 0;
  double homography_ratio = 0.0;
  double median_tri_angle_deg = 0.0;
  std::size_t num_points = 0;
};

struct MapperSummary {
  InitialPairInfo initial_pair;
  std::vector<std::string> unregistered_images;  // non-empty: the model split
  int local_ba_runs = 0;
  int global_ba_runs = 0;
  int local_ba_iterations = 0;
  int global_ba_iterations = 0;
  double local_ba_seconds = 0.0;
  double global_ba_seconds = 0.0;
  double registration_seconds = 0.0;   // PnP
  double triangulation_seconds = 0.0;  // triangulation, filtering, retriangulation
  std::size_t num_filtered_observations = 0;
  std::size_t num_retriangulated = 0;
  // Points made anew from a larger consensus of their track's views.
  std::size_t num_points_retriangulated_whole = 0;
  // Observations that moved to another point by track merging and completion.
  std::size_t num_merged_observations = 0;
  std::size_t num_two_view_points_dropped = 0;  // the initial pair's, at the end (ignore_two_view_tracks)
  // When intrinsics are refined: after the last global adjustment, camera id -> the standard
  // deviation of each intrinsic (BundleAdjustmentSummary::intrinsics_std).
  std::map<std::uint32_t, std::vector<double>> intrinsics_std;
  // try_full_camera_model: "kept", or why not ("focal length +-x %"), per camera tried.
  std::map<std::uint32_t, std::string> full_camera_model;
  // try_radial_camera_model: "kept: ..." or "not kept: ...", with k2 and the test statistic.
  std::map<std::uint32_t, std::string> radial_camera_model;
  double intrinsics_std_seconds = 0.0;
  std::vector<std::string> warnings;
};

MapperSummary RunIncrementalMapper(const MapperOptions& options, core::Progress& progress,
                                   Reconstruction* reconstruction);

}  // namespace tk::sfm
