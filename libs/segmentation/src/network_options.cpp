#include <cmath>

#include "tk/segmentation/network.hpp"

namespace tk::segmentation {

std::vector<int> NetworkOptions::Centres() const {
  if (!centres.empty()) return centres;
  std::vector<int> c;
  for (int d : {4, 16, 64, 256}) c.push_back(std::max(1, points / d));
  return c;
}

bool NetworkOptions::Check(std::string* why) const {
  if (points < 16) return *why = "--points must be >= 16", false;
  if (radii.size() != 4) return *why = "--radii needs 4 values (one per SA layer)", false;
  for (double r : radii) {
    if (!(r > 0) || !std::isfinite(r)) return *why = "--radii must be > 0", false;
  }
  if (neighbours.size() != 4) return *why = "--neighbours needs 4 values", false;
  for (int k : neighbours) {
    if (k < 1 || k > 1024) return *why = "--neighbours must be in [1, 1024]", false;
  }
  const auto c = Centres();
  if (c.size() != 4) return *why = "--centres needs 4 values", false;
  int prev = points;
  for (int v : c) {
    if (v < 1 || v > prev) return *why = "--centres must decrease from --points, each >= 1", false;
    prev = v;
  }
  if (!(width > 0.01 && width <= 8)) return *why = "--width must be in (0.01, 8]", false;
  if (reduction < 1) return *why = "--reduction must be >= 1", false;
  if (classes < 2 || classes > 255) return *why = "a model needs 2..255 classes", false;
  if (extra_inputs < 0 || extra_inputs > 16) return *why = "extra input channels must be in [0, 16]", false;
  return true;
}

bool LossOptions::Check(std::string* why) const {
  if (type != "ce" && type != "focal" && type != "dice" && type != "focal+dice") {
    return *why = "--loss must be ce, focal, dice or focal+dice", false;
  }
  if (!(focal_alpha > 0) || !(focal_gamma >= 0) || !(focal_weight >= 0) || !(dice_weight >= 0) || !(dice_eps > 0)) {
    return *why = "loss weights: alpha > 0, gamma >= 0, weights >= 0, eps > 0", false;
  }
  return true;
}

bool TrainOptions::Check(std::string* why) const {
  if (!loss.Check(why)) return false;
  if (!(lr > 0) || !(weight_decay >= 0) || !(lr_decay > 0 && lr_decay <= 1) || lr_step_epochs < 1 || !(lr_floor >= 0)) {
    return *why = "learning rate: lr > 0, decay in (0, 1], step >= 1, floor >= 0, weight decay >= 0", false;
  }
  if (batch < 1 || epochs < 1 || steps_per_epoch < 0) return *why = "--batch, --epochs >= 1, --steps-per-epoch >= 0", false;
  if (!(jitter_m >= 0)) return *why = "--jitter must be >= 0", false;
  return true;
}

}  // namespace tk::segmentation
