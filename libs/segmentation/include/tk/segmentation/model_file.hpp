// The model folder's description, model.json: format name and version, the network's
// architecture, the class table, the label field, the block options, the weights file's name and
// the training record (of which only the training clouds' median cross-section radius is read
// back). `segment train` writes it, `segment predict` reads it.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "tk/segmentation/blocks.hpp"
#include "tk/segmentation/classes.hpp"
#include "tk/segmentation/geometric.hpp"
#include "tk/segmentation/network.hpp"

namespace tk::segmentation {

inline constexpr const char* kSegmentModelFormat = "tunnelkit-segment-model";
inline constexpr int kSegmentModelFormatVersion = 1;

struct SegmentModel {
  NetworkOptions network;
  ClassTable classes;
  BlockOptions blocks;
  std::string label_field;
  double radius_m = 0;            // median cross-section radius of the training clouds
  // Set when the network's extra input is the wall-fit residual: the fit's options.
  std::optional<GeometricOptions> wall_residual;
  std::filesystem::path weights;  // the weights file, inside the model folder
};

// Reads dir/model.json and checks every part (the options' own checks, the class table against
// the architecture, a weights file name inside the folder). tk::Error names the file.
SegmentModel ReadSegmentModel(const std::filesystem::path& dir);

// The parts model.json and the training checkpoint are written from.
nlohmann::json NetworkJson(const NetworkOptions& o);
nlohmann::json ClassesJson(const ClassTable& t);
nlohmann::json BlocksJson(const BlockOptions& b);
// The "inputs" entry: the per-point channels and, with the residual, its fit.
nlohmann::json InputsJson(const std::optional<GeometricOptions>& wall_residual);

}  // namespace tk::segmentation
