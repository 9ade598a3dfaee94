#include "tk/photo/match.hpp"

#include "tk/photo/descriptor_dots.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <numeric>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/flann.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>
#include <sstream>

#include "tk/core/atomic_file.hpp"
#include "tk/core/error.hpp"
#include "tk/core/memory.hpp"
#include "tk/core/parallel.hpp"
#include "tk/core/random.hpp"
#include "tk/core/timing.hpp"
#include "tk/io/colmap_database.hpp"
#include "tk/io/photo_image.hpp"
#include "tk/geometry/estimators.hpp"

namespace tk::photo {
namespace {

constexpr double kDescriptorScale = 512.0;  // uint8 SIFT descriptors: unit norm x 512
constexpr double kDefaultFocalFactor = 1.2;  // COLMAP's default focal: 1.2 x the longer side
constexpr int kMinPointsForF = 8;
constexpr double kOpenCVSiftUpscaleShiftPx = 0.25;

struct ImageFeatures {
  int width = 0, height = 0;
  std::vector<cv::Point2f> points_cv;  // OpenCV pixel convention, original image scale
  std::vector<io::ColmapKeypoint> keypoints;
  cv::Mat descriptors_u8;  // rows x 128
  cv::Mat descriptors_f;   // the same, float, for the searches
  std::vector<float> sq_norms;  // squared L2 norms of the descriptors (about 512^2)
  // COLMAP-convention pixels as homogeneous vectors (for guided matching): as detected, and
  // undistorted through --camera (the same when there is none).
  std::vector<Eigen::Vector3d> points_h, points_undistorted_h;
};

Summary Summarize(std::vector<double> v) {
  Summary s;
  s.count = static_cast<int>(v.size());
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  s.mean = std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
  s.median = v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
  s.p90 = v[std::min(v.size() - 1, static_cast<std::size_t>(0.9 * static_cast<double>(v.size())))];
  s.max = v.back();
  return s;
}

nlohmann::json SummaryJson(const Summary& s) {
  return {{"count", s.count}, {"mean", s.mean}, {"median", s.median}, {"p90", s.p90},
          {"max", s.max}};
}

// The strongest first; ties broken by position, size and angle, so ids do not depend on
// OpenCV's threading.
bool StrongerKeypoint(const cv::KeyPoint& ka, const cv::KeyPoint& kb) {
  if (ka.response != kb.response) return ka.response > kb.response;
  if (ka.pt.y != kb.pt.y) return ka.pt.y < kb.pt.y;
  if (ka.pt.x != kb.pt.x) return ka.pt.x < kb.pt.x;
  if (ka.size != kb.size) return ka.size < kb.size;
  return ka.angle < kb.angle;
}

// The budget over detections: OpenCV gives a detection with several orientations as copies
// that differ in the angle only. Groups them, keeps max_features detections (the strongest, or
// the largest scales first), of which the weak ones (below strong_contrast_threshold) only up to
// a total of weak_budget, each with at most max_orientations angles (0: every one, and the
// budget then counts keypoints), in a fixed order.
std::vector<cv::KeyPoint> SelectDetections(std::vector<cv::KeyPoint> all, const FeatureOptions& o) {
  const bool by_scale = o.selection == KeypointSelection::kScale;
  std::sort(all.begin(), all.end(), [&](const cv::KeyPoint& a, const cv::KeyPoint& b) {
    if (by_scale && a.size != b.size) return a.size > b.size;
    if (a.response != b.response || a.pt.y != b.pt.y || a.pt.x != b.pt.x || a.size != b.size) {
      return StrongerKeypoint(a, b);
    }
    if (a.octave != b.octave) return a.octave < b.octave;
    return a.angle < b.angle;
  });
  // Groups of one detection's orientations: [begin, end).
  std::vector<std::pair<std::size_t, std::size_t>> groups;
  for (std::size_t i = 0; i < all.size();) {
    std::size_t j = i + 1;
    while (j < all.size() && all[j].pt == all[i].pt && all[j].size == all[i].size &&
           all[j].octave == all[i].octave && all[j].response == all[i].response) {
      ++j;
    }
    groups.emplace_back(i, j);
    i = j;
  }
  // cv::SIFT keeps a detection when |DoG| x octave layers reaches its contrast threshold, and
  // reports |DoG| as the response.
  const auto strong = [&](const cv::KeyPoint& k) {
    return k.response * static_cast<float>(o.octave_layers) >= o.strong_contrast_threshold;
  };
  const auto units = [&](const std::pair<std::size_t, std::size_t>& g) {
    return o.max_orientations == 0 ? static_cast<long>(g.second - g.first) : 1L;
  };
  long strong_units = 0;
  for (const auto& g : groups) {
    if (strong(all[g.first])) strong_units += units(g);
  }
  const long budget = o.max_features;
  const long strong_slots = std::min(strong_units, budget);
  const long weak_slots = std::max(0L, std::min<long>(o.weak_budget, budget) - strong_slots);
  long strong_kept = 0, weak_kept = 0;
  std::vector<cv::KeyPoint> out;
  for (const auto& g : groups) {
    const bool is_strong = strong(all[g.first]);
    long& kept = is_strong ? strong_kept : weak_kept;
    const long slots = is_strong ? strong_slots : weak_slots;
    if (o.max_orientations == 0) {
      for (std::size_t k = g.first; k < g.second && kept < slots; ++k, ++kept) out.push_back(all[k]);
    } else if (kept < slots) {
      ++kept;
      for (std::size_t k = g.first; k < g.second && static_cast<int>(k - g.first) < o.max_orientations; ++k) {
        out.push_back(all[k]);
      }
    }
    if (strong_kept >= strong_slots && weak_kept >= weak_slots) break;
  }
  return out;
}

// OpenCV's packing of a keypoint's octave (sift.dispatch.cpp unpackOctave): the size of an
// image pixel in the pixels of the octave it was found in.
double OctavePixelsPerPixel(const cv::KeyPoint& kp) {
  int octave = kp.octave & 255;
  if (octave >= 128) octave |= -128;
  return octave >= 0 ? 1.0 / (1 << octave) : static_cast<double>(1 << -octave);
}

// OpenCV 4.6's calcSIFTDescriptor writes the 128 values into a buffer as long as the window's
// (2 radius + 1)^2 pixels, past its end when the window is smaller (a window of 1/6 of the
// smallest keypoints': heap corruption). A keypoint size of 1.2 octave pixels gives radius 6.
constexpr double kMinPooledSizeOctavePx = 1.2;

// SIFT descriptors of `kps` (rows in their order), pooled over window sizes when the options ask
// for it. The keypoints keep their octave and layer, so every size is described on the same
// smoothed image (as COLMAP's VLFeat pooling does); one compute call builds the pyramid once.
cv::Mat Describe(cv::SIFT& sift, const cv::Mat& grey, std::vector<cv::KeyPoint>& kps, const FeatureOptions& o) {
  cv::Mat desc;
  if (o.pooling_scales <= 1 || kps.empty()) {
    sift.compute(grey, kps, desc);
    return desc;
  }
  const std::size_t n = kps.size();
  std::vector<cv::KeyPoint> scaled;
  scaled.reserve(n * static_cast<std::size_t>(o.pooling_scales));
  for (int s = 0; s < o.pooling_scales; ++s) {
    const double f = o.pooling_min_scale +
                     (o.pooling_max_scale - o.pooling_min_scale) * s / (o.pooling_scales - 1);
    for (const cv::KeyPoint& kp : kps) {
      cv::KeyPoint k = kp;
      k.size = static_cast<float>(std::max(kp.size * f, kMinPooledSizeOctavePx / OctavePixelsPerPixel(kp)));
      scaled.push_back(k);
    }
  }
  cv::Mat all;
  sift.compute(grey, scaled, all);
  if (static_cast<std::size_t>(all.rows) != scaled.size()) {
    throw std::runtime_error("SIFT dropped keypoints while pooling descriptors over window sizes");
  }
  desc = cv::Mat::zeros(static_cast<int>(n), 128, CV_32F);
  for (int s = 0; s < o.pooling_scales; ++s) desc += all.rowRange(static_cast<int>(s * n), static_cast<int>((s + 1) * n));
  // Back to unit length x 512, as one descriptor is stored (the RootSIFT step renormalises anyway).
  for (int r = 0; r < desc.rows; ++r) {
    cv::Mat row = desc.row(r);
    const double norm = cv::norm(row);
    if (norm > 0) row *= kDescriptorScale / norm;
  }
  return desc;
}

ImageFeatures ExtractFeatures(const ImageInput& im, const FeatureOptions& o) {
  cv::Mat grey = io::ReadPhoto(im.path, io::PhotoChannels::kGrey);
  ImageFeatures f;
  f.width = grey.cols;
  f.height = grey.rows;
  double scale = 1.0;  // original px per working px
  if (o.max_image_size_px > 0 && std::max(grey.cols, grey.rows) > o.max_image_size_px) {
    scale = static_cast<double>(std::max(grey.cols, grey.rows)) / o.max_image_size_px;
    cv::Mat small;
    cv::resize(grey, small,
               cv::Size(static_cast<int>(std::lround(grey.cols / scale)),
                        static_cast<int>(std::lround(grey.rows / scale))),
               0, 0, cv::INTER_AREA);
    grey = small;
  }
  std::vector<cv::KeyPoint> kps;
  cv::Mat desc;
  std::vector<int> order;
  if (o.selection == KeypointSelection::kResponse && o.max_orientations == 0) {
    cv::Ptr<cv::SIFT> sift = cv::SIFT::create(o.max_features, o.octave_layers,
                                              o.contrast_threshold, o.edge_threshold, o.sigma);
    if (o.pooling_scales > 1) {
      sift->detect(grey, kps);
      desc = Describe(*sift, grey, kps, o);
    } else {
      sift->detectAndCompute(grey, cv::noArray(), kps, desc);
    }
    // OpenCV's order depends on its internal threading: sort for reproducible ids, and cap (its
    // retainBest keeps ties beyond nfeatures).
    order.resize(kps.size());
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](int a, int b) { return StrongerKeypoint(kps[a], kps[b]); });
    if (o.max_features > 0 && static_cast<int>(order.size()) > o.max_features) {
      order.resize(static_cast<std::size_t>(o.max_features));
    }
  } else {
    cv::Ptr<cv::SIFT> sift = cv::SIFT::create(0, o.octave_layers, o.contrast_threshold, o.edge_threshold, o.sigma);
    std::vector<cv::KeyPoint> all;
    sift->detect(grey, all);
    kps = SelectDetections(all, o);
    desc = Describe(*sift, grey, kps, o);
    order.resize(kps.size());
    std::iota(order.begin(), order.end(), 0);
  }
  const int n = static_cast<int>(order.size());
  f.descriptors_u8.create(n, 128, CV_8U);
  for (int r = 0; r < n; ++r) {
    const cv::KeyPoint& kp = kps[order[r]];
    const float* src = desc.ptr<float>(order[r]);
    std::uint8_t* dst = f.descriptors_u8.ptr<std::uint8_t>(r);
    if (o.root_sift) {
      double l1 = 0;
      for (int k = 0; k < 128; ++k) l1 += std::abs(src[k]);
      l1 = std::max(l1, 1e-12);
      for (int k = 0; k < 128; ++k) {
        dst[k] = cv::saturate_cast<std::uint8_t>(kDescriptorScale * std::sqrt(std::abs(src[k]) / l1));
      }
    } else {
      for (int k = 0; k < 128; ++k) dst[k] = cv::saturate_cast<std::uint8_t>(src[k]);
    }
    // OpenCV 4.6's SIFT upsamples the image 2x with a plain linear resize for its first octave
    // and halves the coordinates back, so its keypoints sit 0.25 px right of and below the
    // true position (measured on Gaussian blobs: +0.23..0.28 px; OpenCV 4.8 added
    // enable_precise_upscale for this). Undo it, then to COLMAP's convention (+0.5) and to the
    // original image (COLMAP coordinates scale exactly: pixel edges on integers).
    const double xc = (kp.pt.x - kOpenCVSiftUpscaleShiftPx + 0.5) * scale;
    const double yc = (kp.pt.y - kOpenCVSiftUpscaleShiftPx + 0.5) * scale;
    f.points_cv.emplace_back(static_cast<float>(xc - 0.5), static_cast<float>(yc - 0.5));
    f.points_h.emplace_back(xc, yc, 1.0);
    f.keypoints.push_back(io::ColmapKeypoint::FromScaleOrientation(
        static_cast<float>(xc), static_cast<float>(yc), static_cast<float>(0.5 * kp.size * scale),
        static_cast<float>(kp.angle * M_PI / 180.0)));
  }
  f.points_undistorted_h = f.points_h;
  f.descriptors_u8.convertTo(f.descriptors_f, CV_32F);
  for (int r = 0; r < n; ++r) {
    const float* d = f.descriptors_f.ptr<float>(r);
    float sq = 0;
    for (int k = 0; k < 128; ++k) sq += d[k] * d[k];
    f.sq_norms.push_back(sq);
  }
  return f;
}

