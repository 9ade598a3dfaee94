#include "tk/sfm/marginal_covariance.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <random>

namespace {

// Rounding only: the reduced system and the dense normal equations are the same algebra.
constexpr double kRelativeTolerance = 1e-8;

// A random Jacobian with bundle-adjustment structure: each row sees one point (3 columns) and
// a few camera columns.
Eigen::MatrixXd RandomBlockJacobian(int points, int camera_cols, int rows_per_point,
                                    std::mt19937* rng) {
  std::normal_distribution<double> normal;
  std::uniform_int_distribution<int> pick(0, camera_cols - 1);
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(points * rows_per_point, 3 * points + camera_cols);
  for (int p = 0; p < points; ++p) {
    for (int k = 0; k < rows_per_point; ++k) {
      const int r = p * rows_per_point + k;
      for (int c = 0; c < 3; ++c) J(r, 3 * p + c) = normal(*rng);
      for (int n = 0; n < 3; ++n) J(r, 3 * points + pick(*rng)) = normal(*rng);
    }
  }
  return J;
}

tk::sfm::CompressedRows ToRows(const Eigen::MatrixXd& J) {
  tk::sfm::CompressedRows out;
  out.num_rows = static_cast<int>(J.rows());
  out.num_cols = static_cast<int>(J.cols());
  out.row_starts.push_back(0);
  for (int r = 0; r < J.rows(); ++r) {
    for (int c = 0; c < J.cols(); ++c) {
      if (J(r, c) != 0.0) {
        out.cols.push_back(c);
        out.values.push_back(J(r, c));
      }
    }
    out.row_starts.push_back(static_cast<int>(out.cols.size()));
  }
  return out;
}

TEST(ReducedCameraCovariance, MatchesTheDenseInverse) {
  std::mt19937 rng(7);
  const int points = 40, camera_cols = 9;
  const Eigen::MatrixXd J = RandomBlockJacobian(points, camera_cols, 6, &rng);
  std::normal_distribution<double> normal(0.0, 0.5);
  std::vector<double> residuals(static_cast<std::size_t>(J.rows()));
  for (double& r : residuals) r = normal(rng);

  tk::sfm::CameraCovariance cov;
  ASSERT_TRUE(tk::sfm::ReducedCameraCovariance(ToRows(J), residuals, points, &cov));
  const int redundancy = static_cast<int>(J.rows() - J.cols());
  EXPECT_EQ(cov.redundancy, redundancy);
  double sum_sq = 0.0;
  for (double r : residuals) sum_sq += r * r;
  EXPECT_NEAR(cov.sigma0_squared, sum_sq / redundancy, 1e-12);

  const Eigen::MatrixXd full = (J.transpose() * J).inverse();
  const Eigen::MatrixXd expected =
      cov.sigma0_squared * full.bottomRightCorner(camera_cols, camera_cols);
  ASSERT_EQ(cov.covariance.rows(), camera_cols);
  EXPECT_LT((cov.covariance - expected).norm(), kRelativeTolerance * expected.norm());
}

TEST(ReducedCameraCovariance, ColumnScalesDoNotMatter) {
  // A camera column in pixels beside one in radians: the same covariance after unscaling.
  std::mt19937 rng(11);
  const int points = 30, camera_cols = 6;
  Eigen::MatrixXd J = RandomBlockJacobian(points, camera_cols, 5, &rng);
  const std::vector<double> residuals(static_cast<std::size_t>(J.rows()), 0.3);
  tk::sfm::CameraCovariance a, b;
  ASSERT_TRUE(tk::sfm::ReducedCameraCovariance(ToRows(J), residuals, points, &a));
  const double scale = 1e-4;  // the last parameter measured in units 1e4 times larger
  J.col(J.cols() - 1) /= scale;
  ASSERT_TRUE(tk::sfm::ReducedCameraCovariance(ToRows(J), residuals, points, &b));
  const int last = camera_cols - 1;
  EXPECT_NEAR(b.covariance(last, last), a.covariance(last, last) * scale * scale,
              kRelativeTolerance * a.covariance(last, last) * scale * scale);
  EXPECT_NEAR(b.covariance(0, 0), a.covariance(0, 0), kRelativeTolerance * a.covariance(0, 0));
}

TEST(ReducedCameraCovariance, GaugeFreedomIsRefused) {
  // Two camera columns that always move together: the reduced system is singular.
  std::mt19937 rng(3);
  const int points = 20, camera_cols = 5;
  Eigen::MatrixXd J = RandomBlockJacobian(points, camera_cols, 5, &rng);
  J.col(J.cols() - 1) = 2.0 * J.col(J.cols() - 2);
  const std::vector<double> residuals(static_cast<std::size_t>(J.rows()), 0.1);
  tk::sfm::CameraCovariance cov;
  EXPECT_FALSE(tk::sfm::ReducedCameraCovariance(ToRows(J), residuals, points, &cov));
  EXPECT_EQ(cov.covariance.size(), 0);
}

TEST(ReducedCameraCovariance, NoRedundancyIsRefused) {
  std::mt19937 rng(5);
  const Eigen::MatrixXd J = RandomBlockJacobian(2, 3, 2, &rng);  // 4 rows, 9 columns
  tk::sfm::CameraCovariance cov;
  EXPECT_FALSE(tk::sfm::ReducedCameraCovariance(ToRows(J), std::vector<double>(4, 0.1), 2, &cov));
}

}  // namespace
