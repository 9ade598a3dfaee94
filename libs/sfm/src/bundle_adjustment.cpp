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
#include <memory>
#include <set>
#include <type_traits>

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

// The derivatives of a pixel with respect to the point in the camera frame and to the
// intrinsics. The rotation, translation and perspective division are differentiated by formula
// below; only the camera model's pixel-from-normalised map (which differs per model) goes
// through forward-mode Jets, over its own 2 + N inputs. Jets through the whole chain carried 14
// derivatives through the quaternion product and made the Jacobians about twice as costly.
template <CameraModel kModel, bool kRefineIntrinsics>
struct Projection {
  static constexpr int kParams = kParamsOf<kModel>;
  using Jet = ceres::Jet<double, 2 + (kRefineIntrinsics ? kParams : 0)>;

  double u = 0, v = 0;
  Eigen::Matrix<double, 2, 3, Eigen::RowMajor> d_point;                    // d(u, v) / d pc
  Eigen::Matrix<double, 2, kParams, Eigen::RowMajor> d_intrinsics;  // when refined

  // `derivatives` false: u and v only.
  Projection(const double* params, const Eigen::Vector3d& pc, bool derivatives) {
    const double inv_z = 1.0 / pc.z();
    const double xn = pc.x() * inv_z, yn = pc.y() * inv_z;
    if (!derivatives) {
      ImgFromCam<kModel>(params, xn, yn, &u, &v);
      return;
    }
    const Jet x(xn, 0), y(yn, 1);
    Jet ju, jv;
    if constexpr (kRefineIntrinsics) {
      std::array<Jet, kParams> p;
      for (int i = 0; i < kParams; ++i) p[static_cast<std::size_t>(i)] = Jet(params[i], 2 + i);
      ImgFromCam<kModel>(p.data(), x, y, &ju, &jv);
      for (int i = 0; i < kParams; ++i) {
        d_intrinsics(0, i) = ju.v[2 + i];
        d_intrinsics(1, i) = jv.v[2 + i];
      }
    } else {
      ImgFromCam<kModel>(params, x, y, &ju, &jv);
    }
    u = ju.a;
    v = jv.a;
    // d(xn, yn) / d pc = [1/z 0 -xn/z; 0 1/z -yn/z], chained with d(u, v) / d(xn, yn).
    Eigen::Matrix<double, 2, 3, Eigen::RowMajor> d_normalised;
    d_normalised << inv_z, 0, -xn * inv_z, 0, inv_z, -yn * inv_z;
    Eigen::Matrix2d d_uv;
    d_uv << ju.v[0], ju.v[1], jv.v[0], jv.v[1];
    d_point = d_uv * d_normalised;
  }
};

// pc = q X + t for the quaternion q = (x y z w) = (v, w) as Eigen applies it to a point:
// pc = X + w uv + v x uv with uv = 2 v x X, and its derivatives by the formula itself (so they
// hold for the values Ceres passes, unit or not). [a] b = a x b; d(a x b)/da = -[b].
struct RotatedPoint {
  Eigen::Vector3d pc;
  Eigen::Matrix<double, 3, 7, Eigen::RowMajor> d_pose;  // columns q (x y z w), t
  Eigen::Matrix3d d_X;

  // `pose`: q then t; `derivatives` false: pc only.
  RotatedPoint(const double* pose, const double* X, bool derivatives) {
    const Eigen::Vector3d v(pose[0], pose[1], pose[2]), x(X[0], X[1], X[2]);
    const double w = pose[3];
    const Eigen::Vector3d uv = 2.0 * v.cross(x);
    pc = x + w * uv + v.cross(uv) + Eigen::Vector3d(pose[4], pose[5], pose[6]);
    if (!derivatives) return;
    const Eigen::Matrix3d sx = Skew(x), sv = Skew(v);
    d_pose.leftCols<3>() = -2.0 * w * sx - Skew(uv) - 2.0 * sv * sx;
    d_pose.col(3) = uv;
    d_pose.rightCols<3>().setIdentity();
    d_X = Eigen::Matrix3d::Identity() + 2.0 * w * sv + 2.0 * sv * sv;
  }
  static Eigen::Matrix3d Skew(const Eigen::Vector3d& a) {
    Eigen::Matrix3d m;
    m << 0, -a.z(), a.y(), a.z(), 0, -a.x(), -a.y(), a.x(), 0;
    return m;
  }
};

// Writes the 2 x n row-major block `d` to a Ceres Jacobian when Ceres asks for it.
template <typename Block>
void Put(double* jacobian, const Block& d) {
  using Out = Eigen::Matrix<double, 2, Block::ColsAtCompileTime, Eigen::RowMajor>;
  if (!jacobian) return;
  Eigen::Map<Out> out(jacobian);
  out = d;
}

