// SIFT features, nearest-neighbour matching with a kd-tree / best-bin-first search, Lowe's ratio
// test and RANSAC geometric verification ([face-blasting] §2.4.1-2.4.3, Table 2), written as a COLMAP
// 3.8 database (tk/io/colmap_database.hpp) so `colmap mapper` reconstructs from it.
//
// - Features: cv::SIFT (Lowe 2004), max_features detections (the largest scales first, or the
//   strongest responses), each at up to max_orientations orientations; descriptors stored
//   as COLMAP stores them (uint8, unit norm x 512): RootSIFT by default (L1-normalise, square
//   root, x 512; COLMAP's L1_ROOT), plain SIFT optional. Keypoints in COLMAP's pixel convention
//   (OpenCV's + 0.5), after removing OpenCV 4.6 SIFT's +0.25 px bias (its 2x upsampled first
//   octave), affine shape from the scale (size / 2) and orientation.
// - Search (per pair, queries of image 1 against image 2):
//     brute   exact (default): one matrix of descriptor dot products (GEMM, as COLMAP 3.8's CPU
//             matcher), both directions from it;
//     kdtree  exact, one kd-tree with unlimited checks (FLANN KDTreeIndex, checks = -1);
//     bbf     approximate best-bin-first: `trees` randomized kd-trees, at most `checks` leaves
//             (FLANN), as §2.4.2 describes.
//   Two nearest neighbours; ratio test on descriptor angles (COLMAP's) or L2 distances; optional
//   mutual check (the nearest neighbour of the match in image 1 must be the query).
// - Verification: OpenCV USAC (MSAC score, inner local optimisation) for the fundamental matrix
//   and a homography, the essential matrix when a calibrated camera is given (undistorted,
//   normalised points), E refined on its inliers (Sampson error, Levenberg-Marquardt:
//   tk::sfm::RefineRelativePose). Inliers are counted with COLMAP's residuals (Sampson distance,
//   H transfer error) against max_error_px. COLMAP's configuration rules (calibrated when E
//   explains >= 95 % of F's inliers; planar when H inliers / F or E inliers > 0.8). Pairs below
//   min_inliers get no verified matches (COLMAP writes them with config 1 too). Optional guided
//   matching afterwards.
// - Randomness: the kd-trees' randomisation from `seed`; RANSAC from PairSeed(seed, ids) per pair
//   (USAC's randomGeneratorState; OpenCV's classic RANSAC ignores cv::setRNGSeed), so results do
//   not depend on the thread count.
#pragma once

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "tk/core/progress.hpp"
#include "tk/io/camera_yaml.hpp"
#include "tk/io/colmap_database.hpp"
#include "tk/photo/image_list.hpp"

