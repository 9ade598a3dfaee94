// The one translation unit that includes libtorch (30-60 s to compile): the network, its losses,
// the training loop, inference, weight files and the gradient checks.
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>

#include "tk/core/error.hpp"
#include "tk/core/parallel.hpp"
#include "tk/core/random.hpp"
#include "tk/core/timing.hpp"
#include "tk/segmentation/network.hpp"
#include "tk/segmentation/sampling.hpp"

namespace tk::segmentation {

bool TorchAvailable() { return true; }

namespace {

namespace nn = torch::nn;
using torch::Tensor;

int Ch(int classic, double width) { return std::max(8, static_cast<int>(std::lround(classic * width))); }

struct SpatialAttentionImpl : nn::Module {
  SpatialAttentionImpl(int channels, int reduction) {
    const int mid = std::max(1, channels / reduction);
    c1 = register_module("c1", nn::Conv2d(nn::Conv2dOptions(channels, mid, 1)));
    c2 = register_module("c2", nn::Conv2d(nn::Conv2dOptions(mid, 1, 1)));
  }
  // x: (B, C, S, K) -> x * sigmoid(c2(relu(c1(x)))), the (B, 1, S, K) map broadcast over C.
  Tensor forward(const Tensor& x) { return x * torch::sigmoid(c2(torch::relu(c1(x)))); }
  nn::Conv2d c1{nullptr}, c2{nullptr};
};
TORCH_MODULE(SpatialAttention);

struct GaseImpl : nn::Module {
  GaseImpl(int channels, int reduction) {
    const int mid = std::max(4, channels / reduction);
    s1 = register_module("s1", nn::Linear(channels, mid));
    s2 = register_module("s2", nn::Linear(mid, channels));
    g1 = register_module("g1", nn::Linear(6, mid));
    g2 = register_module("g2", nn::Linear(mid, channels));
  }
  // x: (B, C, S) features, xyz: (B, S, 3) their coordinates.
  Tensor forward(const Tensor& x, const Tensor& xyz) {
    const Tensor z = torch::sigmoid(s2(torch::relu(s1(x.mean(2)))));
    const Tensor mean = xyz.mean(1);
    const Tensor var = (xyz - mean.unsqueeze(1)).pow(2).mean(1);
    const Tensor w = torch::sigmoid(g2(torch::relu(g1(torch::cat({mean, var}, 1)))));
    return x * (z * w).unsqueeze(2);
  }
  nn::Linear s1{nullptr}, s2{nullptr}, g1{nullptr}, g2{nullptr};
};
TORCH_MODULE(Gase);

// Flat row indices b * n + idx for a (B, ...) index tensor into a (B * n, C) table.
Tensor FlatIndex(const Tensor& idx, std::int64_t n) {
  const std::int64_t b = idx.size(0);
  std::vector<std::int64_t> shape(static_cast<std::size_t>(idx.dim()), 1);
  shape[0] = b;
  return idx + (torch::arange(b, torch::kLong) * n).view(shape);
}

struct SetAbstractionImpl : nn::Module {
  SetAbstractionImpl(int in_channels, std::vector<int> mlp, int centres_, double radius_, int k_,
                     bool attention, int reduction)
      : centres(centres_), k(k_), radius(static_cast<float>(radius_)) {
    int c = in_channels + 3;
    for (std::size_t i = 0; i < mlp.size(); ++i) {
      layers->push_back(nn::Conv2d(nn::Conv2dOptions(c, mlp[i], 1).bias(false)));
      layers->push_back(nn::BatchNorm2d(mlp[i]));
      layers->push_back(nn::ReLU());
      c = mlp[i];
    }
    register_module("mlp", layers);
    out_channels = c;
    if (attention) att = register_module("att", SpatialAttention(c, reduction));
  }
  // xyz (B, N, 3) float, feats (B, C, N) -> (new_xyz (B, S, 3), new_feats (B, C', S)).
  std::pair<Tensor, Tensor> forward(const Tensor& xyz, const Tensor& feats) {
    const std::int64_t b = xyz.size(0), n = xyz.size(1);
    const int s = std::min<int>(centres, static_cast<int>(n));
    const Tensor xyz_c = xyz.contiguous();
    // Sampling and grouping are CPU code: on a GPU they read a host copy (on the CPU, .to() is
    // the same tensor) and their index tensors go back to the device.
    const Tensor xyz_host = xyz_c.to(torch::kCPU);
    const float* px = xyz_host.data_ptr<float>();
    Tensor fps = torch::empty({b, s}, torch::kLong);
    Tensor ball = torch::empty({b, s, k}, torch::kLong);
    std::int64_t* pf = fps.data_ptr<std::int64_t>();
    std::int64_t* pb = ball.data_ptr<std::int64_t>();
    core::ParallelFor(0, b, [&](std::int64_t bi) {
      const float* p = px + bi * n * 3;
      const std::vector<int> f = FarthestPointSample(p, static_cast<int>(n), s, 0);
      std::vector<float> centres_xyz(static_cast<std::size_t>(s) * 3);
      for (int j = 0; j < s; ++j) {
        std::memcpy(&centres_xyz[static_cast<std::size_t>(j) * 3], p + 3 * f[static_cast<std::size_t>(j)], 3 * sizeof(float));
        pf[bi * s + j] = f[static_cast<std::size_t>(j)];
      }
      std::vector<int> idx(static_cast<std::size_t>(s) * static_cast<std::size_t>(k));
      BallQuery(p, static_cast<int>(n), centres_xyz.data(), s, radius, k, idx.data());
      for (std::size_t j = 0; j < idx.size(); ++j) pb[bi * s * k + static_cast<std::int64_t>(j)] = idx[j];
    });
    const Tensor table = xyz_c.view({b * n, 3});
    const Tensor new_xyz = table.index_select(0, FlatIndex(fps, n).view(-1).to(xyz.device())).view({b, s, 3});
    const Tensor flat = FlatIndex(ball, n).view(-1).to(xyz.device());
    const Tensor gx = (table.index_select(0, flat).view({b, s, k, 3}) - new_xyz.unsqueeze(2)) / radius;
    const std::int64_t c = feats.size(1);
    const Tensor gf = feats.transpose(1, 2).reshape({b * n, c}).index_select(0, flat).view({b, s, k, c});
    Tensor g = torch::cat({gx, gf}, 3).permute({0, 3, 1, 2});
    g = layers->forward(g);
    if (att) g = att->forward(g);
    return {new_xyz, std::get<0>(g.max(3))};
  }
  int centres, k;
  float radius;
  int out_channels = 0;
  nn::Sequential layers;
  SpatialAttention att{nullptr};
};
TORCH_MODULE(SetAbstraction);

struct FeaturePropagationImpl : nn::Module {
  FeaturePropagationImpl(int coarse_channels, int skip_channels, std::vector<int> mlp, bool gase, int reduction) {
    int c = coarse_channels + skip_channels;
    for (int m : mlp) {
      layers->push_back(nn::Conv1d(nn::Conv1dOptions(c, m, 1).bias(false)));
      layers->push_back(nn::BatchNorm1d(m));
      layers->push_back(nn::ReLU());
      c = m;
    }
    register_module("mlp", layers);
    out_channels = c;
    if (gase) se = register_module("gase", Gase(coarse_channels, reduction));
  }
  // Interpolates coarse (xyz2 (B, S, 3), f2 (B, C2, S)) to xyz1 (B, N, 3), concatenates f1.
  Tensor forward(const Tensor& xyz1, const Tensor& xyz2, const Tensor& f1, Tensor f2) {
    if (se) f2 = se->forward(f2, xyz2);
    const std::int64_t b = xyz1.size(0), n = xyz1.size(1), s = xyz2.size(1), c2 = f2.size(1);
    const Tensor x1 = xyz1.contiguous().to(torch::kCPU), x2 = xyz2.contiguous().to(torch::kCPU);
    Tensor idx = torch::empty({b, n, 3}, torch::kLong);
    Tensor w = torch::empty({b, n, 3}, torch::kFloat32);
    std::int64_t* pi = idx.data_ptr<std::int64_t>();
    float* pw = w.data_ptr<float>();
    core::ParallelFor(0, b, [&](std::int64_t bi) {
      std::vector<int> id(static_cast<std::size_t>(n) * 3);
      ThreeNearest(x1.data_ptr<float>() + bi * n * 3, static_cast<int>(n), x2.data_ptr<float>() + bi * s * 3,
                   static_cast<int>(s), id.data(), pw + bi * n * 3);
      for (std::size_t j = 0; j < id.size(); ++j) pi[bi * n * 3 + static_cast<std::int64_t>(j)] = id[j];
    });
    const Tensor table = f2.transpose(1, 2).reshape({b * s, c2});
    const Tensor flat = FlatIndex(idx, s).view(-1).to(f2.device());
    Tensor interp = (table.index_select(0, flat).view({b, n, 3, c2}) * w.to(f2.device()).unsqueeze(3)).sum(2);
    interp = interp.transpose(1, 2);
    return layers->forward(torch::cat({interp, f1}, 1));
  }
  int out_channels = 0;
  nn::Sequential layers;
  Gase se{nullptr};
};
TORCH_MODULE(FeaturePropagation);

struct PointNet2Impl : nn::Module {
  explicit PointNet2Impl(const NetworkOptions& o) {
    const double w = o.width;
    const std::vector<std::vector<int>> sa = {{32, 32, 64}, {64, 64, 128}, {128, 128, 256}, {256, 256, 512}};
    const std::vector<int> centres = o.Centres();
    std::vector<int> out_ch = {o.InputChannels()};
    for (int l = 0; l < 4; ++l) {
      std::vector<int> mlp;
      for (int c : sa[static_cast<std::size_t>(l)]) mlp.push_back(Ch(c, w));
      auto m = SetAbstraction(out_ch.back(), mlp, centres[static_cast<std::size_t>(l)], o.radii[static_cast<std::size_t>(l)],
                              o.neighbours[static_cast<std::size_t>(l)], o.spatial_attention, o.reduction);
      out_ch.push_back(m->out_channels);
      sas.push_back(register_module("sa" + std::to_string(l + 1), m));
    }
    const std::vector<std::vector<int>> fp = {{256, 256}, {256, 256}, {256, 128}, {128, 128, 128}};
    int coarse = out_ch[4];
    for (int l = 0; l < 4; ++l) {
      std::vector<int> mlp;
      for (int c : fp[static_cast<std::size_t>(l)]) mlp.push_back(Ch(c, w));
      auto m = FeaturePropagation(coarse, out_ch[static_cast<std::size_t>(3 - l)], mlp, o.gase, o.reduction);
      coarse = m->out_channels;
      fps.push_back(register_module("fp" + std::to_string(4 - l), m));
    }
    const int h = Ch(128, w);
    head = register_module(
        "head", nn::Sequential(nn::Conv1d(nn::Conv1dOptions(coarse, h, 1).bias(false)), nn::BatchNorm1d(h), nn::ReLU(),
                               nn::Dropout(0.5), nn::Conv1d(nn::Conv1dOptions(h, o.classes, 1))));
  }
  // inputs (B, N, 3 + extra): x y z, then the extra channels -> logits (B, classes, N).
  Tensor forward(const Tensor& inputs) {
    const Tensor xyz = inputs.narrow(2, 0, 3).contiguous();
    std::vector<Tensor> x = {xyz}, f = {inputs.transpose(1, 2)};
    for (auto& sa : sas) {
      auto [nx, nf] = sa->forward(x.back(), f.back());
      x.push_back(nx);
      f.push_back(nf);
    }
    Tensor cur = f[4];
    for (int l = 0; l < 4; ++l) {
      cur = fps[static_cast<std::size_t>(l)]->forward(x[static_cast<std::size_t>(3 - l)], x[static_cast<std::size_t>(4 - l)],
                                                      f[static_cast<std::size_t>(3 - l)], cur);
    }
    return head->forward(cur);
  }
  std::vector<SetAbstraction> sas;
  std::vector<FeaturePropagation> fps;
  nn::Sequential head{nullptr};
};
TORCH_MODULE(PointNet2);

// logits (M, C), labels (M) long.
Tensor Loss(const Tensor& logits, const Tensor& labels, const LossOptions& o) {
  const Tensor logp = torch::log_softmax(logits, 1);
  const bool focal = o.type == "focal" || o.type == "focal+dice";
  const bool dice = o.type == "dice" || o.type == "focal+dice";
  if (o.type == "ce") return torch::nll_loss(logp, labels);
  Tensor total = torch::zeros({}, logits.options());
  if (focal) {
    const Tensor logpt = logp.gather(1, labels.unsqueeze(1)).squeeze(1);
    const Tensor pt = logpt.exp();
    total = total + o.focal_weight * (-o.focal_alpha * (1 - pt).pow(o.focal_gamma) * logpt).mean();
  }
  if (dice) {
    const Tensor p = logp.exp();
    const Tensor y = torch::one_hot(labels, logits.size(1)).to(p.scalar_type());
    const Tensor inter = (p * y).sum(0);
    const Tensor denom = p.sum(0) + y.sum(0);
    total = total + o.dice_weight * (1 - ((2 * inter + o.dice_eps) / (denom + o.dice_eps)).mean());
  }
  return total;
}

void SetLr(torch::optim::Adam& opt, double lr) {
  for (auto& g : opt.param_groups()) static_cast<torch::optim::AdamOptions&>(g.options()).lr(lr);
}

constexpr char kMagic[8] = {'T', 'K', 'S', 'E', 'G', 'W', '1', '\n'};

}  // namespace

struct Network::Impl {
  explicit Impl(const NetworkOptions& o) : net(o) {}
  PointNet2 net;
  torch::Device device{torch::kCPU};
  std::unique_ptr<torch::optim::Adam> opt;

