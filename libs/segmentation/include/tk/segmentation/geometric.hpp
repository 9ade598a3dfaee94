// The non-learning baseline of `segment predict --method geometric`: a robust wall fit per
// section and a residual threshold. In each chainage slab of `slab_m` the points' polar radius
// rho(theta) about the centreline is binned by angle; the `quantile` of rho per bin is the
// outermost surface seen there; a periodic Fourier series r(theta) of `harmonics` orders is
// fitted to those bin values by iteratively reweighted least squares that drops bins lying more
// than `threshold_m` inside the curve (objects hide the wall there); a point is wall when
// r(theta) - rho <= threshold_m, object otherwise. Confidence: min(1, |residual - t| / t) mapped
// to [0.5, 1].
#pragma once

#include <vector>

#include "tk/segmentation/blocks.hpp"

namespace tk::segmentation {

struct GeometricOptions {
  double slab_m = 0.5;        // chainage slab of one fit
  int angle_bins = 120;       // 3 degree bins
  double quantile = 0.9;      // of rho in a bin: the wall is the outermost surface
  int harmonics = 10;         // Fourier orders of r(theta)
  double threshold_m = 0.10;  // residual inside the wall beyond which a point is an object
  int iterations = 6;

  bool Check(std::string* why) const;
};

struct BinaryPrediction {
  std::vector<int> label;         // 0 wall, 1 object
  std::vector<float> confidence;  // [0.5, 1]
  std::vector<float> residual_m;  // r(theta) - rho [m]: > 0 inside the fitted wall
};

BinaryPrediction PredictGeometric(const TunnelCoordinates& coords, const GeometricOptions& options);

// The network input channel made of a point's residual (segment train --wall-residual): in
// decimetres, clamped to [-5, 15] (0.5 m outside to 1.5 m inside the fit), so that the wall's few
// centimetres and an object's tens lie in the range of the block coordinates.
float WallResidualChannel(float residual_m);

}  // namespace tk::segmentation