// Two nearest neighbours of each query row in `train` (indices, L2 distances).
struct Knn {
  cv::Mat indices;  // CV_32S rows x 2
  cv::Mat dists;    // CV_32F rows x 2, L2 (not squared)
};

// FLANN searches (kdtree, bbf). The exact search (brute) does not use an index: see BruteKnn.
class Searcher {
 public:
  Searcher(const cv::Mat& train, const MatchOptions& o, std::uint64_t seed) : train_(train), o_(o) {
    if (o.search == NeighbourSearch::kBrute || train.rows < 2) return;
    // FLANN randomises its trees with std::rand: seed it here, indices are built one at a time.
    std::srand(static_cast<unsigned>(seed & 0x7fffffff));
    const int trees = o.search == NeighbourSearch::kKdTree ? 1 : o.trees;
    index_ = std::make_unique<cv::flann::Index>(train, cv::flann::KDTreeIndexParams(trees),
                                                cvflann::FLANN_DIST_L2);
  }

  Knn Search(const cv::Mat& queries) const {
    Knn out;
    if (train_.rows < 2 || queries.rows == 0 || !index_) return out;
    const int checks = o_.search == NeighbourSearch::kKdTree ? cvflann::FLANN_CHECKS_UNLIMITED
                                                             : o_.checks;
    index_->knnSearch(queries, out.indices, out.dists, 2, cv::flann::SearchParams(checks));
    cv::sqrt(out.dists, out.dists);  // FLANN's L2 is squared
    return out;
  }

 private:
  cv::Mat train_;
  MatchOptions o_;
  std::unique_ptr<cv::flann::Index> index_;
};

// Exact two nearest neighbours in both directions from one matrix of dot products (a GEMM: the
// descriptors' squared distances are |a|^2 + |b|^2 - 2 a.b), as COLMAP 3.8's CPU matcher does.
void BruteKnn(const ImageFeatures& f1, const ImageFeatures& f2, Knn* fwd, Knn* rev) {
  using RowMajor = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  const int n1 = f1.descriptors_f.rows, n2 = f2.descriptors_f.rows;
  // In blocks of rows, so that 8192 x 8192 features need 32 MB per thread, not 256 MB.
  constexpr int kBlockRows = 1024;
  RowMajor dots;
  fwd->indices.create(n1, 2, CV_32S);
  fwd->dists.create(n1, 2, CV_32F);
  rev->indices.create(n2, 2, CV_32S);
  rev->dists.create(n2, 2, CV_32F);
  constexpr float kInf = std::numeric_limits<float>::infinity();
  std::vector<float> c_best(static_cast<std::size_t>(n2), kInf), c_second(c_best);
  std::vector<int> c_index(static_cast<std::size_t>(n2), -1), c_index2(c_index);
  for (int r = 0; r < n1; ++r) {
    if (r % kBlockRows == 0) {
      const int rows = std::min(kBlockRows, n1 - r);
      dots.resize(rows, n2);
      DescriptorDots(f1.descriptors_f.ptr<float>(r), rows, f2.descriptors_f.ptr<float>(), n2, dots.data());
    }
    const float* row = dots.data() + static_cast<std::ptrdiff_t>(r % kBlockRows) * n2;
    const float na = f1.sq_norms[static_cast<std::size_t>(r)];
    float best = kInf, second = kInf;
    int index = -1, index2 = -1;
    for (int c = 0; c < n2; ++c) {
      const float d = na + f2.sq_norms[static_cast<std::size_t>(c)] - 2.0f * row[c];
      if (d < best) {
        second = best;
        index2 = index;
        best = d;
        index = c;
      } else if (d < second) {
        second = d;
        index2 = c;
      }
      const auto cc = static_cast<std::size_t>(c);
      if (d < c_best[cc]) {
        c_second[cc] = c_best[cc];
        c_index2[cc] = c_index[cc];
        c_best[cc] = d;
        c_index[cc] = r;
      } else if (d < c_second[cc]) {
        c_second[cc] = d;
        c_index2[cc] = r;
      }
    }
    fwd->indices.at<int>(r, 0) = index;
    fwd->indices.at<int>(r, 1) = index2;
    fwd->dists.at<float>(r, 0) = std::sqrt(std::max(best, 0.0f));
    fwd->dists.at<float>(r, 1) = std::sqrt(std::max(second, 0.0f));
  }
  for (int c = 0; c < n2; ++c) {
    const auto cc = static_cast<std::size_t>(c);
    rev->indices.at<int>(c, 0) = c_index[cc];
    rev->indices.at<int>(c, 1) = c_index2[cc];
    rev->dists.at<float>(c, 0) = std::sqrt(std::max(c_best[cc], 0.0f));
    rev->dists.at<float>(c, 1) = std::sqrt(std::max(c_second[cc], 0.0f));
  }
}

