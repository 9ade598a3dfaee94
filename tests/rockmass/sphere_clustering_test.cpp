#include "tk/rockmass/sphere_clustering.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "tk/geometry/orientation.hpp"

namespace tk::rockmass {
namespace {

constexpr double kMeanToleranceDeg = 3.0;  // the bar for set orientations
constexpr double kFisherK = 80.0;          // ~9 deg cone: a typical well-defined joint set

// A Fisher-distributed unit vector around `mean` (inverse-CDF on cos theta).
Eigen::Vector3d SampleFisher(const Eigen::Vector3d& mean, double kappa, core::Rng& rng) {
  const double u = rng.Uniform();
  const double w = 1.0 + std::log(u + (1.0 - u) * std::exp(-2.0 * kappa)) / kappa;
  const double phi = rng.Uniform(0, 2 * M_PI);
  const double s = std::sqrt(std::max(0.0, 1 - w * w));
  const Eigen::Vector3d a = mean.unitOrthogonal(), b = mean.cross(a);
  return w * mean + s * (std::cos(phi) * a + std::sin(phi) * b);
}

struct TrueSet {
  geometry::Orientation o;
  int count;
};

// Poles of three sets that defeat clustering on (dip, dip direction) numbers: one straddling dip
// direction 0/360, one near horizontal, one steep; both normal signs mixed in, plus 5 % noise.
void MakeSets(const std::vector<TrueSet>& sets, core::Rng& rng, std::vector<Eigen::Vector3d>* axes,
              std::vector<int>* truth) {
  for (std::size_t s = 0; s < sets.size(); ++s) {
    const Eigen::Vector3d mean = geometry::NormalFromOrientation(sets[s].o);
    for (int i = 0; i < sets[s].count; ++i) {
      Eigen::Vector3d v = SampleFisher(mean, kFisherK, rng);
      if (rng.Uniform() < 0.5) v = -v;
      axes->push_back(v);
      truth->push_back(static_cast<int>(s));
    }
  }
  const int noise = static_cast<int>(axes->size() / 20);
  for (int i = 0; i < noise; ++i) {
    axes->push_back(Eigen::Vector3d(rng.Normal(), rng.Normal(), rng.Normal()).normalized());
    truth->push_back(-1);
  }
}

double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::min(1.0, std::abs(a.normalized().dot(b.normalized())))) * 180 / M_PI;
}

class SphereClusteringTest : public ::testing::TestWithParam<ClusterMethod> {};

TEST_P(SphereClusteringTest, FindsSetsAcrossNorthAndNearHorizontal) {
  const std::vector<TrueSet> sets = {{{65, 358}, 3000}, {{8, 140}, 2000}, {{80, 250}, 1500}};
  core::Rng rng(5);
  std::vector<Eigen::Vector3d> axes;
  std::vector<int> truth;
  MakeSets(sets, rng, &axes, &truth);
  const std::vector<double> weights(axes.size(), 1.0);

  SphereClusterOptions options;
  options.method = GetParam();
  options.initial_clusters = GetParam() == ClusterMethod::kKMeans ? 3 : 4;
  core::Rng cluster_rng(1);
  const auto result = ClusterAxes(axes, weights, options, cluster_rng);
  ASSERT_EQ(result.clusters.size(), sets.size()) << ClusterMethodName(GetParam());
  // Clusters come by weight, the sets were made by decreasing count.
  for (std::size_t s = 0; s < sets.size(); ++s) {
    const Eigen::Vector3d truth_axis = geometry::NormalFromOrientation(sets[s].o);
    EXPECT_LT(AngleDeg(result.clusters[s].mean_axis, truth_axis), kMeanToleranceDeg)
        << "set " << s << " " << ClusterMethodName(GetParam());
    // Fisher K of the recovered set is of the right order (noise and truncation bias it).
    EXPECT_GT(result.clusters[s].fisher_k, kFisherK / 2);
    EXPECT_LT(result.clusters[s].fisher_k, kFisherK * 2);
  }
  // Members of each true set are labelled as one cluster: the 0/360 set is not cut in two.
  int agree = 0, total = 0;
  for (std::size_t i = 0; i < axes.size(); ++i) {
    if (truth[i] < 0) continue;
    ++total;
    agree += result.label[i] == truth[i];
  }
  EXPECT_GT(static_cast<double>(agree) / total, 0.97);
}

