// Clustering of axial unit vectors (plane poles: a and -a are the same plane) on the sphere, with
// weights (facet areas). [face-blasting] §3.2.1 groups structural planes by ISODATA on dip / dip
// direction; clustering the poles themselves on the sphere instead keeps sets whole that straddle
// dip direction 0/360 or lie near horizontal, where (dip, dip direction) pairs are far apart
// numerically though the planes are alike.
//
// Distances are axial angles acos(|a . b|). During the iterations a cluster's mean is the principal
// eigenvector of its weighted orientation tensor sum(w a a^T). The final labels (isodata, density)
// come from a Fisher-mixture likelihood and the reported mean is robust (RobustMeanAxis): a tight
// set's mean and spread ignore the tail of a broad neighbour reaching into it. Members farther
// than `noise_angle_deg` from every mean are noise (label -1). Clusters are returned by
// decreasing weight.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "tk/core/random.hpp"

namespace tk::rockmass {

enum class ClusterMethod {
  kIsodata,       // k-means with split / merge / discard steps (Ball & Hall), the paper's method
  kKMeans,        // plain spherical k-means with k = initial_clusters
  kDensityPeaks,  // peaks of a kernel density on the sphere (as DSE does on the stereonet)
};
const char* ClusterMethodName(ClusterMethod method);  // "isodata", "kmeans", "density"
ClusterMethod ClusterMethodFromName(const std::string& name);  // throws tk::UsageError

struct SphereClusterOptions {
  ClusterMethod method = ClusterMethod::kIsodata;
  int initial_clusters = 4;         // ISODATA start / k-means k
  int max_clusters = 8;             // ISODATA never splits beyond this
  double split_spread_deg = 15.0;   // ISODATA: split a cluster whose RMS angle exceeds this
  double merge_angle_deg = 15.0;    // merge clusters (or density peaks) closer than this
  double min_cluster_share = 0.03;  // discard clusters holding less of the total weight
  double noise_angle_deg = 25.0;    // farther from every mean: noise
  int max_iterations = 100;
  double bandwidth_deg = 8.0;       // density peaks: Gaussian kernel width on the sphere
  double min_peak_density = 0.5;    // density peaks: x the density of a uniform spread
  // isodata / density: the likelihood relabelling has a uniform component, whose facets are noise.
  // Off: on the triangles of noisy meshes it takes the sets' own tails (docs/structplanes.md).
  bool uniform_background = false;
  bool Check(std::string* why) const;
};

// The final relabelling by the Fisher mixture likelihood (isodata, density) runs until no label
// changes, at most this many rounds; a cluster it leaves under `min_cluster_share` is dropped and
// its members relabelled in the next round. On the triangles of `synth face`'s noisy resampled
// meshes it took 2-27 rounds and a last unchanged one (seeds 1-9 and the awkward scene). After a
// fixed 3 rounds the labels were still moving there (on the face of seed 2 618 in the fourth),
// and a joint set beside the fresh fracture still held the fracture triangles that its first,
// too wide spread had let in.
constexpr int kMaxLikelihoodRounds = 50;

struct SphereCluster {
  Eigen::Vector3d mean_axis = Eigen::Vector3d::UnitZ();  // unit, z >= 0
  double weight = 0;          // sum of member weights
  std::size_t members = 0;
  double rms_angle_deg = 0;   // weighted RMS angle of members to the mean
  double fisher_k = 0;        // Fisher concentration estimate (N - 1) / (N - R), axial-folded
  double cone63_deg = 0;      // 81 / sqrt(K): the cone holding ~63 % of the members
};

struct SphereClustering {
  std::vector<int> label;  // per input vector: cluster index or -1
  std::vector<SphereCluster> clusters;
  int iterations = 0;
  int likelihood_rounds = 0;  // of the final relabelling, the last one unchanged unless it hit the cap
  double noise_share = 0;       // of the weight: labelled -1
  // Of the weight: labelled -1 by the uniform background (uniform_background) in the last round,
  // though within the noise angle of a set.
  double background_share = 0;
};

// The robust mean axis of weighted axes, unit with z >= 0 (UnitZ when no axis has a positive
// weight): the spread s is the weighted median angle to the axial mean times 1.2011 (the
// RMS/median ratio of a Gaussian cap, floored at 1 deg), and the mean is the mode of the axes
// under a Gaussian kernel of 2 s / sqrt(2) (twice the per-axis spread), iterated from the axial
// mean (mean shift). Elements several spreads out on one side (the fracture patches that reach
// into a joint set beside the fresh fracture) do not pull it, while a symmetric set gives its
// axial mean. Used for the sets of ClusterAxes (isodata, density) and for structplanes' rims.
Eigen::Vector3d RobustMeanAxis(const std::vector<Eigen::Vector3d>& axes, const std::vector<double>& weights);

// `axes` need not be unit or upward; zero vectors and zero weights are left as noise.
// `centre_weights` (when given, one per axis, positive): the weights of the robust centre and
// spread of each set in the final likelihood relabelling and of the spread that ISODATA's split
// test measures, in place of `weights` (which still give the mixture weights, the reported means
// and everything else): structplanes gives an element (a patch, or a triangle by its
// neighbourhood) whose surface departs from its plane less say in where a set is taken to lie and
// how wide it is while the elements are labelled.
SphereClustering ClusterAxes(const std::vector<Eigen::Vector3d>& axes,
                             const std::vector<double>& weights,
                             const SphereClusterOptions& options, core::Rng& rng,
                             const std::vector<double>* centre_weights = nullptr);

}  // namespace tk::rockmass