struct Tentative {
  int i1, i2;
  double ratio, distance;  // ratio in the options' metric; distance in unit-norm descriptor scale
};

// Angle between two descriptors [rad] from their L2 distance and norms (COLMAP's ratio test and
// max_distance compare angles: acos of the normalised dot product).
double DescriptorAngle(double distance, double sq_norm_a, double sq_norm_b) {
  const double norms = std::sqrt(sq_norm_a * sq_norm_b);
  if (!(norms > 0)) return M_PI / 2;
  const double c = (sq_norm_a + sq_norm_b - distance * distance) / (2.0 * norms);
  return std::acos(std::clamp(c, -1.0, 1.0));
}

std::vector<Tentative> MatchPair(const ImageFeatures& f1, const ImageFeatures& f2,
                                 const Searcher& s1, const Searcher& s2, const MatchOptions& o) {
  std::vector<Tentative> out;
  if (f1.descriptors_f.rows < 2 || f2.descriptors_f.rows < 2) return out;
  Knn fwd, rev_all;
  const bool brute = o.search == NeighbourSearch::kBrute;
  if (brute) {
    BruteKnn(f1, f2, &fwd, &rev_all);
  } else {
    fwd = s2.Search(f1.descriptors_f);
  }
  // Ratio of the best to the second-best neighbour of `query` (of `queries`), in the metric of
  // the options; nullopt when the test (or max_distance) rejects.
  auto ratio_of = [&](const Knn& knn, int r, const ImageFeatures& queries,
                      const ImageFeatures& train) -> std::optional<double> {
    const int j1 = knn.indices.at<int>(r, 0), j2 = knn.indices.at<int>(r, 1);
    const float d1 = knn.dists.at<float>(r, 0), d2 = knn.dists.at<float>(r, 1);
    if (j1 < 0) return std::nullopt;
    if (o.max_distance > 0 && d1 / kDescriptorScale > o.max_distance) return std::nullopt;
    double ratio = 0;
    if (o.ratio_metric == RatioMetric::kAngle) {
      const double qn = queries.sq_norms[static_cast<std::size_t>(r)];
      const double a1 = DescriptorAngle(d1, qn, train.sq_norms[static_cast<std::size_t>(j1)]);
      const double n2 = j2 >= 0 ? train.sq_norms[static_cast<std::size_t>(j2)] : qn;
      const double a2 = DescriptorAngle(d2, qn, n2);
      ratio = a2 > 0 ? a1 / a2 : 1.0;
    } else {
      ratio = d2 > 0 ? d1 / d2 : 1.0;
    }
    if (!(ratio < o.ratio)) return std::nullopt;
    return ratio;
  };
  std::vector<Tentative> candidates;
  for (int r = 0; r < f1.descriptors_f.rows; ++r) {
    const auto ratio = ratio_of(fwd, r, f1, f2);
    if (!ratio) continue;
    const int j = fwd.indices.at<int>(r, 0);
    candidates.push_back({r, j, *ratio, fwd.dists.at<float>(r, 0) / kDescriptorScale});
  }
  if (!o.cross_check) return candidates;
  // Reverse search (for the candidates' partners only with FLANN), with the same ratio test.
  std::vector<int> partners;
  for (const auto& c : candidates) partners.push_back(c.i2);
  std::sort(partners.begin(), partners.end());
  partners.erase(std::unique(partners.begin(), partners.end()), partners.end());
  std::map<int, int> back;  // image-2 index -> image-1 index
  if (brute) {
    for (int j : partners) {
      if (ratio_of(rev_all, j, f2, f1)) back[j] = rev_all.indices.at<int>(j, 0);
    }
  } else {
    cv::Mat q(static_cast<int>(partners.size()), 128, CV_32F);
    ImageFeatures partner_norms;  // only sq_norms is used by ratio_of
    for (std::size_t k = 0; k < partners.size(); ++k) {
      f2.descriptors_f.row(partners[k]).copyTo(q.row(static_cast<int>(k)));
      partner_norms.sq_norms.push_back(f2.sq_norms[static_cast<std::size_t>(partners[k])]);
    }
    const Knn rev = s1.Search(q);
    for (std::size_t k = 0; k < partners.size(); ++k) {
      const int r = static_cast<int>(k);
      if (ratio_of(rev, r, partner_norms, f1)) back[partners[k]] = rev.indices.at<int>(r, 0);
    }
  }
  for (const auto& c : candidates) {
    const auto it = back.find(c.i2);
    if (it != back.end() && it->second == c.i1) out.push_back(c);
  }
  return out;
}

Eigen::Matrix3d ToEigen(const cv::Mat& m) {
  Eigen::Matrix3d e;
  cv::cv2eigen(m, e);
  return e;
}

// T maps OpenCV pixels to COLMAP pixels (x + 0.5).
const Eigen::Matrix3d& ColmapFromCv() {
  static const Eigen::Matrix3d T = (Eigen::Matrix3d() << 1, 0, 0.5, 0, 1, 0.5, 0, 0, 1).finished();
  return T;
}

double SampsonPx(const Eigen::Matrix3d& F, const Eigen::Vector3d& x1, const Eigen::Vector3d& x2) {
  const Eigen::Vector3d Fx1 = F * x1, Ftx2 = F.transpose() * x2;
  const double num = x2.dot(Fx1);
  const double den = Fx1(0) * Fx1(0) + Fx1(1) * Fx1(1) + Ftx2(0) * Ftx2(0) + Ftx2(1) * Ftx2(1);
  return den > 0 ? std::abs(num) / std::sqrt(den) : 0.0;
}

cv::UsacParams Usac(const VerifyOptions& o, double threshold, std::uint64_t seed) {
  cv::UsacParams p;
  p.confidence = o.confidence;
  p.maxIterations = o.max_iterations;
  p.threshold = threshold;
  p.randomGeneratorState = static_cast<int>(seed & 0x7fffffff);
  p.isParallel = false;  // the pairs run in parallel; a parallel USAC is not reproducible
  p.sampler = cv::SAMPLING_UNIFORM;
  p.score = cv::SCORE_METHOD_MSAC;
  p.loMethod = cv::LOCAL_OPTIM_INNER_LO;
  return p;
}

// OpenCV throws on some degenerate samples of USAC; a failed estimate is an empty matrix here.
template <typename F>
cv::Mat TryEstimate(F&& estimate) {
  try {
    return estimate();
  } catch (const cv::Exception&) {
    return cv::Mat();
  }
}

std::vector<cv::Point2d> ToCvPoints(const std::vector<Eigen::Vector2d>& v) {
  std::vector<cv::Point2d> out;
  out.reserve(v.size());
  for (const auto& p : v) out.emplace_back(p.x(), p.y());
  return out;
}

// Guided matching (COLMAP's guided_matching): with the verified F (or E, as F on undistorted
// pixels), every pair of keypoints within max_error_px (Sampson distance) of each other's
// epipolar line is a candidate; a keypoint's candidates are ranked by descriptor angle, and a
// pair is kept when each is the other's best candidate, both pass the ratio test against their
// second-best candidate (pi/2 when there is none, as COLMAP's zeroed distance entries give), and
// the angle is at most kGuidedMaxAngleRad. Returns the pairs (i1, i2) with their ratio and
// distance, in i1 order.
constexpr double kGuidedMaxAngleRad = 0.7;  // COLMAP's SiftMatching.max_distance

