// The network: gradient checks of the attention blocks and the losses (finite differences in
// double), weight files and a mismatched architecture. The short training run is in
// tests/tools/segment_e2e_test.cpp (it needs a synth tunnel).
#include <gtest/gtest.h>

#include <filesystem>

#include "tk/core/error.hpp"
#include "tk/core/parallel.hpp"
#include "tk/segmentation/network.hpp"
#include "tk/testing/temp_dir.hpp"

namespace {

using namespace tk::segmentation;

// Central differences with h = 1e-6 in double: truncation ~h^2, rounding ~1e-16 / h = 1e-10;
// relative errors of correct gradients are ~1e-8, a wrong term gives > 1e-2.
constexpr double kGradientTolerance = 1e-5;

TEST(NetworkGradients, SpatialAttentionGase) {
  for (std::uint64_t seed : {1u, 2u}) {
    EXPECT_LT(GradientCheckMaxError("spatial_attention", seed), kGradientTolerance);
    EXPECT_LT(GradientCheckMaxError("gase", seed), kGradientTolerance);
  }
}

TEST(NetworkGradients, Losses) {
  for (const char* loss : {"ce", "focal", "dice", "focal+dice"}) {
    EXPECT_LT(GradientCheckMaxError(loss, 3), kGradientTolerance) << loss;
  }
  EXPECT_THROW(GradientCheckMaxError("nothing", 1), tk::UsageError);
}

TEST(NetworkWeights, RoundTripAndArchitectureMismatch) {
  tk::core::SetThreadCount(1);  // tiny tensors: threads only add synchronisation
  tk::testing::TempDir dir;
  NetworkOptions o;
  o.points = 64;
  o.width = 0.25;
  o.classes = 3;
  Network a(o, 1);
  a.SaveWeights(dir / "w.bin");
  Network b(o, 2);
  b.LoadWeights(dir / "w.bin");
  std::vector<float> xyz(2 * 64 * 3);
  for (std::size_t i = 0; i < xyz.size(); ++i) xyz[i] = static_cast<float>((i * 37 % 101) * 0.05 - 2.5);
  std::vector<float> pa, pb;
  a.Predict(xyz, 2, &pa);
  b.Predict(xyz, 2, &pb);
  ASSERT_EQ(pa.size(), 2u * 64 * 3);
  EXPECT_EQ(pa, pb);
  NetworkOptions other = o;
  other.gase = false;
  Network c(other, 1);
  try {
    c.LoadWeights(dir / "w.bin");
    FAIL() << "loaded weights of another architecture";
  } catch (const tk::Error& e) {
    EXPECT_NE(std::string(e.what()).find("another architecture"), std::string::npos) << e.what();
  }
}

// The extra input channel reaches the output: labels given by the sign of the extra channel
// alone (the coordinates are noise) are learnt by a tiny network in a few dozen steps, and
// predicted through the same channel layout.
TEST(NetworkExtraInputs, AClassCarriedOnlyByTheExtraChannelIsLearnt) {
  tk::core::SetThreadCount(1);
  NetworkOptions o;
  o.points = 64;
  o.width = 0.25;
  o.classes = 2;
  o.extra_inputs = 1;
  o.radii = {0.5, 1, 2, 4};
  o.neighbours = {8, 8, 8, 8};
  auto make_block = [](std::uint64_t seed) {
    TrainBlock b;
    std::uint64_t s = seed * 2654435761u + 1;
    auto next = [&s] {
      s = s * 6364136223846793005ULL + 1442695040888963407ULL;
      return static_cast<double>(s >> 11) / 9007199254740992.0;
    };
    for (int i = 0; i < 64; ++i) {
      b.xyz.emplace_back(static_cast<float>(4 * next() - 2), static_cast<float>(4 * next() - 2),
                         static_cast<float>(4 * next() - 2));
      const bool object = next() < 0.3;
      b.extra.push_back(object ? 3.0f : 0.0f);
      b.labels.push_back(object ? 1 : 0);
    }
    return b;
  };
  std::vector<TrainBlock> blocks;
  for (std::uint64_t k = 0; k < 16; ++k) blocks.push_back(make_block(k));
  TrainOptions t;
  t.batch = 4;
  t.epochs = 6;
  t.steps_per_epoch = 10;
  t.lr = 1e-2;
  t.jitter_m = 0;
  t.loss.type = "ce";
  Network net(o, 7);
  net.Train(blocks, t, 1, [](const EpochLog&) {});
  const TrainBlock test = make_block(99);
  std::vector<float> inputs;
  for (std::size_t i = 0; i < test.xyz.size(); ++i) {
    inputs.insert(inputs.end(), {test.xyz[i].x(), test.xyz[i].y(), test.xyz[i].z(), test.extra[i]});
  }
  std::vector<float> probs;
  net.Predict(inputs, 1, &probs);
  int correct = 0;
  for (std::size_t i = 0; i < test.labels.size(); ++i) correct += (probs[2 * i + 1] > probs[2 * i]) == (test.labels[i] == 1);
  EXPECT_GE(correct, 60) << "of 64";
  // A block whose extra channels do not match its points is refused.
  std::vector<TrainBlock> broken = {test};
  broken[0].extra.pop_back();
  EXPECT_THROW(net.Train(broken, t, 1, [](const EpochLog&) {}), std::invalid_argument);
}

}  // namespace
