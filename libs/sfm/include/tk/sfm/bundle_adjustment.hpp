// Bundle adjustment ([face-blasting] §2.5(1), eq. 1): minimises the sum over observations of
// rho(|x_ij - P_j(X_i)|^2), the reprojection error in pixels through the COLMAP camera model,
// over the poses of the variable images, the points and optionally the intrinsics, with Ceres
// (Levenberg-Marquardt, Schur complement solver; Ceres stays inside bundle_adjustment.cpp).
//
// Gauge: the caller names images whose pose is constant and, for global adjustment, one image
// whose largest translation component is held (the scale of an uncalibrated-scale model).
// Observations whose normalised coordinates are NaN are skipped. Never throws on a failed
// solve: the summary says so (`usable` false) and the reconstruction keeps Ceres' last iterate.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "tk/sfm/reconstruction.hpp"

namespace tk::sfm {

enum class RobustLoss { kTrivial, kHuber, kCauchy };
enum class BaLinearSolver { kAuto, kDenseSchur, kSparseSchur, kIterativeSchur };

RobustLoss RobustLossFromName(const std::string& name);     // trivial, huber, cauchy
const char* RobustLossName(RobustLoss loss);                  // the name RobustLossFromName takes
BaLinearSolver BaLinearSolverFromName(const std::string& name);  // auto, dense_schur, ...
const char* BaLinearSolverName(BaLinearSolver solver);

struct BundleAdjustmentOptions {
  RobustLoss loss = RobustLoss::kCauchy;
  double loss_scale_px = 1.0;        // residual where the robust loss starts to bend
  bool refine_focal_length = false;
  bool refine_principal_point = false;
  bool refine_distortion = false;
  int max_iterations = 100;
  double function_tolerance = 1e-6;
  double gradient_tolerance = 1e-10;
  double parameter_tolerance = 1e-8;
  BaLinearSolver linear_solver = BaLinearSolver::kAuto;  // auto: dense Schur up to 50 images
  int threads = 1;
  // After the solve, the standard deviation of every refined intrinsic (marginal_covariance.hpp:
  // the points eliminated, the gauge held as the config holds it). Costs one Jacobian
  // evaluation and a small dense inverse.
  bool estimate_intrinsics_std = false;

  bool Check(std::string* why) const;
};

struct BundleAdjustmentConfig {
  std::vector<int> variable_images;  // poses optimised (registered images)
  std::vector<int> constant_images;  // poses held (their observations still constrain points)
  std::vector<int> tracks;           // triangulated tracks optimised; empty: every point seen by
                                     // the variable images
  std::vector<int> constant_tracks;  // points held
  int scale_image = -1;              // hold this image's largest translation component (gauge)
};

struct BundleAdjustmentSummary {
  bool usable = false;
  int iterations = 0;
  double initial_rms_px = 0.0;  // over the residuals in the problem, before robust weighting
  double final_rms_px = 0.0;
  double seconds = 0.0;
  std::size_t num_residuals = 0;
  std::string solver;           // the linear solver used
  std::string message;          // Ceres' termination message
  // With estimate_intrinsics_std: camera id -> the standard deviation of each intrinsic in its
  // own unit (pixels for focal length and principal point), 0 for held ones; a camera whose
  // reduced system was singular gets +inf for its refined ones.
  std::map<std::uint32_t, std::vector<double>> intrinsics_std;
  double std_seconds = 0.0;
};

BundleAdjustmentSummary BundleAdjust(const BundleAdjustmentConfig& config,
                                     const BundleAdjustmentOptions& options,
                                     Reconstruction* reconstruction);

// Refines one point with every pose and intrinsic held (Gauss-Newton through Ceres), from the
// pixel observations in the given images. Returns false if the solve fails.
bool RefinePoint(const Reconstruction& reconstruction,
                 const std::vector<std::pair<int, Eigen::Vector2d>>& image_and_pixel,
                 Eigen::Vector3d* point_in_world);

// A self-check for tests: the largest difference between the hand-chained Jacobians of the
// reprojection costs (intrinsics refined, intrinsics held, pose held; every block) and central
// differences of their residuals, relative to the largest entry of the block, at this camera,
// pose and world point.
double ReprojectionJacobianError(const geometry::Camera& camera,
                                 const geometry::Rigid3d& cam_from_world,
                                 const Eigen::Vector3d& point_in_world);

}  // namespace tk::sfm