std::vector<Tentative> GuidedMatches(const ImageFeatures& f1, const ImageFeatures& f2,
                                     const Eigen::Matrix3d& F, bool undistorted,
                                     const MatchRunOptions& options) {
  using RowMajor = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  const auto& x1 = undistorted ? f1.points_undistorted_h : f1.points_h;
  const auto& x2 = undistorted ? f2.points_undistorted_h : f2.points_h;
  const int n1 = static_cast<int>(x1.size()), n2 = static_cast<int>(x2.size());
  std::vector<Tentative> out;
  if (n1 == 0 || n2 == 0) return out;
  const Eigen::Map<const RowMajor> a(f1.descriptors_f.ptr<float>(), n1, 128);
  const Eigen::Map<const RowMajor> b(f2.descriptors_f.ptr<float>(), n2, 128);
  std::vector<Eigen::Vector3d> fx1(static_cast<std::size_t>(n1)), ftx2(static_cast<std::size_t>(n2));
  for (int i = 0; i < n1; ++i) fx1[static_cast<std::size_t>(i)] = F * x1[static_cast<std::size_t>(i)];
  for (int j = 0; j < n2; ++j) {
    ftx2[static_cast<std::size_t>(j)] = F.transpose() * x2[static_cast<std::size_t>(j)];
  }
  const double max_sq =
      options.matching.guided_max_error_px * options.matching.guided_max_error_px;
  constexpr double kNone = M_PI / 2;
  struct Best {
    double first = kNone, second = kNone;
    int index = -1;
    void Offer(double angle, int k) {
      if (angle < first) {
        second = first;
        first = angle;
        index = k;
      } else if (angle < second) {
        second = angle;
      }
    }
  };
  std::vector<Best> best1(static_cast<std::size_t>(n1)), best2(static_cast<std::size_t>(n2));
  for (int i = 0; i < n1; ++i) {
    const Eigen::Vector3d& l = fx1[static_cast<std::size_t>(i)];
    const double l2 = l(0) * l(0) + l(1) * l(1);
    for (int j = 0; j < n2; ++j) {
      const Eigen::Vector3d& m = ftx2[static_cast<std::size_t>(j)];
      const double num = x2[static_cast<std::size_t>(j)].dot(l);
      const double den = l2 + m(0) * m(0) + m(1) * m(1);
      if (!(num * num <= max_sq * den)) continue;
      const double dot = a.row(i).dot(b.row(j));
      const double norms = std::sqrt(static_cast<double>(f1.sq_norms[static_cast<std::size_t>(i)]) *
                                     f2.sq_norms[static_cast<std::size_t>(j)]);
      const double angle = norms > 0 ? std::acos(std::clamp(dot / norms, -1.0, 1.0)) : kNone;
      best1[static_cast<std::size_t>(i)].Offer(angle, j);
      best2[static_cast<std::size_t>(j)].Offer(angle, i);
    }
  }
  const double ratio = options.matching.ratio;
  for (int i = 0; i < n1; ++i) {
    const Best& bi = best1[static_cast<std::size_t>(i)];
    if (bi.index < 0 || bi.first > kGuidedMaxAngleRad || !(bi.first < ratio * bi.second)) continue;
    const Best& bj = best2[static_cast<std::size_t>(bi.index)];
    if (bj.index != i || !(bj.first < ratio * bj.second)) continue;
    const double distance = std::sqrt(std::max(
        0.0, static_cast<double>(f1.sq_norms[static_cast<std::size_t>(i)]) +
                 f2.sq_norms[static_cast<std::size_t>(bi.index)] -
                 2.0 * a.row(i).dot(b.row(bi.index))));
    out.push_back({i, bi.index, bi.second > 0 ? bi.first / bi.second : 0.0,
                   distance / kDescriptorScale});
  }
  return out;
}

struct Verified {
  io::ColmapTwoViewGeometry geometry;
  std::vector<char> inlier;  // per tentative match
  std::string model;
  std::vector<double> residuals_px;
};

Verified Verify(const ImageFeatures& f1, const ImageFeatures& f2,
                const std::vector<Tentative>& matches, const MatchRunOptions& options,
                std::uint64_t seed) {
  std::vector<Eigen::Vector2d> p1, p2;
  for (const auto& m : matches) {
    const auto& a = f1.points_cv[static_cast<std::size_t>(m.i1)];
    const auto& b = f2.points_cv[static_cast<std::size_t>(m.i2)];
    p1.emplace_back(a.x, a.y);
    p2.emplace_back(b.x, b.y);
  }
  TwoViewVerification t = VerifyCorrespondences(
      p1, p2, options.verify, options.camera ? &*options.camera : nullptr, seed);
  Verified v;
  v.geometry = std::move(t.geometry);
  v.inlier = std::move(t.inlier);
  v.model = std::move(t.model);
  v.residuals_px = std::move(t.residuals_px);
  for (auto& m : v.geometry.inlier_matches) {
    const auto& tm = matches[m.point2D_idx1];
    m = {static_cast<std::uint32_t>(tm.i1), static_cast<std::uint32_t>(tm.i2)};
  }
  return v;
}

std::vector<std::pair<int, int>> SelectPairs(const MatchRunOptions& o,
                                             const std::vector<ImageInput>& images) {
  std::vector<std::pair<int, int>> pairs;
  const int n = static_cast<int>(images.size());
  if (o.pairs == PairMode::kExhaustive) {
    for (int i = 0; i < n; ++i) {
      for (int j = i + 1; j < n; ++j) pairs.emplace_back(i, j);
    }
  } else if (o.pairs == PairMode::kSequential) {
    for (int i = 0; i < n; ++i) {
      for (int j = i + 1; j <= std::min(n - 1, i + o.sequential_window); ++j) {
        pairs.emplace_back(i, j);
      }
    }
  } else {
    std::map<std::string, int> by_name;
    for (int i = 0; i < n; ++i) by_name[images[static_cast<std::size_t>(i)].name] = i;
    std::ifstream in(o.pair_list);
    if (!in) throw Error("cannot open pair list '" + o.pair_list.string() + "'");
    std::string line;
    int line_no = 0;
    std::set<std::pair<int, int>> seen;
    while (std::getline(in, line)) {
      ++line_no;
      const auto hash = line.find('#');
      if (hash != std::string::npos) line.resize(hash);
      std::istringstream ls(line);
      std::string a, b, extra;
      if (!(ls >> a)) continue;
      const std::string where = o.pair_list.string() + ":" + std::to_string(line_no);
      if (!(ls >> b) || (ls >> extra)) {
        throw Error(where + ": expected two image names separated by white space");
      }
      for (const auto* name : {&a, &b}) {
        if (!by_name.count(*name)) throw Error(where + ": image '" + *name + "' is not an input");
      }
      int i = by_name[a], j = by_name[b];
      if (i == j) throw Error(where + ": an image cannot be paired with itself");
      if (i > j) std::swap(i, j);
      if (seen.insert({i, j}).second) pairs.emplace_back(i, j);
    }
    if (pairs.empty()) throw Error("pair list '" + o.pair_list.string() + "' names no pair");
  }
  return pairs;
}

std::vector<double> Histogram(const std::vector<double>& values, int bins) {
  std::vector<double> h(static_cast<std::size_t>(bins), 0.0);
  for (double v : values) {
    const int b = std::clamp(static_cast<int>(v * bins), 0, bins - 1);
    h[static_cast<std::size_t>(b)] += 1;
  }
  return h;
}

}  // namespace

std::uint64_t PairSeed(std::uint64_t seed, std::uint32_t image_id1, std::uint32_t image_id2) {
  return core::Rng::ForStream(seed, (static_cast<std::uint64_t>(image_id1) << 32) | image_id2)
      .Bits();
}

