#include "tk/segmentation/segment_run.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>

#include "tk/core/atomic_file.hpp"
#include "tk/core/error.hpp"
#include "tk/core/log.hpp"
#include "tk/core/parallel.hpp"
#include "tk/core/random.hpp"
#include "tk/core/statistics.hpp"
#include "tk/core/timing.hpp"
#include "tk/geometry/point_index.hpp"
#include "tk/io/point_cloud_io.hpp"
#include "tk/segmentation/metrics.hpp"
#include "tk/segmentation/model_file.hpp"

namespace tk::segmentation {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

io::PointCloud ReadCloud(const std::string& path) {
  io::PointCloud cloud = io::ReadPointCloud(path);
  if (cloud.empty()) throw Error(path + ": the cloud has no points");
  cloud.Validate(path);
  return cloud;
}

// Class ids of a field, checked against the table.
std::vector<std::uint8_t> ClassIds(const io::PointCloud& cloud, const std::string& field, const ClassTable& table,
                                   const std::string& source) {
  const io::ScalarField* f = cloud.FindField(field);
  if (!f) throw Error(source + ": no '" + field + "' field (the truth labels to train or evaluate on)");
  std::vector<std::uint8_t> out(cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const double v = f->values[i];
    const long id = std::lround(v);
    if (!(std::abs(v - double(id)) < 1e-6) || id < 0 || id >= table.size()) {
      throw Error(source + ": field '" + field + "' has the value " + std::to_string(v) + " at point " + std::to_string(i) +
                  ", which is not a class of the table (" + table.Describe() + ")");
    }
    out[i] = static_cast<std::uint8_t>(id);
  }
  return out;
}

using core::Median;

double MedianRadius(const TunnelCoordinates& c) {
  std::vector<double> r;
  const std::size_t step = std::max<std::size_t>(1, c.shv.size() / 20000);
  for (std::size_t i = 0; i < c.shv.size(); i += step) r.push_back(std::hypot(double(c.shv[i].y()), double(c.shv[i].z())));
  return Median(r);
}

void WriteJsonFile(const fs::path& path, const json& j) {
  core::WriteFileAtomically(path, [&](std::ostream& out) { out << j.dump(1) << '\n'; });
}

std::string Fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

std::string Duration(double s) {
  const long t = std::lround(std::max(0.0, s));
  char b[32];
  std::snprintf(b, sizeof b, "%ld:%02ld:%02ld", t / 3600, (t / 60) % 60, t % 60);
  return b;
}

}  // namespace

void CheckMetres(const std::vector<Eigen::Vector3d>& positions, const std::string& source) {
  if (positions.empty()) throw Error(source + ": the cloud has no points");
  Eigen::Vector3d lo = positions[0], hi = lo;
  for (const auto& p : positions) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const double smallest = (hi - lo).minCoeff();
  if (smallest > 200) {
    throw Error(source + ": the smallest extent of the cloud is " + Fmt("%.0f", smallest) +
                " units: tunnels are 2-20 m across, so this looks like millimetres (or another unit); "
                "convert it to metres first");
  }
  // Median nearest-neighbour spacing on a sample.
  const std::size_t step = std::max<std::size_t>(1, positions.size() / 2000);
  geometry::PointIndex index(positions);
  std::vector<double> d;
  std::vector<int> idx;
  std::vector<double> d2;
  for (std::size_t i = 0; i < positions.size(); i += step) {
    index.Nearest(positions[i], 2, &idx, &d2);
    if (d2.size() == 2) d.push_back(std::sqrt(d2[1]));
  }
  const double spacing = Median(d);
  if (spacing > 2.0) {
    throw Error(source + ": the median point spacing is " + Fmt("%.1f", spacing) +
                " units: SLAM tunnel clouds are a few cm apart, so this looks like millimetres (or another unit); "
                "convert to metres first");
  }
}

bool SegmentTrainOptions::Check(std::string* why) const {
  if (inputs.empty()) return *why = "train: give at least one training cloud", false;
  if (output_dir.empty()) return *why = "train: give -o MODEL_DIR", false;
  if (!network.Check(why) || !train.Check(why) || !blocks.Check(why)) return false;
  return true;
}