INSTANTIATE_TEST_SUITE_P(Methods, SphereClusteringTest,
                         ::testing::Values(ClusterMethod::kIsodata, ClusterMethod::kKMeans,
                                           ClusterMethod::kDensityPeaks),
                         [](const ::testing::TestParamInfo<ClusterMethod>& p) { return ClusterMethodName(p.param); });

TEST(SphereClustering, IsodataSplitsAnOverwideStartAndMergesDuplicates) {
  const std::vector<TrueSet> sets = {{{45, 30}, 1000}, {{45, 210 - 90}, 1000}};
  core::Rng rng(9);
  std::vector<Eigen::Vector3d> axes;
  std::vector<int> truth;
  MakeSets(sets, rng, &axes, &truth);
  SphereClusterOptions options;
  options.initial_clusters = 1;  // must split
  core::Rng r1(2);
  EXPECT_EQ(ClusterAxes(axes, std::vector<double>(axes.size(), 1.0), options, r1).clusters.size(),
            2u);
  options.initial_clusters = 6;  // must merge / discard
  core::Rng r2(2);
  EXPECT_EQ(ClusterAxes(axes, std::vector<double>(axes.size(), 1.0), options, r2).clusters.size(),
            2u);
}

TEST(SphereClustering, IsodataOpensAClusterForASetNoSeedReached) {
  // A dominant set and a small one 32 deg away: the small set's members widen the dominant
  // cluster to ~12 deg RMS, below the split threshold, so only the uncovered-mass step finds it.
  const std::vector<TrueSet> sets = {{{88, 358}, 5000}, {{60, 180 + 178}, 400}};
  core::Rng rng(21);
  std::vector<Eigen::Vector3d> axes;
  std::vector<int> truth;
  MakeSets(sets, rng, &axes, &truth);
  SphereClusterOptions options;
  options.initial_clusters = 1;
  core::Rng r(1);
  const auto result = ClusterAxes(axes, std::vector<double>(axes.size(), 1.0), options, r);
  ASSERT_EQ(result.clusters.size(), 2u);
  EXPECT_LT(AngleDeg(result.clusters[1].mean_axis, geometry::NormalFromOrientation(sets[1].o)),
            kMeanToleranceDeg);
}

// After the likelihood relabelling no set holds less than the minimum share: a cluster the
// relabelling leaves below it is dropped and its members go to the others (as ISODATA drops one
// before it). The scenes: a broad fracture-like spread (K = 8) beside two joint sets, one of them
// small and tight, at four generator seeds. Without the drop, seeds 1-3 each ended with one or
// two of their 8 clusters under the minimum share.
TEST(SphereClustering, NoSetIsLeftUnderTheMinimumShareByTheRelabelling) {
  int relabel_rounds_above_one = 0;
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    core::Rng rng(seed);
    std::vector<Eigen::Vector3d> axes;
    const auto add = [&](const geometry::Orientation& o, double kappa, int count) {
      const Eigen::Vector3d mean = geometry::NormalFromOrientation(o);
      for (int i = 0; i < count; ++i) axes.push_back(SampleFisher(mean, kappa, rng));
    };
    add({85, 350}, 8.0, 3000);  // the fracture
    add({80, 340}, 300.0, 200);
    add({60, 180}, 150.0, 900);
    add({70, 30}, 150.0, 900);
    SphereClusterOptions options;
    core::Rng r(seed);
    const auto result = ClusterAxes(axes, std::vector<double>(axes.size(), 1.0), options, r);
    relabel_rounds_above_one += result.likelihood_rounds > 1 ? 1 : 0;
    EXPECT_LT(result.likelihood_rounds, kMaxLikelihoodRounds) << "seed " << seed;
    std::vector<double> held(result.clusters.size(), 0.0);
    for (int l : result.label) {
      if (l >= 0) held[static_cast<std::size_t>(l)] += 1.0;
    }
    for (std::size_t c = 0; c < held.size(); ++c) {
      EXPECT_GE(held[c], options.min_cluster_share * static_cast<double>(axes.size()))
          << "seed " << seed << ", cluster " << c << " of " << held.size();
    }
  }
  EXPECT_GT(relabel_rounds_above_one, 0);
}