// Observed pixel minus projected, for the pose block (quaternion x y z w, translation) and the
// point, with the intrinsics a third block (kRefineIntrinsics) or held, copied in; each block
// Ceres holds constant gets no Jacobian.
template <CameraModel kModel, bool kRefineIntrinsics>
class PoseCostFunction final
    : public std::conditional_t<kRefineIntrinsics, ceres::SizedCostFunction<2, 7, 3, kParamsOf<kModel>>,
                                ceres::SizedCostFunction<2, 7, 3>> {
 public:
  PoseCostFunction(const std::vector<double>& held_intrinsics, const Eigen::Vector2d& pixel)
      : pixel_(pixel) {
    std::copy(held_intrinsics.begin(), held_intrinsics.end(), intrinsics_.begin());
  }
  bool Evaluate(const double* const* parameters, double* residuals,
                double** jacobians) const override {
    const RotatedPoint r(parameters[0], parameters[1], jacobians != nullptr);
    const double* intrinsics = kRefineIntrinsics ? parameters[2] : intrinsics_.data();
    const Projection<kModel, kRefineIntrinsics> p(intrinsics, r.pc, jacobians != nullptr);
    residuals[0] = p.u - pixel_.x();
    residuals[1] = p.v - pixel_.y();
    if (!jacobians) return true;
    Put(jacobians[0], p.d_point * r.d_pose);
    Put(jacobians[1], p.d_point * r.d_X);
    if constexpr (kRefineIntrinsics) Put(jacobians[2], p.d_intrinsics);
    return true;
  }

 private:
  std::array<double, 12> intrinsics_{};  // held intrinsics, unused when refined
  Eigen::Vector2d pixel_;
};

// Pose and intrinsics held (an image outside a local adjustment window): only the point moves.
template <CameraModel kModel>
class HeldPoseCostFunction final : public ceres::SizedCostFunction<2, 3> {
 public:
  HeldPoseCostFunction(const std::vector<double>& params, const Eigen::Matrix3d& R,
                       const Eigen::Vector3d& t, const Eigen::Vector2d& pixel)
      : R_(R), t_(t), pixel_(pixel) {
    std::copy(params.begin(), params.end(), intrinsics_.begin());
  }
  bool Evaluate(const double* const* parameters, double* residuals,
                double** jacobians) const override {
    const Eigen::Vector3d pc = R_ * Eigen::Map<const Eigen::Vector3d>(parameters[0]) + t_;
    const Projection<kModel, false> p(intrinsics_.data(), pc, jacobians != nullptr);
    residuals[0] = p.u - pixel_.x();
    residuals[1] = p.v - pixel_.y();
    if (jacobians) Put(jacobians[0], p.d_point * R_);
    return true;
  }

 private:
  std::array<double, 12> intrinsics_{};
  Eigen::Matrix3d R_;
  Eigen::Vector3d t_;
  Eigen::Vector2d pixel_;
};

