// Ceres lives in this file only.
#include "tk/sfm/bundle_adjustment.hpp"

#include <ceres/ceres.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <set>

#include "tk/core/error.hpp"
#include "tk/core/timing.hpp"
#include "tk/sfm/marginal_covariance.hpp"

namespace tk::sfm {
namespace {

using geometry::CameraModel;

// The number of intrinsics of each COLMAP model, at compile time.
template <CameraModel kModel>
constexpr int kParamsOf = kModel == CameraModel::kSimplePinhole ? 3
                          : kModel == CameraModel::kPinhole     ? 4
                          : kModel == CameraModel::kSimpleRadial ? 4
                          : kModel == CameraModel::kRadial       ? 5
                          : kModel == CameraModel::kOpenCV       ? 8
                                                                 : 12;

// Pixel from normalised coordinates for the COLMAP models (camera.hpp gives the formulas). The
// model is a template argument so that each one computes only its own terms: autodiff Jets pay
// for every product, and the general rational OpenCV formula with zeros made the Jacobians of a
// SIMPLE_RADIAL camera about twice as costly. `P` is T for refined intrinsics, double for held ones.
template <CameraModel kModel, typename P, typename T>
void ImgFromCam(const P* p, const T& x, const T& y, T* u, T* v) {
  if constexpr (kModel == CameraModel::kSimplePinhole) {
    *u = p[0] * x + p[1];
    *v = p[0] * y + p[2];
  } else if constexpr (kModel == CameraModel::kPinhole) {
    *u = p[0] * x + p[2];
    *v = p[1] * y + p[3];
  } else if constexpr (kModel == CameraModel::kSimpleRadial || kModel == CameraModel::kRadial) {
    const T r2 = x * x + y * y;
    T radial;
    if constexpr (kModel == CameraModel::kSimpleRadial) {
      radial = T(1) + p[3] * r2;
    } else {
      radial = T(1) + r2 * (p[3] + p[4] * r2);
    }
    *u = p[0] * (x * radial) + p[1];
    *v = p[0] * (y * radial) + p[2];
  } else {
    const T r2 = x * x + y * y;
    T radial;
    if constexpr (kModel == CameraModel::kOpenCV) {
      radial = T(1) + r2 * (p[4] + p[5] * r2);
    } else {
      radial = (T(1) + r2 * (p[4] + r2 * (p[5] + r2 * p[8]))) /
               (T(1) + r2 * (p[9] + r2 * (p[10] + r2 * p[11])));
    }
    const T xd = x * radial + T(2) * p[6] * x * y + p[7] * (r2 + T(2) * x * x);
    const T yd = y * radial + p[6] * (r2 + T(2) * y * y) + T(2) * p[7] * x * y;
    *u = p[0] * xd + p[2];
    *v = p[1] * yd + p[3];
  }
}

// The residual every cost below shares: observed pixel minus the projection of a point given in
// the camera frame, through the intrinsics `params`.
template <CameraModel kModel, typename P, typename T>
void PixelResidual(const P* params, const Eigen::Matrix<T, 3, 1>& point_in_cam, double observed_x,
                   double observed_y, T* residual) {
  T u, v;
  ImgFromCam<kModel>(params, T(point_in_cam.x() / point_in_cam.z()),
                     T(point_in_cam.y() / point_in_cam.z()), &u, &v);
  residual[0] = u - T(observed_x);
  residual[1] = v - T(observed_y);
}

// cam_from_world (quaternion x y z w, translation) applied to a world point.
template <typename T>
Eigen::Matrix<T, 3, 1> PointInCamera(const T* rotation, const T* translation, const T* point) {
  const Eigen::Map<const Eigen::Quaternion<T>> q(rotation);
  const Eigen::Map<const Eigen::Matrix<T, 3, 1>> t(translation);
  const Eigen::Map<const Eigen::Matrix<T, 3, 1>> X(point);
  return q * X + t;
}

template <CameraModel kModel>
struct ReprojectionCost {
  double observed_x, observed_y;