namespace tk::photo {

enum class NeighbourSearch { kBrute, kKdTree, kBbf };
// The ratio test on descriptor angles (COLMAP: acos of the normalised dot product) or on L2
// distances (Lowe's original). At the same 0.8 the angle test keeps more matches.
enum class RatioMetric { kAngle, kL2 };
enum class PairMode { kExhaustive, kSequential, kList };
// Which detections the --max-features budget keeps: the strongest DoG responses, or the largest
// scales first (COLMAP's SiftExtraction: "keeping larger-scale features").
enum class KeypointSelection { kResponse, kScale };

struct FeatureOptions {
  // The budget in two tiers (docs/match.md "How the defaults were chosen"): up to max_features
  // detections, of which those weaker than strong_contrast_threshold only while the total stays
  // within weak_budget. COLMAP's 8192 keeps whole octaves, 12-15 k keypoints on a 1.4 Mpx
  // photograph, so 8192 detections verified 0.41 of its inliers there; 16384 of any strength
  // cost 3.4 times the time on 1600 px faces, where weak features filled the budget; with
  // strong ones only, 480 px images lost the weak features their initial pair needs.
  int max_features = 16384;
  double strong_contrast_threshold = 0.01;
  int weak_budget = 8192;
  int octave_layers = 3;          // cv::SIFT nOctaveLayers
  // cv::SIFT's contrast threshold (OpenCV's default 0.04; 0.02 equals COLMAP's VLFeat
  // peak_threshold 0.02 / 3): 0.004 keeps weak features, which on small images add verified
  // inliers that stay correct (docs/match.md "Benchmark").
  double contrast_threshold = 0.004;
  double edge_threshold = 10.0;   // cv::SIFT, Lowe's r
  double sigma = 1.6;
  KeypointSelection selection = KeypointSelection::kScale;
  // 0: the budget counts keypoints, each orientation OpenCV assigns is one; N > 0: the budget
  // counts detections (locations and scales), each described at up to N orientations (COLMAP's
  // max_num_orientations is 2). OpenCV gives one orientation per histogram peak within 80 % of
  // the highest, 1.2-1.3 per detection on real photos; 4 keeps all but a handful, 2 lost 2-3 %
  // of the inliers on synth faces (docs/match.md "Real photographs").
  int max_orientations = 4;
  bool root_sift = true;          // COLMAP's default normalisation (L1_ROOT)
  // Domain-size pooling (Dong and Soatto 2015, DSP-SIFT): > 1 describes each keypoint at this
  // many window sizes, evenly from pooling_min_scale to pooling_max_scale times its own, and
  // averages the descriptors; 0 or 1: off. COLMAP's domain_size_pooling (off by default) uses 10
  // sizes from 1/6 to 3: 3 sizes from 0.7 to 1.4 verified more true matches on every real pair
  // and synth face tried, at a tenth of the cost (docs/match.md "Domain-size pooling").
  int pooling_scales = 3;
  double pooling_min_scale = 0.7;
  double pooling_max_scale = 1.4;
  int max_image_size_px = 0;      // > 0: images are downscaled to this longer side first
};

struct MatchOptions {
  NeighbourSearch search = NeighbourSearch::kBrute;  // exact, as COLMAP 3.8's CPU matcher
  int trees = 4;            // bbf: randomized kd-trees
  int checks = 128;         // bbf: maximum leaves visited per query
  double ratio = 0.8;       // Lowe's ratio (COLMAP's default; [face-blasting] gives no value)
  RatioMetric ratio_metric = RatioMetric::kAngle;  // COLMAP's
  bool cross_check = true;  // COLMAP's default
  double max_distance = 0;  // > 0: reject matches with descriptor distance above (L2 / 512)
  // After F/E verification, match again among keypoints consistent with the epipolar geometry
  // (COLMAP's guided_matching; off in COLMAP by default).
  // Off by default: on the bench images it adds ~20 % matches of which only ~60 % are true.
  bool guided = false;
  double guided_max_error_px = 4.0;  // candidates: Sampson distance at most this
};

struct VerifyOptions {
  double max_error_px = 4.0;  // RANSAC threshold (COLMAP's 4 px; Sampson distance for F and E)
  double confidence = 0.999;
  int max_iterations = 10000;
  int min_inliers = 15;       // COLMAP's min_num_inliers
  double planar_ratio = 0.8;  // H inliers / F inliers above: planar or panoramic
};

struct MatchRunOptions {
  FeatureOptions features;
  MatchOptions matching;
  VerifyOptions verify;
  PairMode pairs = PairMode::kExhaustive;
  int sequential_window = 5;           // kSequential: image i with i+1 .. i+window
  std::filesystem::path pair_list;     // kList: "name1 name2" per line
  std::optional<io::CameraIntrinsicsFile> camera;  // calibrated: E instead of F
  std::uint64_t seed = 1;
  int distance_histogram_bins = 32;    // matching-distance histograms in the report