// The three costs for one model, as factories that ForModel picks at run time.
template <CameraModel kModel>
struct RefinedCost {
  static ceres::CostFunction* Make(const Eigen::Vector2d& pixel) {
    return new PoseCostFunction<kModel, true>({}, pixel);
  }
};
template <CameraModel kModel>
struct HeldIntrinsicsCost {
  static ceres::CostFunction* Make(const std::vector<double>& params, const Eigen::Vector2d& pixel) {
    return new PoseCostFunction<kModel, false>(params, pixel);
  }
};
template <CameraModel kModel>
struct HeldPoseCost {
  static ceres::CostFunction* Make(const std::vector<double>& params, const Eigen::Matrix3d& R,
                                   const Eigen::Vector3d& t, const Eigen::Vector2d& pixel) {
    return new HeldPoseCostFunction<kModel>(params, R, t, pixel);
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

// One parameter block per pose, the quaternion (x y z w, Eigen's storage order) then the
// translation: with rotation and translation in two blocks, every observation added a third
// camera-side block to the Schur elimination, and the elimination took about twice as long.
struct PoseBlock {
  double qt[7];
  const double* t() const { return qt + 4; }

  static PoseBlock From(const geometry::Rigid3d& cam_from_world) {
    PoseBlock block;
    const Eigen::Quaterniond q = cam_from_world.rotation.normalized();
    block.qt[0] = q.x(); block.qt[1] = q.y(); block.qt[2] = q.z(); block.qt[3] = q.w();
    for (int c = 0; c < 3; ++c) block.qt[4 + c] = cam_from_world.translation[c];
    return block;
  }
};

ceres::Manifold* PoseManifold() {
  return new ceres::ProductManifold<ceres::EigenQuaternionManifold, ceres::EuclideanManifold<3>>;
}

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
    if (!problem->IsParameterBlockConstant(pose.qt)) eval.parameter_blocks.push_back(pose.qt);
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

const char* RobustLossName(RobustLoss loss) {
  switch (loss) {
    case RobustLoss::kHuber: return "huber";
    case RobustLoss::kCauchy: return "cauchy";
    case RobustLoss::kTrivial:
    default: return "trivial";
  }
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
    return poses.emplace(i, PoseBlock::From(rec.images[static_cast<std::size_t>(i)].cam_from_world))
        .first->second;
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
            MakeLoss(options.loss, options.loss_scale_px), pose.qt, track.point_in_world.data());
        continue;
      }
      auto& params = intrinsics[image.camera_id];
      if (params.empty()) params = camera.params;
      problem.AddResidualBlock(MakeCost(camera.model, pixel),
                               MakeLoss(options.loss, options.loss_scale_px), pose.qt,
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
    if (constant_pose_images.count(i)) {
      problem.SetManifold(pose.qt, PoseManifold());
      problem.SetParameterBlockConstant(pose.qt);
    } else if (i == config.scale_image) {
      // The gauge's scale: the largest coordinate of this image's translation is held.
      int largest = 0;
      for (int c = 1; c < 3; ++c) {
        if (std::abs(pose.t()[c]) > std::abs(pose.t()[largest])) largest = c;
      }
      problem.SetManifold(pose.qt,
                          new ceres::ProductManifold<ceres::EigenQuaternionManifold, ceres::SubsetManifold>(
                              ceres::EigenQuaternionManifold{}, ceres::SubsetManifold(3, {largest})));
    } else {
      problem.SetManifold(pose.qt, PoseManifold());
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
        Eigen::Quaterniond(pose.qt[3], pose.qt[0], pose.qt[1], pose.qt[2]).normalized();
    image.cam_from_world.translation = Eigen::Vector3d(pose.t()[0], pose.t()[1], pose.t()[2]);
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

namespace {

// Max over blocks of |analytic - central difference| / max |analytic| for one cost function.
double JacobianError(const ceres::CostFunction& cost, std::vector<std::vector<double>> blocks) {
  const auto& sizes = cost.parameter_block_sizes();
  std::vector<double*> params;
  for (auto& b : blocks) params.push_back(b.data());
  std::vector<std::vector<double>> jac(blocks.size());
  std::vector<double*> jac_ptrs;
  for (std::size_t k = 0; k < blocks.size(); ++k) {
    jac[k].assign(2 * static_cast<std::size_t>(sizes[k]), 0.0);
    jac_ptrs.push_back(jac[k].data());
  }
  double residual[2];
  if (!cost.Evaluate(params.data(), residual, jac_ptrs.data())) return std::numeric_limits<double>::infinity();
  double worst = 0.0;
  for (std::size_t k = 0; k < blocks.size(); ++k) {
    double largest = 0.0, diff = 0.0;
    for (int c = 0; c < sizes[k]; ++c) {
      const double x = blocks[k][static_cast<std::size_t>(c)];
      const double h = 1e-6 * std::max(1.0, std::abs(x));
      double plus[2], minus[2];
      blocks[k][static_cast<std::size_t>(c)] = x + h;
      cost.Evaluate(params.data(), plus, nullptr);
      blocks[k][static_cast<std::size_t>(c)] = x - h;
      cost.Evaluate(params.data(), minus, nullptr);
      blocks[k][static_cast<std::size_t>(c)] = x;
      for (int r = 0; r < 2; ++r) {
        const double analytic = jac[k][static_cast<std::size_t>(r * sizes[k] + c)];
        largest = std::max(largest, std::abs(analytic));
        diff = std::max(diff, std::abs(analytic - (plus[r] - minus[r]) / (2 * h)));
      }
    }
    worst = std::max(worst, largest > 0 ? diff / largest : diff);
  }
  return worst;
}

}  // namespace

double ReprojectionJacobianError(const geometry::Camera& camera,
                                 const geometry::Rigid3d& cam_from_world,
                                 const Eigen::Vector3d& point_in_world) {
  const PoseBlock block = PoseBlock::From(cam_from_world);
  const std::vector<double> pose(block.qt, block.qt + 7);
  const std::vector<double> point(point_in_world.data(), point_in_world.data() + 3);
  const Eigen::Vector2d pixel = Eigen::Vector2d::Zero();
  const std::unique_ptr<ceres::CostFunction> refined(MakeCost(camera.model, pixel));
  const std::unique_ptr<ceres::CostFunction> held_intrinsics(
      ForModel<HeldIntrinsicsCost>(camera.model, camera.params, pixel));
  const std::unique_ptr<ceres::CostFunction> held_pose(ForModel<HeldPoseCost>(
      camera.model, camera.params, cam_from_world.rotation.normalized().toRotationMatrix(),
      cam_from_world.translation, pixel));
  return std::max({JacobianError(*refined, {pose, point, camera.params}),
                   JacobianError(*held_intrinsics, {pose, point}),
                   JacobianError(*held_pose, {point})});
}

bool RefinePoint(const Reconstruction& rec,
                 const std::vector<std::pair<int, Eigen::Vector2d>>& image_and_pixel,
                 Eigen::Vector3d* point_in_world) {
  ceres::Problem problem;
  for (const auto& [i, pixel] : image_and_pixel) {
    const SfmImage& image = rec.images[static_cast<std::size_t>(i)];
    const geometry::Camera& camera = rec.CameraOf(image);
    problem.AddResidualBlock(
        ForModel<HeldPoseCost>(camera.model, camera.params,
                               image.cam_from_world.rotation.normalized().toRotationMatrix(),
                               image.cam_from_world.translation, pixel),
        nullptr, point_in_world->data());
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