// Two tight sets (Fisher K = 800) in a uniform scatter over the sphere, 30 % of the members (as
// non-joint surface among joints): with the uniform background in the likelihood relabelling
// (SphereClusterOptions::uniform_background) each set holds within the share bar (2 points) of
// its own members' share, the scatter forms no cluster of its own and the noise is within 2 points
// of the scatter's share, at four generator seeds. Measured 35.41-35.65 % (truth 35 %), noise
// 28.81-29.13 %. Without the background each set took the scatter inside its noise angle
// (25 deg, 9.4 % of the hemisphere): 37.44-38.10 %, and three seeds kept one or two clusters of
// scatter at 3.00-3.13 %.
TEST(SphereClustering, TheUniformBackgroundKeepsAScatterOutOfTheSets) {
  constexpr double kShareTolerance = 0.02;  // the bar for set shares
  constexpr int kSetMembers = 3500, kScatter = 3000;
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    core::Rng rng(seed);
    std::vector<Eigen::Vector3d> axes;
    const std::vector<geometry::Orientation> sets = {{60, 180}, {70, 30}};
    for (const auto& o : sets) {
      for (int i = 0; i < kSetMembers; ++i) {
        axes.push_back(SampleFisher(geometry::NormalFromOrientation(o), 800.0, rng));
      }
    }
    for (int i = 0; i < kScatter; ++i) axes.push_back(Eigen::Vector3d(rng.Normal(), rng.Normal(), rng.Normal()));
    const double n = static_cast<double>(axes.size());
    SphereClusterOptions options;
    options.uniform_background = true;
    core::Rng r(seed);
    const auto result = ClusterAxes(axes, std::vector<double>(axes.size(), 1.0), options, r);
    ASSERT_EQ(result.clusters.size(), sets.size()) << "seed " << seed;
    for (const auto& o : sets) {
      const SphereCluster* best = nullptr;
      const Eigen::Vector3d truth = geometry::NormalFromOrientation(o);
      for (const auto& c : result.clusters) {
        if (!best || AngleDeg(c.mean_axis, truth) < AngleDeg(best->mean_axis, truth)) best = &c;
      }
      EXPECT_LT(AngleDeg(best->mean_axis, truth), kMeanToleranceDeg);
      EXPECT_NEAR(best->weight / n, kSetMembers / n, kShareTolerance)
          << "seed " << seed << ", set " << o.dip_deg << "/" << o.dip_direction_deg;
    }
    EXPECT_NEAR(result.noise_share, kScatter / n, kShareTolerance) << "seed " << seed;
    EXPECT_GT(result.background_share, 0.0) << "seed " << seed;
  }
}

TEST(SphereClustering, DeterministicForASeedAndSafeOnEmptyInput) {
  core::Rng rng(3);
  std::vector<Eigen::Vector3d> axes;
  std::vector<int> truth;
  MakeSets({{{30, 100}, 500}, {{70, 300}, 500}}, rng, &axes, &truth);
  const std::vector<double> w(axes.size(), 1.0);
  core::Rng a(4), b(4);
  EXPECT_EQ(ClusterAxes(axes, w, {}, a).label, ClusterAxes(axes, w, {}, b).label);
  core::Rng c(4);
  const auto empty = ClusterAxes({Eigen::Vector3d::Zero()}, {1.0}, {}, c);
  EXPECT_TRUE(empty.clusters.empty());
  EXPECT_EQ(empty.label, std::vector<int>{-1});
}

}  // namespace
}  // namespace tk::rockmass