void RunSegmentTrain(const SegmentTrainOptions& o, core::Progress& progress, nlohmann::json* results) {
  std::string why;
  if (!o.Check(&why)) throw UsageError(why);
  ClassTable table;
  if (o.class_names.empty()) {
    table = ClassTable::ForField(o.label_field);
  } else {
    table.names = o.class_names;
    table.wall.assign(o.class_names.size(), false);
    for (int w : o.wall_classes.empty() ? std::vector<int>{0} : o.wall_classes) {
      if (w < 0 || w >= table.size()) throw UsageError("--wall-classes: id out of range");
      table.wall[static_cast<std::size_t>(w)] = true;
    }
  }
  if (!table.Check(&why)) throw UsageError(why);
  NetworkOptions net_o = o.network;
  net_o.classes = table.size();
  net_o.extra_inputs = o.wall_residual ? 1 : 0;
  if (o.wall_residual && !o.residual_fit.Check(&why)) throw UsageError(why);
  const std::optional<GeometricOptions> residual_fit =
      o.wall_residual ? std::optional<GeometricOptions>(o.residual_fit) : std::nullopt;

  // Data: blocks of every input.
  std::vector<TrainBlock> blocks;
  json inputs = json::array();
  std::vector<double> radii;
  std::vector<std::uint64_t> class_counts(static_cast<std::size_t>(table.size()), 0);
  std::uint64_t total_points = 0;
  for (const auto& path : o.inputs) {
    const io::PointCloud cloud = ReadCloud(path);
    CheckMetres(cloud.positions, path);
    const std::vector<std::uint8_t> ids = ClassIds(cloud, o.label_field, table, path);
    const TunnelCoordinates tc = ComputeTunnelCoordinates(cloud.positions, path, progress);
    const std::vector<Block> bl = MakeBlocks(tc, o.blocks);
    const std::vector<float> residual = o.wall_residual ? PredictGeometric(tc, o.residual_fit).residual_m : std::vector<float>{};
    std::vector<std::uint64_t> counts(static_cast<std::size_t>(table.size()), 0);
    for (auto id : ids) ++counts[id];
    for (std::size_t c = 0; c < counts.size(); ++c) class_counts[c] += counts[c];
    for (const auto& b : bl) {
      TrainBlock tb;
      tb.xyz.reserve(b.indices.size());
      tb.labels.reserve(b.indices.size());
      for (int i : b.indices) {
        const auto& p = tc.shv[static_cast<std::size_t>(i)];
        tb.xyz.emplace_back(static_cast<float>(double(p.x()) - b.s_mid), p.y(), p.z());
        tb.labels.push_back(ids[static_cast<std::size_t>(i)]);
        if (o.wall_residual) tb.extra.push_back(WallResidualChannel(residual[static_cast<std::size_t>(i)]));
      }
      blocks.push_back(std::move(tb));
    }
    const double r = MedianRadius(tc);
    radii.push_back(r);
    total_points += cloud.size();
    inputs.push_back({{"path", fs::path(path).filename().string()}, {"points", cloud.size()}, {"blocks", bl.size()},
                      {"length_m", tc.length_m}, {"radius_estimate_m", r}, {"class_counts", counts}});
    core::LogInfo(path + ": " + std::to_string(cloud.size()) + " points, " + std::to_string(bl.size()) + " blocks, " +
                  Fmt("%.1f", tc.length_m) + " m");
  }

  const fs::path ck = o.output_dir / "checkpoint";
  fs::create_directories(ck);
  Network net(net_o, o.train.seed);
  const std::string device = net.UseDevice(o.device);
  core::LogInfo("training on the " + device);
  int first_epoch = 1;
  json history = json::array();
  if (o.resume) {
    std::ifstream in(ck / "state.json");
    if (!in) throw Error((ck / "state.json").string() + ": nothing to resume from");
    json st;
    try {
      in >> st;
    } catch (const json::exception& e) {
      throw Error((ck / "state.json").string() + ": " + e.what());
    }
    if (st.at("architecture") != NetworkJson(net_o)) {
      throw Error((ck / "state.json").string() + ": the checkpoint is of another architecture than the options given");
    }
    net.LoadWeights(ck / "weights.bin");
    net.LoadOptimizer(ck / "optimizer.pt", o.train);
    first_epoch = st.at("epoch").get<int>() + 1;
    history = st.at("history");
    core::LogInfo("resuming after epoch " + std::to_string(first_epoch - 1));
  }
  const auto t0 = std::chrono::steady_clock::now();
  const int epochs_to_run = o.train.epochs - first_epoch + 1;
  int done = 0;
  progress.Start("train", static_cast<std::uint64_t>(std::max(0, epochs_to_run)));
  net.Train(blocks, o.train, first_epoch, [&](const EpochLog& log) {
    ++done;
    const double elapsed = core::Seconds(t0);
    const double eta = elapsed / done * (epochs_to_run - done);
    core::LogInfo("epoch " + std::to_string(log.epoch) + "/" + std::to_string(o.train.epochs) + " loss " +
                  Fmt("%.4f", log.loss) + " acc " + Fmt("%.3f", log.accuracy) + " lr " + Fmt("%.2e", log.lr) + " " +
                  Fmt("%.1f", log.seconds) + " s, ETA " + Duration(eta));
    history.push_back({{"epoch", log.epoch}, {"loss", log.loss}, {"accuracy", log.accuracy}, {"lr", log.lr},
                       {"seconds", log.seconds}});
    // Checkpoint: weights, optimiser, then the state that names the epoch (written last).
    const fs::path tmp_w = ck / "weights.bin.tmp";
    net.SaveWeights(tmp_w);
    fs::rename(tmp_w, ck / "weights.bin");
    const fs::path tmp_o = ck / "optimizer.pt.tmp";
    net.SaveOptimizer(tmp_o);
    fs::rename(tmp_o, ck / "optimizer.pt");
    WriteJsonFile(ck / "state.json", {{"epoch", log.epoch}, {"architecture", NetworkJson(net_o)}, {"history", history}});
    progress.Advance();
  });
  progress.Finish();
  const double seconds = core::Seconds(t0);

  json model;
  model["format"] = kSegmentModelFormat;
  model["format_version"] = kSegmentModelFormatVersion;
  model["architecture"] = NetworkJson(net_o);
  model["classes"] = ClassesJson(table);
  model["label_field"] = o.label_field;
  model["blocks"] = BlocksJson(o.blocks);
  model["inputs"] = InputsJson(residual_fit);
  model["weights"] = "weights.bin";
  model["parameters"] = net.ParameterCount();
  const auto& t = o.train;
  model["training"] = {{"inputs", inputs},
                       {"points", total_points},
                       {"blocks", blocks.size()},
                       {"class_counts", class_counts},
                       {"radius_estimate_m", Median(radii)},
                       {"loss", t.loss.type},
                       {"focal_alpha", t.loss.focal_alpha},
                       {"focal_gamma", t.loss.focal_gamma},
                       {"focal_weight", t.loss.focal_weight},
                       {"dice_weight", t.loss.dice_weight},
                       {"optimizer", "adam"},
                       {"lr", t.lr},
                       {"weight_decay", t.weight_decay},
                       {"lr_decay", t.lr_decay},
                       {"lr_step_epochs", t.lr_step_epochs},
                       {"lr_floor", t.lr_floor},
                       {"batch", t.batch},
                       {"epochs", t.epochs},
                       {"steps_per_epoch", t.steps_per_epoch},
                       {"jitter_m", t.jitter_m},
                       {"flip", t.flip},
                       {"seed", t.seed},
                       {"final_loss", history.empty() ? 0.0 : history.back().at("loss").get<double>()},
                       {"history", history}};
  const fs::path tmp_w = o.output_dir / "weights.bin.tmp";
  net.SaveWeights(tmp_w);
  fs::rename(tmp_w, o.output_dir / "weights.bin");
  WriteJsonFile(o.output_dir / "model.json", model);
  if (results) {
    (*results)["parameters"] = net.ParameterCount();
    (*results)["device"] = device;
    (*results)["blocks"] = blocks.size();
    (*results)["points"] = total_points;
    (*results)["epochs"] = history;
    (*results)["train_seconds"] = seconds;
    (*results)["final_loss"] = model["training"]["final_loss"];
  }
}

