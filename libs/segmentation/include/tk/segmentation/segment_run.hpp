// `segment train | predict | eval` (docs/segment.md): the logic of the tool, callable without a
// process. Clouds are read by extension (PLY, LAS, PCD, XYZ) through tk_io.
//
// Model folder: model.json (format, architecture, class table, label field, blocks, training
// summary) + weights.bin (named float32 tensors); training also keeps checkpoint/ there for
// --resume.
#pragma once

#include <filesystem>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "tk/core/progress.hpp"
#include "tk/segmentation/blocks.hpp"
#include "tk/segmentation/classes.hpp"
#include "tk/segmentation/geometric.hpp"
#include "tk/segmentation/network.hpp"

namespace tk::segmentation {

// Refuses clouds whose size says they are not in metres: the cross-section (smallest extent of
// the bounding box) wider than 200 units, or a median nearest-neighbour spacing above 2 units
// (a tunnel scan in millimetres has both). Throws tk::Error naming `source`.
void CheckMetres(const std::vector<Eigen::Vector3d>& positions, const std::string& source);

struct SegmentTrainOptions {
  std::vector<std::string> inputs;   // clouds with the truth field
  std::string label_field = "class";
  std::vector<std::string> class_names;  // empty: the built-in table of label_field
  std::vector<int> wall_classes;         // with class_names: the wall ids (default {0})
  NetworkOptions network;
  TrainOptions train;
  BlockOptions blocks;
  // The wall-fit residual as a fourth input channel (WallResidualChannel): the network then
  // sees, per point, how far inside the robust wall fit of the geometric baseline it lies.
  bool wall_residual = false;
  GeometricOptions residual_fit;  // the fit behind that channel (kept in model.json)
  std::filesystem::path output_dir;
  bool resume = false;
  std::string device = "auto";  // cpu | cuda | auto (Network::UseDevice)

  bool Check(std::string* why) const;
};

// Trains and writes output_dir/{model.json, weights.bin}; checkpoint/ after every epoch.
void RunSegmentTrain(const SegmentTrainOptions& options, core::Progress& progress, nlohmann::json* results);

struct SegmentPredictOptions {
  std::string input;
  std::string output;               // cloud with class, label, confidence
  std::string method = "network";   // network | geometric
  std::filesystem::path model_dir;  // network: the model folder
  GeometricOptions geometric;
  int batch = 8;   // block samples per forward pass
  int votes = 1;   // passes over each block (different shuffles)
  std::uint64_t seed = 1;
  std::string device = "auto";  // network: cpu | cuda | auto (Network::UseDevice)

  bool Check(std::string* why) const;
};

void RunSegmentPredict(const SegmentPredictOptions& options, core::Progress& progress, nlohmann::json* results);

struct SegmentEvalOptions {
  std::vector<std::string> predictions;  // one cloud per run
  std::vector<std::string> truths;       // one, or one per prediction (same point order)
  std::string field = "label";           // compared field (label: wall/object, class: 9 classes)
  std::string truth_field;               // empty: the same as field
  std::vector<std::string> class_names;  // empty: the built-in table of field

  bool Check(std::string* why) const;
};

void RunSegmentEval(const SegmentEvalOptions& options, nlohmann::json* results);

}  // namespace tk::segmentation