TwoViewVerification VerifyCorrespondences(const std::vector<Eigen::Vector2d>& points1_px,
                                          const std::vector<Eigen::Vector2d>& points2_px,
                                          const VerifyOptions& o,
                                          const io::CameraIntrinsicsFile* camera,
                                          std::uint64_t seed) {
  if (points1_px.size() != points2_px.size()) {
    throw Error("two-view verification: " + std::to_string(points1_px.size()) + " and " +
                std::to_string(points2_px.size()) + " points do not correspond");
  }
  const std::size_t n = points1_px.size();
  TwoViewVerification v;
  v.inlier.assign(n, 0);
  v.geometry.config = io::ColmapTwoViewConfig::kDegenerate;
  if (static_cast<int>(n) < std::max(o.min_inliers, kMinPointsForF)) return v;
  core::Rng rng(seed);
  const auto p1 = ToCvPoints(points1_px), p2 = ToCvPoints(points2_px);
  std::vector<Eigen::Vector3d> x1(n), x2(n);
  for (std::size_t k = 0; k < n; ++k) {
    x1[k] = points1_px[k].homogeneous();
    x2[k] = points2_px[k].homogeneous();
  }
  // Inliers are decided here, by COLMAP's residuals (Sampson distance for F and E, forward
  // transfer for H) against max_error_px, not by OpenCV's own inlier masks.
  auto count = [&](auto&& residual, std::vector<char>* mask) {
    mask->assign(n, 0);
    int c = 0;
    for (std::size_t k = 0; k < n; ++k) {
      if (residual(k) <= o.max_error_px) {
        (*mask)[k] = 1;
        ++c;
      }
    }
    return c;
  };
  const cv::Mat F = TryEstimate([&] {
    cv::Mat mask;
    return cv::findFundamentalMat(p1, p2, mask, Usac(o, o.max_error_px, rng.Bits()));
  });
  if (F.rows != 3 || F.cols != 3) return v;
  const Eigen::Matrix3d Fe = ToEigen(F);
  std::vector<char> mask_f, mask_h, mask_e;
  const int nf = count([&](std::size_t k) { return SampsonPx(Fe, x1[k], x2[k]); }, &mask_f);
  if (nf < o.min_inliers) return v;
  const cv::Mat H = TryEstimate([&] {
    cv::Mat mask;
    return cv::findHomography(p1, p2, mask, Usac(o, o.max_error_px, rng.Bits()));
  });
  const std::uint64_t seed_e = rng.Bits();
  Eigen::Matrix3d He = Eigen::Matrix3d::Zero();
  int nh = 0;
  if (H.rows == 3 && H.cols == 3) {
    He = ToEigen(H);
    nh = count(
        [&](std::size_t k) {
          const Eigen::Vector3d y = He * x1[k];
          return std::abs(y.z()) > 1e-12 ? (y.hnormalized() - points2_px[k]).norm()
                                         : std::numeric_limits<double>::infinity();
        },
        &mask_h);
  }
  const Eigen::Matrix3d T = ColmapFromCv(), Ti = T.inverse();
  v.geometry.F = Ti.transpose() * Fe * Ti;
  if (nh > 0) v.geometry.H = T * He * Ti;
  const std::vector<char>* mask = &mask_f;
  v.model = "F";
  v.geometry.config = io::ColmapTwoViewConfig::kUncalibrated;

  bool calibrated = false;
  std::vector<Eigen::Vector2d> n1, n2;
  double focal = 1;
  if (camera) {
    cv::Mat K, dist;
    cv::eigen2cv(camera->camera_matrix, K);
    cv::eigen2cv(camera->distortion_coefficients, dist);
    std::vector<cv::Point2d> u1, u2;
    cv::undistortPoints(p1, u1, K, dist);
    cv::undistortPoints(p2, u2, K, dist);
    for (std::size_t k = 0; k < n; ++k) {
      n1.emplace_back(u1[k].x, u1[k].y);
      n2.emplace_back(u2[k].x, u2[k].y);
    }
    focal = 0.5 * (camera->camera_matrix(0, 0) + camera->camera_matrix(1, 1));
    const double threshold = o.max_error_px / focal;
    const cv::Mat I = cv::Mat::eye(3, 3, CV_64F);
    cv::Mat E = TryEstimate([&] {
      cv::Mat m;
      return cv::findEssentialMat(u1, u2, I, I, cv::noArray(), cv::noArray(), m,
                                  Usac(o, threshold, seed_e));
    });
    if (E.rows >= 3 && E.cols == 3) {
      E = E.rowRange(0, 3).clone();
      auto sampson_e = [&](const Eigen::Matrix3d& Em) {
        return [&, Em](std::size_t k) {
          return focal * SampsonPx(Em, n1[k].homogeneous(), n2[k].homogeneous());
        };
      };
      int ne = count(sampson_e(ToEigen(E)), &mask_e);
      cv::Mat pose_mask(static_cast<int>(n), 1, CV_8U);
      for (std::size_t k = 0; k < n; ++k) pose_mask.at<std::uint8_t>(static_cast<int>(k)) = mask_e[k];
      cv::Mat R, t;
      const int in_front = ne >= 5 ? cv::recoverPose(E, u1, u2, I, R, t, pose_mask) : 0;
      if (in_front >= 5) {
        // Refined on the inliers (the 5-point solution of a minimal sample is off by up to about
        // a degree): Sampson error, Cauchy loss at the threshold; then the inliers are recounted
        // with the refined E and refined once more on those.
        geometry::RelativePose pose;
        Eigen::Matrix3d Rm;
        cv::cv2eigen(R, Rm);
        pose.cam2_from_cam1 = geometry::Rigid3d(
            Eigen::Quaterniond(Rm).normalized(),
            Eigen::Vector3d(t.at<double>(0), t.at<double>(1), t.at<double>(2)));
        pose.essential = ToEigen(E);
        constexpr int kRefinements = 2;
        for (int round = 0; round < kRefinements; ++round) {
          pose.inlier_mask = mask_e;
          geometry::RefineRelativePose(n1, n2, threshold, &pose);
          ne = count(sampson_e(pose.essential), &mask_e);
        }
        constexpr double kMinEFInlierRatio = 0.95;  // COLMAP's min_E_F_inlier_ratio
        if (ne >= o.min_inliers && ne >= kMinEFInlierRatio * nf) {
          v.geometry.E = pose.essential;
          v.geometry.cam2_from_cam1 = pose.cam2_from_cam1;
          const Eigen::Matrix3d Kc = T * camera->camera_matrix;  // COLMAP-convention K
          v.geometry.F = Kc.inverse().transpose() * v.geometry.E * Kc.inverse();
          v.geometry.config = io::ColmapTwoViewConfig::kCalibrated;
          v.model = "E";
          mask = &mask_e;
          calibrated = true;
          if (nh > o.planar_ratio * ne) v.geometry.config = io::ColmapTwoViewConfig::kPlanar;
        }
      }
    }
  }
  if (!calibrated && nh > o.planar_ratio * nf) {
    v.geometry.config = io::ColmapTwoViewConfig::kPlanarOrPanoramic;
    v.model = "H";
    mask = &mask_h;
  }
  for (std::size_t k = 0; k < n; ++k) {
    if (!(*mask)[k]) continue;
    v.inlier[k] = 1;
    v.geometry.inlier_matches.push_back(
        {static_cast<std::uint32_t>(k), static_cast<std::uint32_t>(k)});
    if (v.model == "E") {
      v.residuals_px.push_back(focal * SampsonPx(v.geometry.E, n1[k].homogeneous(),
                                                 n2[k].homogeneous()));
    } else if (v.model == "H") {
      v.residuals_px.push_back(((He * x1[k]).hnormalized() - points2_px[k]).norm());
    } else {
      v.residuals_px.push_back(SampsonPx(Fe, x1[k], x2[k]));
    }
  }
  return v;
}

std::string DatabaseSummaryJsonText(const std::filesystem::path& database) {
  io::ColmapDatabase db(database, io::ColmapDatabaseMode::kReadOnly);
  nlohmann::json j;
  std::map<std::uint32_t, std::string> names;
  long keypoints = 0;
  nlohmann::json images = nlohmann::json::array();
  for (const auto& im : db.ReadImages()) {
    names[im.image_id] = im.name;
    const auto n = db.ReadKeypoints(im.image_id).size();
    keypoints += static_cast<long>(n);
    images.push_back({{"image", im.name}, {"image_id", im.image_id}, {"keypoints", n}});
  }
  nlohmann::json pairs = nlohmann::json::array();
  long inliers = 0;
  int verified = 0;
  for (const auto& [pair_id, g] : db.ReadAllTwoViewGeometries()) {
    const auto [a, b] = io::ColmapImageIdsFromPairId(pair_id);
    const auto n = g.inlier_matches.size();
    inliers += static_cast<long>(n);
    verified += n > 0;
    pairs.push_back({{"image1", names[a]}, {"image2", names[b]}, {"inliers", n},
                     {"config", static_cast<int>(g.config)}});
  }
  long tentative = 0;
  for (const auto& [pair_id, m] : db.ReadAllMatches()) tentative += static_cast<long>(m.size());
  j["images"] = images;
  j["keypoints_total"] = keypoints;
  j["pairs"] = pairs;
  j["pairs_verified"] = verified;
  j["tentative_total"] = tentative;
  j["inliers_total"] = inliers;
  return j.dump(1);
}

