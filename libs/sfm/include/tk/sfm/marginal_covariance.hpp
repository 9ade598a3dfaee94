// The covariance of a bundle adjustment's camera parameters (poses and intrinsics), with the
// points eliminated: the inverse of the reduced camera system (Schur complement) of the normal
// equations J^T J, scaled by the a-posteriori variance of unit weight sigma0^2 = |r|^2 / (m - n)
// (m residuals, n parameters). This is the first-order precision of the solution; it says how
// well the data determine a parameter, not how far a wrong model (e.g. unmodelled distortion)
// pulls it.
//
// Input: the Jacobian at the solution as compressed rows, its columns ordered as `num_points`
// blocks of 3 (the points) followed by the camera columns; the gauge must already be held (the
// columns of held parameters left out), else the reduced system is singular. Cost: one pass over
// the non-zeros plus a dense inverse of the camera block, so a few milliseconds for 12 images and
// 4000 points. Returns false (and leaves `covariance` empty) when the reduced system is not
// positive definite (a gauge freedom or a parameter the data do not determine at all).
#pragma once

#include <Eigen/Core>
#include <vector>

namespace tk::sfm {

// A sparse matrix in compressed-row form (row_starts has rows + 1 entries).
struct CompressedRows {
  int num_rows = 0, num_cols = 0;
  std::vector<int> row_starts, cols;
  std::vector<double> values;
};

struct CameraCovariance {
  Eigen::MatrixXd covariance;  // of the camera columns, in their order
  double sigma0_squared = 0.0;
  int redundancy = 0;          // m - n
};

bool ReducedCameraCovariance(const CompressedRows& jacobian, const std::vector<double>& residuals,
                             int num_points, CameraCovariance* out);

}  // namespace tk::sfm