bool SegmentPredictOptions::Check(std::string* why) const {
  if (input.empty() || output.empty()) return *why = "predict: give INPUT and -o OUTPUT", false;
  if (method != "network" && method != "geometric") return *why = "--method must be network or geometric", false;
  if (method == "network" && model_dir.empty()) return *why = "--method network needs --model DIR", false;
  if (batch < 1 || votes < 1) return *why = "--batch and --votes must be >= 1", false;
  return geometric.Check(why);
}

void RunSegmentPredict(const SegmentPredictOptions& o, core::Progress& progress, nlohmann::json* results) {
  std::string why;
  if (!o.Check(&why)) throw UsageError(why);
  std::optional<SegmentModel> model;
  std::unique_ptr<Network> net;
  if (o.method == "network") {
    model = ReadSegmentModel(o.model_dir);
    net = std::make_unique<Network>(model->network, 0);
    net->LoadWeights(model->weights);
    const std::string device = net->UseDevice(o.device);
    if (results) (*results)["device"] = device;
  }
  io::PointCloud cloud = ReadCloud(o.input);
  CheckMetres(cloud.positions, o.input);
  const auto t0 = std::chrono::steady_clock::now();
  const TunnelCoordinates tc = ComputeTunnelCoordinates(cloud.positions, o.input, progress);
  const double radius = MedianRadius(tc);
  const std::size_t n = cloud.size();
  std::vector<int> cls(n, 0), label(n, 0);
  std::vector<float> conf(n, 0.0f);
  ClassTable table = ClassTable::Binary();
  std::size_t forward_passes = 0;
  if (o.method == "geometric") {
    const BinaryPrediction p = PredictGeometric(tc, o.geometric);
    cls = p.label;
    label = p.label;
    conf = p.confidence;
  } else {
    table = model->classes;
    if (radius > 4 * model->radius_m || radius < model->radius_m / 4) {
      throw Error(o.input + ": cross-section radius " + Fmt("%.2f", radius) + " m against " + Fmt("%.2f", model->radius_m) +
                  " m in the training data of the model: another unit or scale? (convert to metres)");
    }
    if (const io::ScalarField* f = cloud.FindField(model->label_field)) {
      // The input carries labels of its own: they must be of the model's table.
      (void)f;
      (void)ClassIds(cloud, model->label_field, table, o.input);
    }
    const int np = model->network.points, nc = table.size(), ch = model->network.InputChannels();
    const std::vector<Block> blocks = MakeBlocks(tc, model->blocks);
    const std::vector<float> residual =
        model->wall_residual ? PredictGeometric(tc, *model->wall_residual).residual_m : std::vector<float>{};
    struct Chunk {
      int block;
      std::vector<int> idx;  // np entries
      int voting;            // the first `voting` entries vote (the rest pad the chunk)
    };
    std::vector<Chunk> chunks;
    for (std::size_t b = 0; b < blocks.size(); ++b) {
      const auto& all = blocks[b].indices;
      for (int v = 0; v < o.votes; ++v) {
        core::Rng rng = core::Rng::ForStream(o.seed, b * 1000 + static_cast<std::size_t>(v));
        std::vector<int> perm = all;
        for (std::size_t i = perm.size(); i > 1; --i) std::swap(perm[i - 1], perm[rng.Index(i)]);
        for (std::size_t s = 0; s < perm.size(); s += static_cast<std::size_t>(np)) {
          Chunk c;
          c.block = static_cast<int>(b);
          const std::size_t e = std::min(perm.size(), s + static_cast<std::size_t>(np));
          c.idx.assign(perm.begin() + static_cast<std::ptrdiff_t>(s), perm.begin() + static_cast<std::ptrdiff_t>(e));
          c.voting = static_cast<int>(c.idx.size());
          while (static_cast<int>(c.idx.size()) < np) c.idx.push_back(all[rng.Index(all.size())]);
          chunks.push_back(std::move(c));
        }
      }
    }
    std::vector<float> acc(n * static_cast<std::size_t>(nc), 0.0f);
    progress.Start("predict", chunks.size());
    std::vector<float> xyz, probs;
    for (std::size_t c0 = 0; c0 < chunks.size(); c0 += static_cast<std::size_t>(o.batch)) {
      const int bsz = static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(o.batch), chunks.size() - c0));
      xyz.assign(static_cast<std::size_t>(bsz) * np * static_cast<std::size_t>(ch), 0.0f);
      for (int bi = 0; bi < bsz; ++bi) {
        const Chunk& chunk = chunks[c0 + static_cast<std::size_t>(bi)];
        const double mid = blocks[static_cast<std::size_t>(chunk.block)].s_mid;
        for (int j = 0; j < np; ++j) {
          const std::size_t pt = static_cast<std::size_t>(chunk.idx[static_cast<std::size_t>(j)]);
          const auto& p = tc.shv[pt];
          float* q = &xyz[(static_cast<std::size_t>(bi) * np + static_cast<std::size_t>(j)) * static_cast<std::size_t>(ch)];
          q[0] = static_cast<float>(double(p.x()) - mid);
          q[1] = p.y();
          q[2] = p.z();
          if (!residual.empty()) q[3] = WallResidualChannel(residual[pt]);
        }
      }
      net->Predict(xyz, bsz, &probs);
      ++forward_passes;
      for (int bi = 0; bi < bsz; ++bi) {
        const Chunk& chunk = chunks[c0 + static_cast<std::size_t>(bi)];
        for (int j = 0; j < chunk.voting; ++j) {
          const std::size_t pt = static_cast<std::size_t>(chunk.idx[static_cast<std::size_t>(j)]);
          const float* pr = &probs[(static_cast<std::size_t>(bi) * np + static_cast<std::size_t>(j)) * static_cast<std::size_t>(nc)];
          for (int k = 0; k < nc; ++k) acc[pt * static_cast<std::size_t>(nc) + static_cast<std::size_t>(k)] += pr[k];
        }
      }
      progress.Advance(static_cast<std::uint64_t>(bsz));
    }
    progress.Finish();
    for (std::size_t i = 0; i < n; ++i) {
      const float* a = &acc[i * static_cast<std::size_t>(nc)];
      float sum = 0;
      int best = 0;
      for (int k = 0; k < nc; ++k) {
        sum += a[k];
        if (a[k] > a[best]) best = k;
      }
      cls[i] = best;
      label[i] = table.wall[static_cast<std::size_t>(best)] ? 0 : 1;
      conf[i] = sum > 0 ? a[best] / sum : 0.0f;
    }
  }
  const double seconds = core::Seconds(t0);
  // Output: the input cloud plus class, label, confidence.
  io::ScalarField& fc = cloud.AddField("class", io::ScalarType::kUInt8);
  for (std::size_t i = 0; i < n; ++i) fc.values[i] = cls[i];
  io::ScalarField& fl = cloud.AddField("label", io::ScalarType::kUInt8);
  fl.type = io::ScalarType::kUInt8;
  for (std::size_t i = 0; i < n; ++i) fl.values[i] = label[i];
  io::ScalarField& fconf = cloud.AddField("confidence", io::ScalarType::kFloat32);
  for (std::size_t i = 0; i < n; ++i) fconf.values[i] = conf[i];
  cloud.FindField("class")->type = io::ScalarType::kUInt8;
  io::PointCloudWriteOptions wo;
  wo.ply.comments.push_back("tunnelkit segment: method " + o.method);
  wo.ply.comments.push_back("class ids (field class): " + table.Describe());
  wo.ply.comments.push_back("field label: 0 inner wall, 1 interfering object; field confidence: share of the votes");
  std::vector<std::string> notes;
  io::WritePointCloud(o.output, cloud, wo, &notes);
  for (const auto& note : notes) core::LogWarning(o.output + ": " + note);
  std::uint64_t walls = 0;
  std::vector<std::uint64_t> counts(static_cast<std::size_t>(table.size()), 0);
  for (std::size_t i = 0; i < n; ++i) {
    walls += label[i] == 0;
    ++counts[static_cast<std::size_t>(cls[i])];
  }
  if (results) {
    (*results)["method"] = o.method;
    (*results)["points"] = n;
    (*results)["wall_points"] = walls;
    (*results)["class_counts"] = counts;
    (*results)["classes"] = ClassesJson(table);
    (*results)["seconds"] = seconds;
    (*results)["points_per_second"] = seconds > 0 ? double(n) / seconds : 0.0;
    (*results)["forward_passes"] = forward_passes;
    (*results)["length_m"] = tc.length_m;
  }
  core::LogInfo(std::to_string(n) + " points: " + std::to_string(walls) + " wall, " + std::to_string(n - walls) +
                " object, " + Fmt("%.1f", seconds) + " s");
}