  std::vector<std::pair<std::string, Tensor>> Tensors() const {
    std::vector<std::pair<std::string, Tensor>> out;
    for (const auto& p : net->named_parameters()) out.emplace_back(p.key(), p.value());
    for (const auto& p : net->named_buffers()) {
      if (p.key().size() >= 19 && p.key().compare(p.key().size() - 19, 19, "num_batches_tracked") == 0) continue;
      out.emplace_back(p.key(), p.value());
    }
    return out;
  }
  void EnsureOptimizer(const TrainOptions& o) {
    if (!opt) {
      opt = std::make_unique<torch::optim::Adam>(net->parameters(),
                                                 torch::optim::AdamOptions(o.lr).weight_decay(o.weight_decay));
    }
  }
};

Network::Network(const NetworkOptions& options, std::uint64_t seed) : options_(options) {
  std::string why;
  if (!options.Check(&why)) throw UsageError(why);
  at::set_num_threads(core::ThreadCount());
  torch::manual_seed(seed);
  impl_ = std::make_unique<Impl>(options);
}

Network::~Network() = default;

std::string Network::UseDevice(const std::string& name) {
  const bool cuda = torch::cuda::is_available();
  if (name == "cuda" && !cuda) {
    throw Error("--device cuda: this libtorch has no CUDA, or no GPU is visible (Debian's libtorch is built for the CPU)");
  }
  if (name != "cpu" && name != "cuda" && name != "auto") throw UsageError("--device must be cpu, cuda or auto");
  if (impl_->opt) throw std::logic_error("UseDevice: call before training");
  impl_->device = (name == "cuda" || (name == "auto" && cuda)) ? torch::Device(torch::kCUDA) : torch::Device(torch::kCPU);
  impl_->net->to(impl_->device);
  return impl_->device.is_cuda() ? "cuda" : "cpu";
}

std::int64_t Network::ParameterCount() const {
  std::int64_t n = 0;
  for (const auto& p : impl_->net->parameters()) n += p.numel();
  return n;
}

void Network::Train(const std::vector<TrainBlock>& blocks, const TrainOptions& o, int first_epoch,
                    const std::function<void(const EpochLog&)>& on_epoch) {
  std::string why;
  if (!o.Check(&why)) throw UsageError(why);
  if (blocks.empty()) throw Error("no training blocks");
  for (const auto& b : blocks) {
    if (b.labels.size() != b.xyz.size() ||
        b.extra.size() != b.xyz.size() * static_cast<std::size_t>(options_.extra_inputs)) {
      throw std::invalid_argument("Train: a block's labels or extra channels do not match its points");
    }
  }
  impl_->EnsureOptimizer(o);
  auto& net = impl_->net;
  const int np = options_.points;
  const int steps = o.steps_per_epoch > 0 ? o.steps_per_epoch
                                          : std::max(1, static_cast<int>(blocks.size()) / o.batch);
  for (int epoch = first_epoch; epoch <= o.epochs; ++epoch) {
    const auto t0 = std::chrono::steady_clock::now();
    const double lr = std::max(o.lr_floor, o.lr * std::pow(o.lr_decay, (epoch - 1) / o.lr_step_epochs));
    SetLr(*impl_->opt, lr);
    net->train();
    // Per-epoch streams: a resumed run draws the same batches as an uninterrupted one.
    core::Rng rng = core::Rng::ForStream(o.seed, static_cast<std::uint64_t>(epoch));
    torch::manual_seed(o.seed * 1000003ULL + static_cast<std::uint64_t>(epoch));
    double loss_sum = 0, correct = 0, total = 0;
    const int ch = options_.InputChannels(), extra = options_.extra_inputs;
    std::vector<float> xyz(static_cast<std::size_t>(o.batch) * np * static_cast<std::size_t>(ch));
    std::vector<std::int64_t> lab(static_cast<std::size_t>(o.batch) * np);
    std::vector<int> perm;
    for (int step = 0; step < steps; ++step) {
      for (int bi = 0; bi < o.batch; ++bi) {
        const TrainBlock& bl = blocks[rng.Index(blocks.size())];
        const int m = static_cast<int>(bl.xyz.size());
        perm.resize(static_cast<std::size_t>(m));
        for (int i = 0; i < m; ++i) perm[static_cast<std::size_t>(i)] = i;
        const bool flip = o.flip && rng.Uniform() < 0.5;
        for (int j = 0; j < np; ++j) {
          int pick;
          if (j < m) {  // partial Fisher-Yates: without replacement while points last
            const int r = j + static_cast<int>(rng.Index(static_cast<std::uint64_t>(m - j)));
            std::swap(perm[static_cast<std::size_t>(j)], perm[static_cast<std::size_t>(r)]);
            pick = perm[static_cast<std::size_t>(j)];
          } else {
            pick = static_cast<int>(rng.Index(static_cast<std::uint64_t>(m)));
          }
          const Eigen::Vector3f& p = bl.xyz[static_cast<std::size_t>(pick)];
          float* q = &xyz[(static_cast<std::size_t>(bi) * np + static_cast<std::size_t>(j)) * static_cast<std::size_t>(ch)];
          q[0] = p.x() + static_cast<float>(o.jitter_m * rng.Normal());
          q[1] = (flip ? -p.y() : p.y()) + static_cast<float>(o.jitter_m * rng.Normal());
          q[2] = p.z() + static_cast<float>(o.jitter_m * rng.Normal());
          // The extra channels are scalars of the point (mirroring leaves them as they are).
          for (int e = 0; e < extra; ++e) {
            q[3 + e] = bl.extra[static_cast<std::size_t>(pick) * static_cast<std::size_t>(extra) + static_cast<std::size_t>(e)];
          }
          lab[static_cast<std::size_t>(bi) * np + static_cast<std::size_t>(j)] = bl.labels[static_cast<std::size_t>(pick)];
        }
      }
      const Tensor x = torch::from_blob(xyz.data(), {o.batch, np, ch}, torch::kFloat32).clone().to(impl_->device);
      const Tensor y = torch::from_blob(lab.data(), {o.batch * np}, torch::kLong).clone().to(impl_->device);
      impl_->opt->zero_grad();
      const Tensor logits = net->forward(x).permute({0, 2, 1}).reshape({o.batch * np, options_.classes});
      const Tensor loss = Loss(logits, y, o.loss);
      loss.backward();
      impl_->opt->step();
      loss_sum += loss.item<double>();
      correct += (logits.argmax(1) == y).sum().item<double>();
      total += static_cast<double>(o.batch * np);
    }
    EpochLog log;
    log.epoch = epoch;
    log.loss = loss_sum / steps;
    log.lr = lr;
    log.accuracy = correct / total;
    log.seconds = core::Seconds(t0);
    if (!std::isfinite(log.loss)) throw Error("training diverged (loss is not finite at epoch " + std::to_string(epoch) + ")");
    on_epoch(log);
  }
}

void Network::Predict(const std::vector<float>& inputs, int batch, std::vector<float>* probs) {
  const int np = options_.points, ch = options_.InputChannels();
  if (inputs.size() != static_cast<std::size_t>(batch) * np * static_cast<std::size_t>(ch)) {
    throw std::invalid_argument("Predict: bad input size");
  }
  torch::NoGradGuard guard;
  impl_->net->eval();
  const Tensor x = torch::from_blob(const_cast<float*>(inputs.data()), {batch, np, ch}, torch::kFloat32).to(impl_->device);
  const Tensor p = torch::softmax(impl_->net->forward(x), 1).permute({0, 2, 1}).contiguous().to(torch::kCPU);
  probs->assign(p.data_ptr<float>(), p.data_ptr<float>() + p.numel());
}

void Network::SaveWeights(const std::filesystem::path& path) const {
  std::ofstream out(path, std::ios::binary);
  if (!out) throw Error(path.string() + ": cannot write");
  out.write(kMagic, 8);
  const auto tensors = impl_->Tensors();
  const std::uint32_t count = static_cast<std::uint32_t>(tensors.size());
  out.write(reinterpret_cast<const char*>(&count), 4);
  for (const auto& [name, t] : tensors) {
    const std::uint32_t len = static_cast<std::uint32_t>(name.size()), dims = static_cast<std::uint32_t>(t.dim());
    out.write(reinterpret_cast<const char*>(&len), 4);
    out.write(name.data(), len);
    out.write(reinterpret_cast<const char*>(&dims), 4);
    for (std::int64_t d : t.sizes()) out.write(reinterpret_cast<const char*>(&d), 8);
    const Tensor c = t.detach().to(torch::kCPU, torch::kFloat32).contiguous();
    out.write(reinterpret_cast<const char*>(c.data_ptr<float>()), static_cast<std::streamsize>(c.numel() * 4));
  }
  if (!out) throw Error(path.string() + ": write failed");
}

void Network::LoadWeights(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path.string() + ": cannot read the weights");
  char magic[8] = {};
  in.read(magic, 8);
  if (!in || std::memcmp(magic, kMagic, 8) != 0) throw Error(path.string() + ": not a tunnelkit segment weights file");
  std::uint32_t count = 0;
  in.read(reinterpret_cast<char*>(&count), 4);
  auto tensors = impl_->Tensors();
  if (!in || count != tensors.size()) {
    throw Error(path.string() + ": the weights hold " + std::to_string(count) + " tensors, the architecture in the model JSON has " +
                std::to_string(tensors.size()) + " (a model of another architecture?)");
  }
  torch::NoGradGuard guard;
  for (auto& [name, t] : tensors) {
    std::uint32_t len = 0, dims = 0;
    in.read(reinterpret_cast<char*>(&len), 4);
    if (!in || len > 4096) throw Error(path.string() + ": truncated or corrupt weights file");
    std::string got(len, '\0');
    in.read(got.data(), len);
    in.read(reinterpret_cast<char*>(&dims), 4);
    if (!in || dims > 8) throw Error(path.string() + ": truncated or corrupt weights file");
    std::vector<std::int64_t> shape(dims);
    for (auto& d : shape) in.read(reinterpret_cast<char*>(&d), 8);
    if (got != name || shape != t.sizes().vec()) {
      throw Error(path.string() + ": tensor '" + got + "' does not match the architecture's '" + name +
                  "' (a model of another architecture?)");
    }
    Tensor buf = torch::empty(shape, torch::kFloat32);
    in.read(reinterpret_cast<char*>(buf.data_ptr<float>()), static_cast<std::streamsize>(buf.numel() * 4));
    if (!in) throw Error(path.string() + ": truncated weights file");
    t.copy_(buf);
  }
}

