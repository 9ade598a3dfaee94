// The tunnel-adapted PointNet++ of [tunnel-pointnet] §2.2 (libtorch inside network_torch.cpp
// only; this header is torch-free).
//
// Architecture: four set-abstraction (SA) layers, each farthest point sampling `centres[l]`
// centres, grouping up to `neighbours[l]` points within `radii[l]` (ball query, sampling.hpp),
// a shared MLP (1x1 conv + batch norm + ReLU) on (feature, offset / radius), optional lightweight
// spatial attention (§2.2.2 (1): 1x1 conv C -> C/r, ReLU, 1x1 conv -> 1, sigmoid, broadcast
// multiply) and a max over the neighbours; four feature-propagation (FP) layers (3-NN inverse
// distance interpolation + skip + MLP), each preceded by the optional geometry-aware SE (GASE,
// §2.2.2 (2): SE path sigmoid(FC(ReLU(FC(mean over points)))) times a geometric path
// sigmoid(FC(ReLU(FC([mean, variance of x y z])))), channel-wise); a head of two 1x1 convs with
// dropout 0.5. Channel widths are the classic PointNet++ ones times `width`.
//
// Losses (§2.2.3): ce, focal (alpha 0.25, gamma 2: -alpha (1 - p_t)^gamma log p_t, mean over
// points), dice (soft, 1 - mean over classes of (2 sum p y + eps) / (sum p + sum y + eps),
// eps 1), focal+dice (weights 1 and 1).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace tk::segmentation {

// False when the library was built without libtorch: every function below then throws tk::Error.
bool TorchAvailable();

struct NetworkOptions {
  int points = 2048;                          // points per block sample (network input)
  std::vector<double> radii = {1, 2, 4, 10};  // SA radii [m] (classic: 0.1, 0.2, 0.4, 0.8)
  std::vector<int> neighbours = {32, 32, 32, 32};
  std::vector<int> centres;  // SA centres; empty = points / 4, / 16, / 64, / 256
  double width = 1.0;        // channel multiplier of the classic widths (32 ... 512)
  bool spatial_attention = true;
  bool gase = true;
  int reduction = 4;  // attention channel reduction r
  int classes = 9;
  // Per-point input channels after (s, h, v): 0 for the paper's network; 1 when the input also
  // carries the wall-fit residual (segment_run.hpp). They enter SA1 and the last skip as features.
  int extra_inputs = 0;

  int InputChannels() const { return 3 + extra_inputs; }

  std::vector<int> Centres() const;  // the effective list
  bool Check(std::string* why) const;
};

struct LossOptions {
  std::string type = "focal+dice";  // ce | focal | dice | focal+dice
  double focal_alpha = 0.25;
  double focal_gamma = 2.0;
  double focal_weight = 1.0;
  double dice_weight = 1.0;
  double dice_eps = 1.0;

  bool Check(std::string* why) const;
};

struct TrainOptions {
  LossOptions loss;
  double lr = 1e-3;
  double weight_decay = 1e-4;
  double lr_decay = 0.7;      // every lr_step_epochs
  int lr_step_epochs = 10;
  double lr_floor = 1e-5;
  int batch = 16;
  int epochs = 100;
  int steps_per_epoch = 0;    // 0: one pass over the blocks (blocks / batch, at least 1)
  double jitter_m = 0.01;     // augmentation: Gaussian jitter of the inputs
  bool flip = true;           // augmentation: mirror h with probability 1/2
  std::uint64_t seed = 1;

  bool Check(std::string* why) const;
};

// One training block: points in block coordinates (s - s_mid, h, v), their extra input channels
// (xyz.size() * extra_inputs values, point-major) and their class ids.
struct TrainBlock {
  std::vector<Eigen::Vector3f> xyz;
  std::vector<float> extra;
  std::vector<std::uint8_t> labels;
};

struct EpochLog {
  int epoch = 0;  // 1-based
  double loss = 0, lr = 0, seconds = 0, accuracy = 0;  // mean loss, train accuracy on the samples
};

class Network {
 public:
  // Initialises the weights from `seed` (torch's generator). Throws tk::Error without libtorch.
  Network(const NetworkOptions& options, std::uint64_t seed);
  ~Network();
  Network(const Network&) = delete;
  Network& operator=(const Network&) = delete;

  const NetworkOptions& options() const { return options_; }
  std::int64_t ParameterCount() const;

  // Where the tensors live: "cpu", "cuda", or "auto" (CUDA when this libtorch has it and a GPU is
  // there, else the CPU). Returns the device used; throws tk::Error for "cuda" without CUDA.
  // Sampling and grouping run on the CPU either way (sampling.hpp); call before training.
  std::string UseDevice(const std::string& name);

  // Training from epoch `first_epoch` (1-based; > 1 after --resume) to options.epochs.
  // `on_epoch` is called after each epoch (checkpointing, progress); it may throw to stop.
  void Train(const std::vector<TrainBlock>& blocks, const TrainOptions& options, int first_epoch,
             const std::function<void(const EpochLog&)>& on_epoch);

  // Class probabilities for `batch` inputs of options().points points each: `inputs` has
  // batch * points * InputChannels() floats (x, y, z, then the extra channels of each point),
  // probs receives batch * points * classes floats (eval mode).
  void Predict(const std::vector<float>& inputs, int batch, std::vector<float>* probs);

  // Weights: a flat file of named float32 tensors. Load throws tk::Error naming the file when a
  // name or shape differs (a model of another architecture).
  void SaveWeights(const std::filesystem::path& path) const;
  void LoadWeights(const std::filesystem::path& path);
  // Optimiser state for --resume (the weights are saved separately).
  void SaveOptimizer(const std::filesystem::path& path) const;
  void LoadOptimizer(const std::filesystem::path& path, const TrainOptions& options);

 private:
  struct Impl;
  NetworkOptions options_;
  std::unique_ptr<Impl> impl_;
};

// Gradient checks for the tests: analytic gradients of `what` (spatial_attention, gase, ce,
// focal, dice, focal+dice) on tiny random double tensors against central finite differences.
// Returns the largest relative error |g_a - g_n| / max(1e-6, |g_a| + |g_n|) over the entries.
double GradientCheckMaxError(const std::string& what, std::uint64_t seed);

}  // namespace tk::segmentation
