#include "tk/sfm/marginal_covariance.hpp"

#include <Eigen/Cholesky>

namespace tk::sfm {

bool ReducedCameraCovariance(const CompressedRows& J, const std::vector<double>& residuals,
                             int num_points, CameraCovariance* out) {
  *out = CameraCovariance();
  const int first_camera_col = 3 * num_points;
  const int nc = J.num_cols - first_camera_col;
  out->redundancy = J.num_rows - J.num_cols;
  if (nc <= 0 || out->redundancy <= 0) return false;
  double sum_sq = 0.0;
  for (double r : residuals) sum_sq += r * r;
  out->sigma0_squared = sum_sq / out->redundancy;

  // The rows of each point (a residual depends on one point).
  std::vector<std::vector<int>> rows_of_point(static_cast<std::size_t>(num_points));
  for (int r = 0; r < J.num_rows; ++r) {
    for (int k = J.row_starts[r]; k < J.row_starts[r + 1]; ++k) {
      if (J.cols[k] < first_camera_col) {
        rows_of_point[static_cast<std::size_t>(J.cols[k] / 3)].push_back(r);
        break;
      }
    }
  }

  // S = U - sum_i W_i V_i^-1 W_i^T over the points; U and every W_i from the same rows.
  Eigen::MatrixXd S = Eigen::MatrixXd::Zero(nc, nc);
  std::vector<int> local_of(static_cast<std::size_t>(nc), -1);
  std::vector<int> touched;
  Eigen::MatrixXd W;
  for (int p = 0; p < num_points; ++p) {
    const auto& rows = rows_of_point[static_cast<std::size_t>(p)];
    if (rows.empty()) continue;
    // The camera columns this point's rows touch, numbered locally.
    touched.clear();
    for (int r : rows) {
      for (int k = J.row_starts[r]; k < J.row_starts[r + 1]; ++k) {
        const int c = J.cols[k] - first_camera_col;
        if (c >= 0 && local_of[static_cast<std::size_t>(c)] < 0) {
          local_of[static_cast<std::size_t>(c)] = static_cast<int>(touched.size());
          touched.push_back(c);
        }
      }
    }
    const int nt = static_cast<int>(touched.size());
    W.setZero(nt, 3);
    Eigen::Matrix3d V = Eigen::Matrix3d::Zero();
    Eigen::MatrixXd U_local = Eigen::MatrixXd::Zero(nt, nt);
    Eigen::VectorXd cam_row(nt);
    for (int r : rows) {
      Eigen::Vector3d point_row = Eigen::Vector3d::Zero();
      cam_row.setZero();
      for (int k = J.row_starts[r]; k < J.row_starts[r + 1]; ++k) {
        const int c = J.cols[k] - first_camera_col;
        if (c >= 0) {
          cam_row[local_of[static_cast<std::size_t>(c)]] += J.values[k];
        } else {
          point_row[J.cols[k] - 3 * p] += J.values[k];
        }
      }
      V.noalias() += point_row * point_row.transpose();
      W.noalias() += cam_row * point_row.transpose();
      U_local.noalias() += cam_row * cam_row.transpose();
    }
    const Eigen::LDLT<Eigen::Matrix3d> V_ldlt(V);
    // A point its rows do not fix (e.g. all rays parallel) carries no information to eliminate
    // reliably: its rows still enter U, as if the point were held.
    Eigen::MatrixXd reduced = U_local;
    if (V_ldlt.info() == Eigen::Success && V_ldlt.isPositive() &&
        V_ldlt.vectorD().minCoeff() > 1e-12 * V_ldlt.vectorD().maxCoeff()) {
      reduced.noalias() -= W * V_ldlt.solve(W.transpose());
    }
    for (int a = 0; a < nt; ++a) {
      for (int b = 0; b < nt; ++b) S(touched[a], touched[b]) += reduced(a, b);
    }
    for (int c : touched) local_of[static_cast<std::size_t>(c)] = -1;
  }
  // Rows with no point (none in bundle adjustment, but the input allows them).
  for (int r = 0; r < J.num_rows; ++r) {
    bool has_point = false;
    for (int k = J.row_starts[r]; k < J.row_starts[r + 1]; ++k) has_point |= J.cols[k] < first_camera_col;
    if (has_point) continue;
    for (int k = J.row_starts[r]; k < J.row_starts[r + 1]; ++k) {
      for (int l = J.row_starts[r]; l < J.row_starts[r + 1]; ++l) {
        S(J.cols[k] - first_camera_col, J.cols[l] - first_camera_col) += J.values[k] * J.values[l];
      }
    }
  }

  // Scale the columns to unit diagonal before the factorisation: rotations, translations and a
  // focal length in pixels differ by orders of magnitude.
  Eigen::VectorXd d = S.diagonal();
  if ((d.array() <= 0).any()) return false;
  d = d.cwiseSqrt().cwiseInverse();
  const Eigen::MatrixXd S_scaled = d.asDiagonal() * S * d.asDiagonal();
  const Eigen::LLT<Eigen::MatrixXd> llt(S_scaled);
  if (llt.info() != Eigen::Success) return false;
  const Eigen::MatrixXd inv = llt.solve(Eigen::MatrixXd::Identity(nc, nc));
  // A reduced system that is positive definite only by rounding: its condition is hopeless.
  if (!inv.allFinite() || inv.diagonal().maxCoeff() > 1e14) return false;
  out->covariance = out->sigma0_squared * (d.asDiagonal() * inv * d.asDiagonal());
  return true;
}

}  // namespace tk::sfm