RatioMetric RatioMetricFromName(const std::string& name) {
  if (name == "angle") return RatioMetric::kAngle;
  if (name == "l2") return RatioMetric::kL2;
  throw UsageError("unknown --ratio-on '" + name + "' (angle, l2)");
}

NeighbourSearch NeighbourSearchFromName(const std::string& name) {
  if (name == "brute") return NeighbourSearch::kBrute;
  if (name == "kdtree") return NeighbourSearch::kKdTree;
  if (name == "bbf") return NeighbourSearch::kBbf;
  throw UsageError("unknown --search '" + name + "' (brute, kdtree, bbf)");
}

bool MatchRunOptions::Check(std::string* why) const {
  auto fail = [&](const std::string& w) {
    if (why) *why = w;
    return false;
  };
  if (features.max_features < 1) return fail("--max-features must be >= 1");
  if (features.weak_budget < 0) return fail("--weak-budget must be >= 0");
  if (!(features.strong_contrast_threshold >= 0)) return fail("--strong-contrast must be >= 0");
  if (features.octave_layers < 1) return fail("--octave-layers must be >= 1");
  if (!(features.contrast_threshold > 0)) return fail("--contrast-threshold must be > 0");
  if (!(features.edge_threshold > 0)) return fail("--edge-threshold must be > 0");
  if (!(features.sigma > 0)) return fail("--sigma must be > 0");
  if (features.max_image_size_px < 0) return fail("--max-image-size must be >= 0");
  if (features.max_orientations < 0) return fail("--max-orientations must be >= 0");
  if (features.pooling_scales < 0) return fail("--domain-pooling must be >= 0");
  if (features.pooling_scales > 1 &&
      !(features.pooling_min_scale > 0 && features.pooling_max_scale >= features.pooling_min_scale)) {
    return fail("--pooling-sizes: the smallest must be > 0 and at most the largest");
  }
  if (features.pooling_scales > 1 && features.pooling_max_scale > 4) {
    return fail("--pooling-sizes: the largest must be at most 4 (a window 4 times the keypoint's)");
  }
  if (matching.trees < 1 || matching.trees > 64) return fail("--trees must be in [1, 64]");
  if (matching.checks < 1) return fail("--checks must be >= 1");
  if (!(matching.ratio > 0 && matching.ratio <= 1)) return fail("--ratio must be in (0, 1]");
  if (matching.max_distance < 0) return fail("--max-distance must be >= 0");
  if (!(matching.guided_max_error_px > 0)) return fail("--guided-max-error must be > 0");
  if (!(verify.max_error_px > 0)) return fail("--max-error must be > 0");
  if (!(verify.confidence > 0 && verify.confidence < 1)) return fail("--confidence must be in (0, 1)");
  if (verify.max_iterations < 1) return fail("--max-iterations must be >= 1");
  if (verify.min_inliers < kMinPointsForF) return fail("--min-inliers must be >= 8");
  if (!(verify.planar_ratio > 0)) return fail("--planar-ratio must be > 0");
  if (pairs == PairMode::kSequential && sequential_window < 1) {
    return fail("--sequential must be >= 1");
  }
  if (pairs == PairMode::kList && pair_list.empty()) return fail("--pairs FILE is empty");
  if (distance_histogram_bins < 1) return fail("histogram bins must be >= 1");
  return true;
}