void Network::SaveOptimizer(const std::filesystem::path& path) const {
  if (!impl_->opt) throw Error("no optimiser state to save");
  torch::save(*impl_->opt, path.string());
}

void Network::LoadOptimizer(const std::filesystem::path& path, const TrainOptions& options) {
  impl_->EnsureOptimizer(options);
  try {
    torch::load(*impl_->opt, path.string());
  } catch (const c10::Error&) {
    throw Error(path.string() + ": cannot read the optimiser state");
  }
}

double GradientCheckMaxError(const std::string& what, std::uint64_t seed) {
  torch::manual_seed(seed);
  const auto dbl = torch::TensorOptions().dtype(torch::kFloat64);
  std::vector<Tensor> inputs;
  std::function<Tensor()> f;
  std::shared_ptr<nn::Module> keep;
  if (what == "spatial_attention") {
    SpatialAttention m(6, 2);
    m->to(torch::kFloat64);
    keep = m.ptr();
    const Tensor x = torch::randn({2, 6, 3, 4}, dbl), wts = torch::randn({2, 6, 3, 4}, dbl);
    inputs.push_back(x);
    for (auto& p : m->parameters()) inputs.push_back(p);
    f = [m, x, wts]() mutable { return (m->forward(x) * wts).sum(); };
  } else if (what == "gase") {
    Gase m(8, 2);
    m->to(torch::kFloat64);
    keep = m.ptr();
    const Tensor x = torch::randn({2, 8, 5}, dbl), xyz = torch::randn({2, 5, 3}, dbl), wts = torch::randn({2, 8, 5}, dbl);
    inputs.push_back(x);
    inputs.push_back(xyz);
    for (auto& p : m->parameters()) inputs.push_back(p);
    f = [m, x, xyz, wts]() mutable { return (m->forward(x, xyz) * wts).sum(); };
  } else if (what == "ce" || what == "focal" || what == "dice" || what == "focal+dice") {
    LossOptions lo;
    lo.type = what;
    const Tensor x = torch::randn({7, 3}, dbl);
    const Tensor y = torch::tensor(std::vector<std::int64_t>{0, 1, 2, 0, 0, 1, 2});
    inputs.push_back(x);
    f = [x, y, lo]() { return Loss(x, y, lo); };
  } else {
    throw UsageError("gradient check: unknown block '" + what + "'");
  }
  for (auto& t : inputs) {
    t.requires_grad_(true);
    if (t.grad().defined()) t.grad().zero_();
  }
  f().backward();
  double worst = 0;
  torch::NoGradGuard guard;
  const double h = 1e-6;
  for (auto& t : inputs) {
    const Tensor ga = t.grad().clone().contiguous();
    Tensor flat = t.view(-1);
    for (std::int64_t i = 0; i < flat.numel(); ++i) {
      const double v = flat[i].item<double>();
      flat[i] = v + h;
      const double fp = f().item<double>();
      flat[i] = v - h;
      const double fm = f().item<double>();
      flat[i] = v;
      const double gn = (fp - fm) / (2 * h);
      const double g = ga.view(-1)[i].item<double>();
      worst = std::max(worst, std::abs(g - gn) / std::max(1e-6, std::abs(g) + std::abs(gn)));
    }
  }
  return worst;
}

}  // namespace tk::segmentation