  bool Check(std::string* why) const;
};

struct Summary {
  int count = 0;
  double mean = 0, median = 0, p90 = 0, max = 0;
};

// One row of Table 2 for an image pair.
struct PairStats {
  std::string name1, name2;
  std::uint32_t image_id1 = 0, image_id2 = 0;
  int tentative = 0;
  int inliers = 0;                   // verified matches written (RANSAC's + guided)
  int guided = 0;                    // of them, added by guided matching
  double inlier_ratio = 0;           // RANSAC inliers / tentative
  int config = 0;                    // COLMAP two-view configuration written
  std::string model;                 // "F", "E", "H" or "" (not verified)
  Summary ratio_before, ratio_after;         // d1 / d2
  Summary distance_before, distance_after;   // descriptor L2 / 512 (unit-norm scale)
  Summary residual_px;               // Sampson distance of the inliers [px]
};

struct MatchRun {
  std::vector<std::pair<std::string, int>> keypoints;  // per image
  std::vector<PairStats> pairs;
  std::vector<double> distance_hist_tentative, distance_hist_inliers;  // counts, [0, 1] in L2/512
  double seconds_features = 0, seconds_matching = 0;
  // Identical image files, EXIF orientation flags (ignored): one line each, for the log and report.
  std::vector<std::string> warnings;
};

// Extracts, matches, verifies and writes `database` (COLMAP 3.8; replaced atomically: written
// beside and renamed). Throws tk::Error naming the file: fewer than two images, an unreadable
// image, a pair-list line naming an unknown image, an image size unlike --camera's;
// tk::UsageError for bad options. Images of different sizes get one camera each size (as COLMAP);
// images are decoded by tk::io::ReadPhoto (stored pixel order, 16 bit scaled to 8).
MatchRun RunMatch(const MatchRunOptions& options, const std::vector<ImageInput>& images,
                  const std::filesystem::path& database,
                  core::Progress& progress = core::NullProgress());

std::string MatchResultsJsonText(const MatchRun& run, const MatchRunOptions& options);
std::string MatchPairsCsv(const MatchRun& run);

// Figures 5/6: the two images side by side, inlier matches in green, tentative matches rejected
// by RANSAC in red, from the database written by RunMatch.
void WriteMatchPairPng(const std::filesystem::path& path, const std::filesystem::path& database,
                       const ImageInput& image1, const ImageInput& image2);

// A summary of any COLMAP database (ours or COLMAP's): images, keypoints, and per verified pair
// the inlier count and configuration, as JSON. Throws tk::Error naming the file.
std::string DatabaseSummaryJsonText(const std::filesystem::path& database);

NeighbourSearch NeighbourSearchFromName(const std::string& name);
RatioMetric RatioMetricFromName(const std::string& name);

// Geometric verification of one pair's correspondences (pixels in OpenCV's convention, the k-th
// of image 1 with the k-th of image 2), as RunMatch does it: F, H (and E when `camera` is given)
// by OpenCV's USAC (MSAC score, local optimisation) seeded with `seed`; E is then refined on its
// inliers (Sampson error, Levenberg-Marquardt) and its pose recovered. `geometry.inlier_matches`
// holds (k, k) for the inlier correspondences; F, E, H are in COLMAP's pixel convention.
struct TwoViewVerification {
  io::ColmapTwoViewGeometry geometry;
  std::vector<char> inlier;  // per correspondence
  std::string model;         // "F", "E", "H" or "" (degenerate)
  std::vector<double> residuals_px;  // of the inliers: Sampson distance (F, E), transfer (H)
};
TwoViewVerification VerifyCorrespondences(const std::vector<Eigen::Vector2d>& points1_px,
                                          const std::vector<Eigen::Vector2d>& points2_px,
                                          const VerifyOptions& options,
                                          const io::CameraIntrinsicsFile* camera,
                                          std::uint64_t seed);

// The RANSAC seed of a pair: a hash of (seed, image ids), so a pair's result does not depend on
// which thread runs it or in which order.
std::uint64_t PairSeed(std::uint64_t seed, std::uint32_t image_id1, std::uint32_t image_id2);

}  // namespace tk::photo