  template <typename T>
  bool operator()(const T* rotation, const T* translation, const T* point, const T* intrinsics,
                  T* residual) const {
    PixelResidual<kModel>(intrinsics, PointInCamera(rotation, translation, point), observed_x,
                          observed_y, residual);
    return true;
  }
};

// Intrinsics held: plain doubles, so the Jets carry only the pose and the point.
template <CameraModel kModel>
struct FixedIntrinsicsCost {
  std::array<double, 12> intrinsics;
  double observed_x, observed_y;

  template <typename T>
  bool operator()(const T* rotation, const T* translation, const T* point, T* residual) const {
    PixelResidual<kModel>(intrinsics.data(), PointInCamera(rotation, translation, point),
                          observed_x, observed_y, residual);
    return true;
  }
};

// Pose and intrinsics held (an image outside a local adjustment window): only the point moves.
template <CameraModel kModel>
struct FixedPoseCost {
  std::array<double, 12> intrinsics;
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
  double observed_x, observed_y;

  template <typename T>
  bool operator()(const T* point, T* residual) const {
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> X(point);
    PixelResidual<kModel>(intrinsics.data(),
                          Eigen::Matrix<T, 3, 1>(R.cast<T>() * X + t.cast<T>()), observed_x,
                          observed_y, residual);
    return true;
  }
};

std::array<double, 12> Padded(const std::vector<double>& params) {
  std::array<double, 12> out{};
  std::copy(params.begin(), params.end(), out.begin());
  return out;
}

// The three costs for one model, as factories that ForModel picks at run time.
template <CameraModel kModel>
struct RefinedCost {
  static ceres::CostFunction* Make(const Eigen::Vector2d& pixel) {
    return new ceres::AutoDiffCostFunction<ReprojectionCost<kModel>, 2, 4, 3, 3, kParamsOf<kModel>>(
        new ReprojectionCost<kModel>{pixel.x(), pixel.y()});
  }
};
template <CameraModel kModel>
struct HeldIntrinsicsCost {
  static ceres::CostFunction* Make(const std::vector<double>& params, const Eigen::Vector2d& pixel) {
    return new ceres::AutoDiffCostFunction<FixedIntrinsicsCost<kModel>, 2, 4, 3, 3>(
        new FixedIntrinsicsCost<kModel>{Padded(params), pixel.x(), pixel.y()});
  }
};
template <CameraModel kModel>
struct HeldPoseCost {
  static ceres::CostFunction* Make(const std::vector<double>& params, const Eigen::Matrix3d& R,
                                   const Eigen::Vector3d& t, const Eigen::Vector2d& pixel) {
    return new ceres::AutoDiffCostFunction<FixedPoseCost<kModel>, 2, 3>(
        new FixedPoseCost<kModel>{Padded(params), R, t, pixel.x(), pixel.y()});
  }
};

template <template <CameraModel> class Factory, typename... Args>
ceres::CostFunction* ForModel(CameraModel model, const Args&... args) {
  switch (model) {
    case CameraModel::kSimplePinhole: return Factory<CameraModel::kSimplePinhole>::Make(args...);
    case CameraModel::kPinhole: return Factory<CameraModel::kPinhole>::Make(args...);
    case CameraModel::kSimpleRadial: return Factory<CameraModel::kSimpleRadial>::Make(args...);
    case CameraModel::kRadial: return Factory<CameraModel::kRadial>::Make(args...);
    case CameraModel::kOpenCV: return Factory<CameraModel::kOpenCV>::Make(args...);
    case CameraModel::kFullOpenCV: return Factory<CameraModel::kFullOpenCV>::Make(args...);
  }
  throw Error("bundle adjustment: unsupported camera model");
}

ceres::CostFunction* MakeCost(CameraModel model, const Eigen::Vector2d& pixel) {
  return ForModel<RefinedCost>(model, pixel);
}

ceres::LossFunction* MakeLoss(RobustLoss loss, double scale) {
  switch (loss) {
    case RobustLoss::kHuber: return new ceres::HuberLoss(scale);
    case RobustLoss::kCauchy: return new ceres::CauchyLoss(scale);
    case RobustLoss::kTrivial:
    default: return nullptr;
  }
}

// Indices of the intrinsics held constant, given what is refined.
std::vector<int> ConstantIntrinsics(CameraModel model, const BundleAdjustmentOptions& o) {
  const bool two_focals = model == CameraModel::kPinhole || model == CameraModel::kOpenCV ||
                          model == CameraModel::kFullOpenCV;
  const int n = static_cast<int>(geometry::NumParams(model));
  const int focal_end = two_focals ? 2 : 1;
  const int pp_end = focal_end + 2;
  std::vector<int> constant;
  for (int i = 0; i < n; ++i) {
    const bool refine = i < focal_end ? o.refine_focal_length
                        : i < pp_end  ? o.refine_principal_point
                                      : o.refine_distortion;
    if (!refine) constant.push_back(i);
  }
  return constant;
}

struct PoseBlock {
  double q[4];  // x y z w (Eigen's storage order)
  double t[3];
};

// The standard deviation of every refined intrinsic at the solution (marginal_covariance.hpp),
// the robust loss applied (its weights are the solution's); held blocks are left out of the
// Jacobian, so the gauge is the one the problem holds.
std::map<std::uint32_t, std::vector<double>> IntrinsicsStd(
    ceres::Problem* problem, const std::vector<double*>& point_blocks,
    std::map<int, PoseBlock>& poses, std::map<std::uint32_t, std::vector<double>>* intrinsics,
    const Reconstruction& rec, const BundleAdjustmentOptions& options) {
  ceres::Problem::EvaluateOptions eval;
  eval.parameter_blocks = point_blocks;
  for (auto& [i, pose] : poses) {
    for (double* block : {pose.q, pose.t}) {
      if (!problem->IsParameterBlockConstant(block)) eval.parameter_blocks.push_back(block);
    }
  }
  int first_col = 0;
  for (double* block : eval.parameter_blocks) first_col += problem->ParameterBlockTangentSize(block);
  // Where each camera's refined intrinsics start among the columns, and which they are.
  std::map<std::uint32_t, std::pair<int, std::vector<int>>> columns;
  for (auto& [camera_id, params] : *intrinsics) {
    if (problem->IsParameterBlockConstant(params.data())) continue;
    const std::vector<int> held = ConstantIntrinsics(rec.cameras.at(camera_id).model, options);
    std::vector<int> refined;
    for (int i = 0; i < static_cast<int>(params.size()); ++i) {
      if (std::find(held.begin(), held.end(), i) == held.end()) refined.push_back(i);
    }
    columns[camera_id] = {first_col, refined};
    first_col += static_cast<int>(refined.size());
    eval.parameter_blocks.push_back(params.data());
  }
  std::map<std::uint32_t, std::vector<double>> out;
  for (const auto& [camera_id, params] : *intrinsics) {
    out[camera_id].assign(params.size(), 0.0);
  }
  if (columns.empty()) return out;
  std::vector<double> residuals;
  ceres::CRSMatrix crs;
  if (!problem->Evaluate(eval, nullptr, &residuals, nullptr, &crs)) return out;
  CompressedRows J;
  J.num_rows = crs.num_rows;
  J.num_cols = crs.num_cols;
  J.row_starts = std::move(crs.rows);
  J.cols = std::move(crs.cols);
  J.values = std::move(crs.values);
  CameraCovariance cov;
  const bool ok =
      ReducedCameraCovariance(J, residuals, static_cast<int>(point_blocks.size()), &cov);
  const int camera_col0 = 3 * static_cast<int>(point_blocks.size());
  for (const auto& [camera_id, where] : columns) {
    const auto& [col, refined] = where;
    for (std::size_t k = 0; k < refined.size(); ++k) {
      const int c = col + static_cast<int>(k) - camera_col0;
      out[camera_id][static_cast<std::size_t>(refined[k])] =
          ok ? std::sqrt(std::max(0.0, cov.covariance(c, c)))
             : std::numeric_limits<double>::infinity();
    }
  }
  return out;
}


}  // namespace


RobustLoss RobustLossFromName(const std::string& name) {
  if (name == "trivial" || name == "none") return RobustLoss::kTrivial;
  if (name == "huber") return RobustLoss::kHuber;
  if (name == "cauchy") return RobustLoss::kCauchy;
  throw UsageError("unknown robust loss '" + name + "' (trivial, huber, cauchy)");
}

BaLinearSolver BaLinearSolverFromName(const std::string& name) {
  if (name == "auto") return BaLinearSolver::kAuto;
  if (name == "dense_schur") return BaLinearSolver::kDenseSchur;
  if (name == "sparse_schur") return BaLinearSolver::kSparseSchur;
  if (name == "iterative_schur") return BaLinearSolver::kIterativeSchur;
  throw UsageError("unknown linear solver '" + name +
                   "' (auto, dense_schur, sparse_schur, iterative_schur)");
}

const char* BaLinearSolverName(BaLinearSolver solver) {
  switch (solver) {
    case BaLinearSolver::kDenseSchur: return "dense_schur";
    case BaLinearSolver::kSparseSchur: return "sparse_schur";
    case BaLinearSolver::kIterativeSchur: return "iterative_schur";
    case BaLinearSolver::kAuto:
    default: return "auto";
  }
}

bool BundleAdjustmentOptions::Check(std::string* why) const {
  if (!(loss_scale_px > 0) || !std::isfinite(loss_scale_px)) {
    *why = "the robust loss scale must be a positive number of pixels";
    return false;
  }
  if (max_iterations < 1) {
    *why = "bundle adjustment needs at least one iteration";
    return false;
  }
  if (!(function_tolerance > 0)) {
    *why = "the function tolerance must be positive";
    return false;
  }
  return true;
}

BundleAdjustmentSummary BundleAdjust(const BundleAdjustmentConfig& config,
                                     const BundleAdjustmentOptions& options,
                                     Reconstruction* reconstruction) {
  Reconstruction& rec = *reconstruction;
  const auto start = std::chrono::steady_clock::now();
  BundleAdjustmentSummary summary;

  std::set<int> variable(config.variable_images.begin(), config.variable_images.end());
  std::set<int> constant(config.constant_images.begin(), config.constant_images.end());
  for (int i : constant) variable.erase(i);
  std::set<int> track_set(config.tracks.begin(), config.tracks.end());
  if (config.tracks.empty()) {
    for (int i : variable) {
      const SfmImage& image = rec.images[static_cast<std::size_t>(i)];
      for (int t : image.track_of_keypoint) {
        if (t >= 0 && rec.tracks[static_cast<std::size_t>(t)].triangulated) track_set.insert(t);
      }
    }
  }
  const std::set<int> constant_tracks(config.constant_tracks.begin(), config.constant_tracks.end());

  std::map<int, PoseBlock> poses;
  std::map<std::uint32_t, std::vector<double>> intrinsics;
  const auto pose_of = [&](int i) -> PoseBlock& {
    auto it = poses.find(i);
    if (it != poses.end()) return it->second;
    PoseBlock block;
    const auto& pose = rec.images[static_cast<std::size_t>(i)].cam_from_world;
    const Eigen::Quaterniond q = pose.rotation.normalized();
    block.q[0] = q.x(); block.q[1] = q.y(); block.q[2] = q.z(); block.q[3] = q.w();
    for (int c = 0; c < 3; ++c) block.t[c] = pose.translation[c];
    return poses.emplace(i, block).first->second;
  };

  const bool refine_intrinsics = options.refine_focal_length || options.refine_principal_point ||
                                 options.refine_distortion;
  ceres::Problem::Options problem_options;
  problem_options.loss_function_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  double initial_sq = 0.0;
  std::set<int> constant_pose_images;
  std::vector<double*> point_blocks;  // the points in the problem, not held
  for (int t : track_set) {
    Track& track = rec.tracks[static_cast<std::size_t>(t)];
    if (!track.triangulated) continue;
    for (std::size_t e = 0; e < track.elements.size(); ++e) {
      if (!track.in_point[e]) continue;
      const TrackElement& el = track.elements[e];
      const SfmImage& image = rec.images[static_cast<std::size_t>(el.image)];
      if (!image.registered) continue;
      if (!image.normalized[static_cast<std::size_t>(el.keypoint)].allFinite()) continue;
      const bool is_variable = variable.count(el.image) > 0;
      if (!is_variable) constant_pose_images.insert(el.image);
      const geometry::Camera& camera = rec.CameraOf(image);
      const Eigen::Vector2d& pixel = image.keypoints[static_cast<std::size_t>(el.keypoint)];
      const double err = ReprojectionErrorPx(rec, track, el);
      if (std::isfinite(err)) initial_sq += err * err;
      ++summary.num_residuals;
      if (!refine_intrinsics && !is_variable) {
        const Eigen::Matrix3d R = image.cam_from_world.rotation.normalized().toRotationMatrix();
        problem.AddResidualBlock(
            ForModel<HeldPoseCost>(camera.model, camera.params, R, image.cam_from_world.translation,
                                   pixel),
            MakeLoss(options.loss, options.loss_scale_px), track.point_in_world.data());
        continue;
      }
      PoseBlock& pose = pose_of(el.image);
      if (!refine_intrinsics) {
        problem.AddResidualBlock(
            ForModel<HeldIntrinsicsCost>(camera.model, camera.params, pixel),
            MakeLoss(options.loss, options.loss_scale_px), pose.q, pose.t,
            track.point_in_world.data());
        continue;
      }
      auto& params = intrinsics[image.camera_id];
      if (params.empty()) params = camera.params;
      problem.AddResidualBlock(MakeCost(camera.model, pixel),
                               MakeLoss(options.loss, options.loss_scale_px), pose.q, pose.t,
                               track.point_in_world.data(), params.data());
    }
    if (!problem.HasParameterBlock(track.point_in_world.data())) continue;
    if (constant_tracks.count(t)) {
      problem.SetParameterBlockConstant(track.point_in_world.data());
    } else {
      point_blocks.push_back(track.point_in_world.data());
    }
  }
  if (summary.num_residuals == 0) {
    summary.message = "no observations to adjust";
    return summary;
  }
  for (auto& [i, pose] : poses) {
    problem.SetManifold(pose.q, new ceres::EigenQuaternionManifold);
    if (constant_pose_images.count(i)) {
      problem.SetParameterBlockConstant(pose.q);
      problem.SetParameterBlockConstant(pose.t);
    } else if (i == config.scale_image) {
      int largest = 0;
      for (int c = 1; c < 3; ++c) {
        if (std::abs(pose.t[c]) > std::abs(pose.t[largest])) largest = c;
      }
      problem.SetManifold(pose.t, new ceres::SubsetManifold(3, {largest}));
    }
  }
  for (auto& [camera_id, params] : intrinsics) {
    const geometry::Camera& camera = rec.cameras.at(camera_id);
    const std::vector<int> held = ConstantIntrinsics(camera.model, options);
    if (held.size() == params.size()) {
      problem.SetParameterBlockConstant(params.data());
    } else if (!held.empty()) {
      problem.SetManifold(params.data(),
                          new ceres::SubsetManifold(static_cast<int>(params.size()), held));
    }
  }

  ceres::Solver::Options solver_options;
  BaLinearSolver solver = options.linear_solver;
  if (solver == BaLinearSolver::kAuto) {
    solver = variable.size() <= 50 ? BaLinearSolver::kDenseSchur : BaLinearSolver::kSparseSchur;
  }
  if (solver == BaLinearSolver::kSparseSchur &&
      !ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE) &&
      !ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::EIGEN_SPARSE)) {
    solver = BaLinearSolver::kIterativeSchur;
  }
  switch (solver) {
    case BaLinearSolver::kDenseSchur:
      solver_options.linear_solver_type = ceres::DENSE_SCHUR;
      break;
    case BaLinearSolver::kSparseSchur:
      solver_options.linear_solver_type = ceres::SPARSE_SCHUR;
      break;
    default:
      solver_options.linear_solver_type = ceres::ITERATIVE_SCHUR;
      solver_options.preconditioner_type = ceres::SCHUR_JACOBI;
      break;
  }
  summary.solver = BaLinearSolverName(solver);
  solver_options.max_num_iterations = options.max_iterations;
  solver_options.function_tolerance = options.function_tolerance;
  solver_options.gradient_tolerance = options.gradient_tolerance;
  solver_options.parameter_tolerance = options.parameter_tolerance;
  // One Ceres thread whatever options.threads says: with several, Ceres sums the gradient and the
  // Schur complement blocks in scheduling order, and poses then differed in the last digits
  // (~1e-16) between two runs at --threads 2, breaking "same inputs, same bytes".
  solver_options.num_threads = 1;
  solver_options.minimizer_progress_to_stdout = false;
  solver_options.logging_type = ceres::SILENT;
  ceres::Solver::Summary ceres_summary;
  ceres::Solve(solver_options, &problem, &ceres_summary);
  if (options.estimate_intrinsics_std && refine_intrinsics && ceres_summary.IsSolutionUsable()) {
    const auto std_start = std::chrono::steady_clock::now();
    summary.intrinsics_std = IntrinsicsStd(&problem, point_blocks, poses, &intrinsics, rec, options);
    summary.std_seconds = core::Seconds(std_start);
  }

  for (const auto& [i, pose] : poses) {
    SfmImage& image = rec.images[static_cast<std::size_t>(i)];
    image.cam_from_world.rotation =
        Eigen::Quaterniond(pose.q[3], pose.q[0], pose.q[1], pose.q[2]).normalized();
    image.cam_from_world.translation = Eigen::Vector3d(pose.t[0], pose.t[1], pose.t[2]);
  }
  for (const auto& [camera_id, params] : intrinsics) rec.cameras.at(camera_id).params = params;
  if (refine_intrinsics) rec.ComputeNormalized();

  double final_sq = 0.0;
  for (int t : track_set) {
    const Track& track = rec.tracks[static_cast<std::size_t>(t)];
    if (!track.triangulated) continue;
    for (std::size_t e = 0; e < track.elements.size(); ++e) {
      if (!track.in_point[e]) continue;
      const double err = ReprojectionErrorPx(rec, track, track.elements[e]);
      if (std::isfinite(err)) final_sq += err * err;
    }
  }
  const double n = static_cast<double>(summary.num_residuals);
  summary.initial_rms_px = std::sqrt(initial_sq / n);
  summary.final_rms_px = std::sqrt(final_sq / n);
  summary.iterations = static_cast<int>(ceres_summary.iterations.size());
  summary.usable = ceres_summary.IsSolutionUsable();
  summary.message = ceres_summary.message;
  summary.seconds =
      core::Seconds(start);
  return summary;
}