namespace {

// Images whose bytes are identical, as "'a' and 'b'" (the same photograph twice: no baseline).
std::vector<std::string> DuplicateImages(const std::vector<ImageInput>& images) {
  std::map<std::uintmax_t, std::vector<std::size_t>> by_size;
  for (std::size_t i = 0; i < images.size(); ++i) {
    std::error_code ec;
    const auto bytes = std::filesystem::file_size(images[i].path, ec);
    if (!ec) by_size[bytes].push_back(i);
  }
  auto read = [&](std::size_t i) {
    std::ifstream in(images[i].path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  };
  std::vector<std::string> out;
  for (const auto& [bytes, group] : by_size) {
    if (group.size() < 2) continue;
    std::vector<std::string> content;
    for (const std::size_t i : group) content.push_back(read(i));
    for (std::size_t a = 0; a < group.size(); ++a) {
      for (std::size_t b = a + 1; b < group.size(); ++b) {
        if (content[a] == content[b]) {
          out.push_back("'" + images[group[a]].name + "' and '" + images[group[b]].name + "'");
        }
      }
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

// Warnings about inputs that are read but deserve a word: identical files and EXIF orientation
// flags (ignored: stored pixel order, as COLMAP reads them; tk/io/photo_image.hpp).
std::vector<std::string> InputWarnings(const std::vector<ImageInput>& images) {
  std::vector<std::string> warnings;
  for (const auto& d : DuplicateImages(images)) {
    warnings.push_back("images " + d + " have the same content (the same photograph twice): " +
                       "their pair has no baseline; sfm registers both at one pose");
  }
  std::string rotated;
  int num_rotated = 0;
  for (const auto& im : images) {
    const int orientation = io::JpegExifOrientation(im.path);
    if (orientation <= 1) continue;
    if (++num_rotated <= 5) {
      rotated += (rotated.empty() ? "" : ", ") + im.name + ": " + std::to_string(orientation);
    }
  }
  if (num_rotated > 0) {
    warnings.push_back(std::to_string(num_rotated) + " image(s) carry an EXIF orientation flag (" +
                       rotated + (num_rotated > 5 ? ", ..." : "") +
                       "); it is ignored: keypoints and cameras are in the stored pixel order, as "
                       "COLMAP reads the files");
  }
  return warnings;
}

// Stops before the extraction when it would not fit in the memory available (docs/cli.md
// "Memory"): one SIFT scale space per thread (about 240 B a working pixel) and every image's
// features (788 B a keypoint at --max-features), taking every image to be the size of the first.
void CheckMatchMemory(const std::vector<ImageInput>& images, const FeatureOptions& o) {
  const cv::Mat first = io::ReadPhoto(images.front().path, io::PhotoChannels::kGrey);
  double pixels = static_cast<double>(first.cols) * first.rows;
  const int longer = std::max(first.cols, first.rows);
  if (o.max_image_size_px > 0 && longer > o.max_image_size_px) {
    const double s = static_cast<double>(o.max_image_size_px) / longer;
    pixels *= s * s;
  }
  const double threads = std::min<double>(core::ThreadCount(), static_cast<double>(images.size()));
  // Keypoints per image: the budget, times the orientations per detection when it counts
  // detections (1.2-1.3 measured on real photos; 1.5 here).
  const double per_image = o.max_features * (o.max_orientations > 1 ? 1.5 : 1.0);
  const double needed = 100e6 + threads * 240.0 * pixels + static_cast<double>(images.size()) * per_image * 788.0;
  core::CheckMemory(images.front().path.string(), static_cast<std::uint64_t>(needed),
                    std::to_string(images.size()) + " images of " + std::to_string(first.cols) +
                        " x " + std::to_string(first.rows) + " px on " +
                        std::to_string(static_cast<int>(threads)) + " threads");
}

}  // namespace

MatchRun RunMatch(const MatchRunOptions& options, const std::vector<ImageInput>& images,
                  const std::filesystem::path& database, core::Progress& progress) {
  std::string why;
  if (!options.Check(&why)) throw UsageError(why);
  if (images.size() < 2) {
    throw Error("matching needs at least two images, got one: '" + images.front().path.string() +
                "'");
  }
  const auto pairs = SelectPairs(options, images);
  MatchRun run;
  run.warnings = InputWarnings(images);
  CheckMatchMemory(images, options.features);

  const auto t0 = std::chrono::steady_clock::now();
  std::vector<ImageFeatures> features(images.size());
  progress.Start("SIFT features", images.size());
  core::ParallelFor(0, static_cast<std::int64_t>(images.size()), [&](std::int64_t i) {
    features[static_cast<std::size_t>(i)] =
        ExtractFeatures(images[static_cast<std::size_t>(i)], options.features);
    progress.Advance();
  });
  progress.Finish();
  if (options.camera) {
    const auto& c = *options.camera;
    for (std::size_t i = 0; i < images.size(); ++i) {
      if (features[i].width != c.image_width || features[i].height != c.image_height) {
        throw Error("image '" + images[i].path.string() + "' is " +
                    std::to_string(features[i].width) + " x " + std::to_string(features[i].height) +
                    " px but --camera is for " + std::to_string(c.image_width) + " x " +
                    std::to_string(c.image_height) + " px");
      }
    }
    // Undistorted keypoints (COLMAP pixels) for guided matching with E.
    cv::Mat K, dist;
    cv::eigen2cv(c.camera_matrix, K);
    cv::eigen2cv(c.distortion_coefficients, dist);
    for (auto& f : features) {
      if (f.points_cv.empty()) continue;
      std::vector<cv::Point2f> u;
      cv::undistortPoints(f.points_cv, u, K, dist, cv::noArray(), K);
      for (std::size_t k = 0; k < u.size(); ++k) {
        f.points_undistorted_h[k] = Eigen::Vector3d(u[k].x + 0.5, u[k].y + 0.5, 1.0);
      }
    }
  }
  for (std::size_t i = 0; i < images.size(); ++i) {
    run.keypoints.emplace_back(images[i].name, static_cast<int>(features[i].keypoints.size()));
  }
  const auto t1 = std::chrono::steady_clock::now();

  std::vector<std::unique_ptr<Searcher>> searchers;
  for (std::size_t i = 0; i < images.size(); ++i) {
    searchers.push_back(std::make_unique<Searcher>(features[i].descriptors_f, options.matching,
                                                   options.seed * 1000003ULL + i));
  }
  std::vector<std::vector<Tentative>> tentative(pairs.size());
  std::vector<Verified> verified(pairs.size());
  std::vector<std::size_t> tentative_count(pairs.size(), 0);  // before guided matching
  run.pairs.resize(pairs.size());
  progress.Start("matching + RANSAC", pairs.size());
  core::ParallelFor(0, static_cast<std::int64_t>(pairs.size()), [&](std::int64_t p) {
    const auto [a, b] = pairs[static_cast<std::size_t>(p)];
    const auto& f1 = features[static_cast<std::size_t>(a)];
    const auto& f2 = features[static_cast<std::size_t>(b)];
    auto& t = tentative[static_cast<std::size_t>(p)];
    t = MatchPair(f1, f2, *searchers[static_cast<std::size_t>(a)],
                  *searchers[static_cast<std::size_t>(b)], options.matching);
    auto& v = verified[static_cast<std::size_t>(p)];
    v = Verify(f1, f2, t, options,
               PairSeed(options.seed, static_cast<std::uint32_t>(a + 1),
                        static_cast<std::uint32_t>(b + 1)));
    const std::size_t num_tentative = t.size();
    tentative_count[static_cast<std::size_t>(p)] = num_tentative;
    int guided = 0;
    if (options.matching.guided && (v.model == "F" || v.model == "E")) {
      // Added to the verified matches (and to the matches table, after the tentative ones);
      // a keypoint already in a verified match is not matched twice.
      std::set<int> used1, used2;
      std::set<std::pair<int, int>> tentative_pairs;
      for (std::size_t k = 0; k < t.size(); ++k) {
        tentative_pairs.insert({t[k].i1, t[k].i2});
        if (v.inlier[k]) {
          used1.insert(t[k].i1);
          used2.insert(t[k].i2);
        }
      }
      for (const auto& g : GuidedMatches(f1, f2, v.geometry.F, v.model == "E", options)) {
        if (used1.count(g.i1) || used2.count(g.i2) || tentative_pairs.count({g.i1, g.i2})) {
          continue;
        }
        t.push_back(g);
        v.inlier.push_back(1);
        v.geometry.inlier_matches.push_back(
            {static_cast<std::uint32_t>(g.i1), static_cast<std::uint32_t>(g.i2)});
        const bool und = v.model == "E";
        v.residuals_px.push_back(SampsonPx(
            v.geometry.F, (und ? f1.points_undistorted_h : f1.points_h)[static_cast<std::size_t>(g.i1)],
            (und ? f2.points_undistorted_h : f2.points_h)[static_cast<std::size_t>(g.i2)]));
        ++guided;
      }
    }
    PairStats& s = run.pairs[static_cast<std::size_t>(p)];
    s.name1 = images[static_cast<std::size_t>(a)].name;
    s.name2 = images[static_cast<std::size_t>(b)].name;
    s.image_id1 = static_cast<std::uint32_t>(a + 1);
    s.image_id2 = static_cast<std::uint32_t>(b + 1);
    s.tentative = static_cast<int>(num_tentative);
    s.inliers = static_cast<int>(v.geometry.inlier_matches.size());
    s.guided = guided;
    s.inlier_ratio = num_tentative == 0 ? 0.0
                                        : static_cast<double>(s.inliers - guided) /
                                              static_cast<double>(num_tentative);
    s.config = static_cast<int>(v.geometry.config);
    s.model = v.model;
    std::vector<double> rb, ra, db, da;
    for (std::size_t k = 0; k < t.size(); ++k) {
      if (k < num_tentative) {
        rb.push_back(t[k].ratio);
        db.push_back(t[k].distance);
      }
      if (v.inlier[k]) {
        ra.push_back(t[k].ratio);
        da.push_back(t[k].distance);
      }
    }
    s.ratio_before = Summarize(rb);
    s.ratio_after = Summarize(ra);
    s.distance_before = Summarize(db);
    s.distance_after = Summarize(da);
    s.residual_px = Summarize(v.residuals_px);
    progress.Advance();
  });
  progress.Finish();
  run.seconds_features = std::chrono::duration<double>(t1 - t0).count();
  run.seconds_matching = core::Seconds(t1);
  std::vector<double> all_t, all_i;
  for (std::size_t p = 0; p < pairs.size(); ++p) {
    for (std::size_t k = 0; k < tentative[p].size(); ++k) {
      if (k < tentative_count[p]) all_t.push_back(tentative[p][k].distance);
      if (verified[p].inlier[k]) all_i.push_back(tentative[p][k].distance);
    }
  }
  run.distance_hist_tentative = Histogram(all_t, options.distance_histogram_bins);
  run.distance_hist_inliers = Histogram(all_i, options.distance_histogram_bins);

  // Database: written beside the target and renamed over it only when complete.
  const std::filesystem::path temp =
      database.parent_path() /
      ("." + database.filename().string() + ".tmp." + std::to_string(::getpid()));
  std::error_code ec;
  std::filesystem::remove(temp, ec);
  try {
    {
      io::ColmapDatabase db(temp, io::ColmapDatabaseMode::kCreate);
      db.BeginTransaction();
      std::map<std::pair<int, int>, std::uint32_t> camera_by_size;
      std::uint32_t shared_camera = 0;
      if (options.camera) {
        shared_camera = db.AddCamera(io::CameraFromIntrinsics(*options.camera), true);
      }
      for (std::size_t i = 0; i < images.size(); ++i) {
        const auto& f = features[i];
        std::uint32_t camera_id = shared_camera;
        if (!options.camera) {
          const auto key = std::make_pair(f.width, f.height);
          auto it = camera_by_size.find(key);
          if (it == camera_by_size.end()) {
            const auto cam = geometry::Camera::Create(
                geometry::CameraModel::kSimpleRadial,
                kDefaultFocalFactor * std::max(f.width, f.height), f.width, f.height);
            it = camera_by_size.emplace(key, db.AddCamera(cam, false)).first;
          }
          camera_id = it->second;
        }
        io::ColmapDatabaseImage im;
        im.image_id = static_cast<std::uint32_t>(i + 1);
        im.name = images[i].name;
        im.camera_id = camera_id;
        db.AddImage(im, true);
        db.WriteKeypoints(im.image_id, f.keypoints);
        io::ColmapDescriptors d(f.descriptors_u8.rows, 128);
        for (int r = 0; r < f.descriptors_u8.rows; ++r) {
          std::copy_n(f.descriptors_u8.ptr<std::uint8_t>(r), 128, d.row(r).data());
        }
        db.WriteDescriptors(im.image_id, d);
      }
      for (std::size_t p = 0; p < pairs.size(); ++p) {
        const auto id1 = static_cast<std::uint32_t>(pairs[p].first + 1);
        const auto id2 = static_cast<std::uint32_t>(pairs[p].second + 1);
        std::vector<io::ColmapMatch> m;
        for (const auto& t : tentative[p]) {
          m.push_back({static_cast<std::uint32_t>(t.i1), static_cast<std::uint32_t>(t.i2)});
        }
        db.WriteMatches(id1, id2, m);
        db.WriteTwoViewGeometry(id1, id2, verified[p].geometry);
      }
      db.Commit();
    }
    std::filesystem::rename(temp, database, ec);
    if (ec) throw Error("cannot write '" + database.string() + "': " + ec.message());
  } catch (...) {
    std::filesystem::remove(temp, ec);
    throw;
  }
  return run;
}

std::string MatchResultsJsonText(const MatchRun& run, const MatchRunOptions& options) {
  nlohmann::json j;
  nlohmann::json kp = nlohmann::json::array();
  long total_kp = 0;
  for (const auto& [name, n] : run.keypoints) {
    kp.push_back({{"image", name}, {"keypoints", n}});
    total_kp += n;
  }
  j["images"] = kp;
  j["keypoints_total"] = total_kp;
  nlohmann::json rows = nlohmann::json::array();
  long tentative = 0, inliers = 0;
  int verified = 0;
  for (const auto& p : run.pairs) {
    rows.push_back({{"image1", p.name1},
                    {"image2", p.name2},
                    {"image_id1", p.image_id1},
                    {"image_id2", p.image_id2},
                    {"tentative", p.tentative},
                    {"inliers", p.inliers},
                    {"guided", p.guided},
                    {"inlier_ratio", p.inlier_ratio},
                    {"config", p.config},
                    {"model", p.model},
                    {"ratio_before", SummaryJson(p.ratio_before)},
                    {"ratio_after", SummaryJson(p.ratio_after)},
                    {"distance_before", SummaryJson(p.distance_before)},
                    {"distance_after", SummaryJson(p.distance_after)},
                    {"residual_px", SummaryJson(p.residual_px)}});
    tentative += p.tentative;
    inliers += p.inliers;
    verified += p.inliers > 0;
  }
  j["pairs"] = rows;
  j["pairs_total"] = run.pairs.size();
  j["pairs_verified"] = verified;
  j["tentative_total"] = tentative;
  j["inliers_total"] = inliers;
  j["distance_histogram"] = {{"range", {0.0, 1.0}},
                             {"unit", "descriptor L2 distance / 512 (unit-norm descriptors)"},
                             {"bins", options.distance_histogram_bins},
                             {"tentative", run.distance_hist_tentative},
                             {"inliers", run.distance_hist_inliers}};
  j["seconds_features"] = run.seconds_features;
  j["seconds_matching"] = run.seconds_matching;
  return j.dump();
}

std::string MatchPairsCsv(const MatchRun& run) {
  std::ostringstream out;
  out.precision(6);
  out << "image1,image2,tentative,inliers,inlier_ratio,config,model,ratio_mean_before,"
         "ratio_mean_after,distance_mean_before,distance_mean_after,distance_median_before,"
         "distance_median_after,residual_mean_px,residual_median_px,residual_max_px\n";
  for (const auto& p : run.pairs) {
    out << p.name1 << ',' << p.name2 << ',' << p.tentative << ',' << p.inliers << ','
        << p.inlier_ratio << ',' << p.config << ',' << p.model << ',' << p.ratio_before.mean << ','
        << p.ratio_after.mean << ',' << p.distance_before.mean << ',' << p.distance_after.mean
        << ',' << p.distance_before.median << ',' << p.distance_after.median << ','
        << p.residual_px.mean << ',' << p.residual_px.median << ',' << p.residual_px.max << '\n';
  }
  return out.str();
}

void WriteMatchPairPng(const std::filesystem::path& path, const std::filesystem::path& database,
                       const ImageInput& image1, const ImageInput& image2) {
  io::ColmapDatabase db(database, io::ColmapDatabaseMode::kReadOnly);
  const auto im1 = db.FindImage(image1.name), im2 = db.FindImage(image2.name);
  if (!im1 || !im2) {
    throw Error("--draw-pair: '" + (!im1 ? image1.name : image2.name) + "' is not in '" +
                database.string() + "'");
  }
  const auto kp1 = db.ReadKeypoints(im1->image_id), kp2 = db.ReadKeypoints(im2->image_id);
  const auto tentative = db.ReadMatches(im1->image_id, im2->image_id);
  const auto tvg = db.ReadTwoViewGeometry(im1->image_id, im2->image_id);
  std::set<std::pair<std::uint32_t, std::uint32_t>> inliers;
  if (tvg) {
    for (const auto& m : tvg->inlier_matches) inliers.insert({m.point2D_idx1, m.point2D_idx2});
  }
  cv::Mat a = io::ReadPhoto(image1.path, io::PhotoChannels::kBgr);
  cv::Mat b = io::ReadPhoto(image2.path, io::PhotoChannels::kBgr);
  const int h = std::max(a.rows, b.rows);
  cv::Mat canvas(h, a.cols + b.cols, CV_8UC3, cv::Scalar(255, 255, 255));
  a.copyTo(canvas(cv::Rect(0, 0, a.cols, a.rows)));
  b.copyTo(canvas(cv::Rect(a.cols, 0, b.cols, b.rows)));
  const int thick = std::max(1, static_cast<int>(std::lround(canvas.cols / 1600.0)));
  auto draw = [&](const io::ColmapMatch& m, const cv::Scalar& colour) {
    if (m.point2D_idx1 >= kp1.size() || m.point2D_idx2 >= kp2.size()) return;
    const auto& k1 = kp1[m.point2D_idx1];
    const auto& k2 = kp2[m.point2D_idx2];
    const cv::Point2d p(k1.x - 0.5, k1.y - 0.5), q(k2.x - 0.5 + a.cols, k2.y - 0.5);
    cv::line(canvas, p, q, colour, thick, cv::LINE_AA);
    cv::circle(canvas, p, 2 * thick, colour, thick, cv::LINE_AA);
    cv::circle(canvas, q, 2 * thick, colour, thick, cv::LINE_AA);
  };
  // At most kMaxDrawn lines of each kind, evenly subsampled, so the figure stays legible.
  constexpr std::size_t kMaxDrawn = 250;
  std::vector<io::ColmapMatch> rejected;
  for (const auto& m : tentative) {
    if (!inliers.count({m.point2D_idx1, m.point2D_idx2})) rejected.push_back(m);
  }
  const std::vector<io::ColmapMatch> kept =
      tvg ? tvg->inlier_matches : std::vector<io::ColmapMatch>();
  auto draw_some = [&](const std::vector<io::ColmapMatch>& list, const cv::Scalar& colour) {
    const std::size_t step = std::max<std::size_t>(1, (list.size() + kMaxDrawn - 1) / kMaxDrawn);
    for (std::size_t k = 0; k < list.size(); k += step) draw(list[k], colour);
  };
  draw_some(rejected, cv::Scalar(40, 40, 220));
  draw_some(kept, cv::Scalar(60, 180, 60));
  char label[240];
  std::snprintf(label, sizeof label,
                "%s - %s: %zu tentative, %zu inliers (green), %zu rejected (red)%s",
                image1.name.c_str(), image2.name.c_str(), tentative.size(), inliers.size(),
                rejected.size(),
                std::max(rejected.size(), kept.size()) > kMaxDrawn ? "; subsampled" : "");
  cv::putText(canvas, label, cv::Point(10, 10 + 20 * thick), cv::FONT_HERSHEY_SIMPLEX,
              0.6 * thick, cv::Scalar(0, 0, 0), 3 * thick, cv::LINE_AA);
  cv::putText(canvas, label, cv::Point(10, 10 + 20 * thick), cv::FONT_HERSHEY_SIMPLEX,
              0.6 * thick, cv::Scalar(255, 255, 255), thick, cv::LINE_AA);
  std::vector<unsigned char> png;
  if (!cv::imencode(".png", canvas, png)) throw Error("cannot encode '" + path.string() + "'");
  core::WriteFileAtomically(path, [&](std::ostream& out) {
    out.write(reinterpret_cast<const char*>(png.data()), static_cast<std::streamsize>(png.size()));
  });
}

}  // namespace tk::photo