bool SegmentEvalOptions::Check(std::string* why) const {
  if (predictions.empty()) return *why = "eval: give at least one predicted cloud", false;
  if (truths.size() != 1 && truths.size() != predictions.size()) {
    return *why = "eval: give --truth once, or once per prediction", false;
  }
  return true;
}

void RunSegmentEval(const SegmentEvalOptions& o, nlohmann::json* results) {
  std::string why;
  if (!o.Check(&why)) throw UsageError(why);
  const ClassTable table = o.class_names.empty() ? ClassTable::ForField(o.field) : [&] {
    ClassTable t;
    t.names = o.class_names;
    t.wall.assign(t.names.size(), false);
    t.wall[0] = true;
    return t;
  }();
  const std::string truth_field = o.truth_field.empty() ? o.field : o.truth_field;
  json runs = json::array();
  std::vector<double> oa, miou, mf1;
  std::vector<std::vector<double>> iou(static_cast<std::size_t>(table.size())), f1(iou.size()), prec(iou.size()),
      rec(iou.size());
  std::optional<io::PointCloud> shared_truth;
  for (std::size_t r = 0; r < o.predictions.size(); ++r) {
    const std::string& tp = o.truths.size() == 1 ? o.truths[0] : o.truths[r];
    if (!shared_truth || o.truths.size() > 1) shared_truth = ReadCloud(tp);
    const io::PointCloud pred = ReadCloud(o.predictions[r]);
    if (pred.size() != shared_truth->size()) {
      throw Error(o.predictions[r] + ": " + std::to_string(pred.size()) + " points, the truth " + tp + " has " +
                  std::to_string(shared_truth->size()) + " (eval compares point by point)");
    }
    const auto pt = ClassIds(pred, o.field, table, o.predictions[r]);
    const auto tt = ClassIds(*shared_truth, truth_field, table, tp);
    ConfusionMatrix m(table.size());
    for (std::size_t i = 0; i < pt.size(); ++i) m.Add(tt[i], pt[i]);
    const SegmentationScores s = Score(m);
    json run;
    run["prediction"] = o.predictions[r];
    run["truth"] = tp;
    run["oa"] = s.oa;
    run["miou"] = s.miou;
    run["mean_f1"] = s.mean_f1;
    json per = json::array();
    json cm = json::array();
    for (int c = 0; c < table.size(); ++c) {
      const auto& cs = s.per_class[static_cast<std::size_t>(c)];
      const auto num = [](double v) { return std::isnan(v) ? json(nullptr) : json(v); };
      per.push_back({{"id", c}, {"name", table.names[static_cast<std::size_t>(c)]}, {"iou", num(cs.iou)},
                     {"precision", num(cs.precision)}, {"recall", num(cs.recall)}, {"f1", num(cs.f1)},
                     {"truth_points", cs.truth_count}, {"predicted_points", cs.predicted_count}});
      json row = json::array();
      for (int d = 0; d < table.size(); ++d) row.push_back(m.at(c, d));
      cm.push_back(row);
      iou[static_cast<std::size_t>(c)].push_back(cs.iou);
      f1[static_cast<std::size_t>(c)].push_back(cs.f1);
      prec[static_cast<std::size_t>(c)].push_back(cs.precision);
      rec[static_cast<std::size_t>(c)].push_back(cs.recall);
    }
    run["per_class"] = per;
    run["confusion"] = cm;  // rows: truth, columns: prediction
    runs.push_back(run);
    oa.push_back(s.oa);
    miou.push_back(s.miou);
    mf1.push_back(s.mean_f1);
  }
  const auto ms = [](const std::vector<double>& v) {
    const MeanStd m = Summarize(v);
    return json{{"mean", m.n ? json(m.mean) : json(nullptr)}, {"std", m.n ? json(m.std) : json(nullptr)}, {"n", m.n}};
  };
  json summary;
  summary["oa"] = ms(oa);
  summary["miou"] = ms(miou);
  summary["mean_f1"] = ms(mf1);
  json per = json::array();
  for (int c = 0; c < table.size(); ++c) {
    const std::size_t k = static_cast<std::size_t>(c);
    per.push_back({{"id", c}, {"name", table.names[k]}, {"iou", ms(iou[k])}, {"f1", ms(f1[k])},
                   {"precision", ms(prec[k])}, {"recall", ms(rec[k])}});
  }
  summary["per_class"] = per;
  (*results)["field"] = o.field;
  (*results)["classes"] = ClassesJson(table);
  (*results)["runs"] = runs;
  (*results)["summary"] = summary;
}

}  // namespace tk::segmentation