bool RefinePoint(const Reconstruction& rec,
                 const std::vector<std::pair<int, Eigen::Vector2d>>& image_and_pixel,
                 Eigen::Vector3d* point_in_world) {
  ceres::Problem problem;
  std::vector<PoseBlock> poses(image_and_pixel.size());
  std::vector<std::vector<double>> intrinsics(image_and_pixel.size());
  for (std::size_t j = 0; j < image_and_pixel.size(); ++j) {
    const SfmImage& image = rec.images[static_cast<std::size_t>(image_and_pixel[j].first)];
    const Eigen::Quaterniond q = image.cam_from_world.rotation.normalized();
    poses[j].q[0] = q.x(); poses[j].q[1] = q.y(); poses[j].q[2] = q.z(); poses[j].q[3] = q.w();
    for (int c = 0; c < 3; ++c) poses[j].t[c] = image.cam_from_world.translation[c];
    const geometry::Camera& camera = rec.CameraOf(image);
    intrinsics[j] = camera.params;
    problem.AddResidualBlock(MakeCost(camera.model, image_and_pixel[j].second), nullptr,
                             poses[j].q, poses[j].t, point_in_world->data(), intrinsics[j].data());
    problem.SetParameterBlockConstant(poses[j].q);
    problem.SetParameterBlockConstant(poses[j].t);
    problem.SetParameterBlockConstant(intrinsics[j].data());
  }
  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::DENSE_QR;
  solver_options.logging_type = ceres::SILENT;
  solver_options.max_num_iterations = 50;
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &problem, &summary);
  return summary.IsSolutionUsable() && point_in_world->allFinite();
}

}  // namespace tk::sfm
