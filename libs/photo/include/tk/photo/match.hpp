// SIFT features, nearest-neighbour matching with a kd-tree / best-bin-first search, Lowe's ratio
// test and RANSAC geometric verification (seeds/001 §2.4.1-2.4.3, Table 2), written as a COLMAP
// 3.8 database (tk/io/colmap_database.hpp) so `colmap mapper` reconstructs from it.
//
// - Features: cv::SIFT (Lowe 2004), the strongest max_features by response; descriptors stored
//   as COLMAP stores them (uint8, L2-normalised x 512, which is what OpenCV's SIFT gives);
//   RootSIFT optional (L1-normalise, square root, x 512). Keypoints in COLMAP's pixel convention
//   (OpenCV's + 0.5), after removing OpenCV 4.6 SIFT's +0.25 px bias (its 2x upsampled first
//   octave), affine shape from the scale (size / 2) and orientation.
// - Search (per pair, queries of image 1 against image 2):
//     brute   exact, cv::BFMatcher (L2);
//     kdtree  exact, one kd-tree with unlimited checks (FLANN KDTreeIndex, checks = -1);
//     bbf     approximate best-bin-first: `trees` randomized kd-trees, at most `checks` leaves
//             (FLANN), as §2.4.2 describes.
//   Two nearest neighbours; ratio test d1 / d2 < ratio; optional mutual check (the nearest
//   neighbour of the match in image 1, searched the same way, must be the query).
// - Verification: RANSAC on the fundamental matrix (pixel threshold = epipolar distance), or on
//   the essential matrix when a calibrated camera is given (undistorted, normalised points,
//   threshold converted by the focal length), plus a homography RANSAC to flag planar pairs
//   (COLMAP's rule: H inliers / F inliers > 0.8). Pairs below min_inliers get no verified
//   matches (COLMAP writes them with config 0 too).
// - Randomness: the kd-trees' randomisation and RANSAC sampling are seeded from `seed`; indices
//   are built in image order, so results do not depend on the thread count.
#pragma once

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "tk/core/progress.hpp"
#include "tk/io/camera_yaml.hpp"
#include "tk/photo/image_list.hpp"

namespace tk::photo {

enum class NeighbourSearch { kBrute, kKdTree, kBbf };
enum class PairMode { kExhaustive, kSequential, kList };

struct FeatureOptions {
  int max_features = 8192;        // COLMAP's SiftExtraction.max_num_features
  int octave_layers = 3;          // cv::SIFT nOctaveLayers
  double contrast_threshold = 0.04;  // cv::SIFT (Lowe's 0.03 on another scale)
  double edge_threshold = 10.0;   // cv::SIFT, Lowe's r
  double sigma = 1.6;
  bool root_sift = false;
  int max_image_size_px = 0;      // > 0: images are downscaled to this longer side first
};

struct MatchOptions {
  NeighbourSearch search = NeighbourSearch::kBbf;
  int trees = 4;            // bbf: randomized kd-trees
  int checks = 128;         // bbf: maximum leaves visited per query
  double ratio = 0.8;       // Lowe's ratio (COLMAP's default; seeds/001 gives no value)
  bool cross_check = true;  // COLMAP's default
  double max_distance = 0;  // > 0: reject matches with descriptor distance above (L2 / 512)
};

struct VerifyOptions {
  double max_error_px = 4.0;  // RANSAC threshold (COLMAP's 4 px)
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
  int inliers = 0;
  double inlier_ratio = 0;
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
};

// Extracts, matches, verifies and writes `database` (COLMAP 3.8; replaced atomically: written
// beside and renamed). Throws tk::Error naming the file: unreadable image, a pair-list line naming
// an unknown image, an image size unlike --camera's; tk::UsageError for bad options.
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

}  // namespace tk::photo
