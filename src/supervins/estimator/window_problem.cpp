#include "supervins/estimator/window_problem.h"

#include <cmath>

#include <ceres/problem.h>
#include <ceres/solver.h>

#include "supervins/estimator/imu_factor.h"
#include "supervins/estimator/reprojection_factors.h"
#include "supervins/estimator/visual_inertial_alignment.h"

namespace supervins {

namespace {

using Eigen::Matrix3d;
using Eigen::Quaterniond;
using Eigen::Vector3d;

enum class VisualKind { kTwoFrameOneCam, kTwoFrameTwoCam, kOneFrameTwoCam, kStereoDisparity };

/// Calls visit(kind, anchor measurement, other measurement, anchor slot, other slot, lambda,
/// cam0 measurement of the other slot) for every reprojection factor of the packed tracks (only
/// those anchored in slot 0 when `only_anchor_zero`); cam1 observations after the anchor frame as
/// `beyond_anchor` says (the last argument is set for kStereoDisparity only).
template <typename Visit>
void forEachVisualFactor(WindowParameters& para, const FeatureManager& features, int num_cameras,
                         StereoResiduals beyond_anchor, bool only_anchor_zero, Visit&& visit) {
  const auto& tracks = features.tracks();
  for (std::size_t f = 0; f < para.lambda_track.size(); ++f) {
    const FeatureTrack& tr = tracks[para.lambda_track[f]];
    const int i = tr.anchorFrame();
    if (only_anchor_zero && i != 0) continue;
    const TrackObservation& a = tr.observations.front();
    double* lambda = &para.lambda[f];
    for (const TrackObservation& o : tr.observations) {
      const int j = o.frame;
      if (j != i) visit(VisualKind::kTwoFrameOneCam, a.left, o.left, i, j, lambda, nullptr);
      if (num_cameras != 2 || !o.has_right) continue;
      if (j == i) {
        visit(VisualKind::kOneFrameTwoCam, a.left, o.right, i, j, lambda, nullptr);
      } else if (beyond_anchor == StereoResiduals::kReprojection) {
        visit(VisualKind::kTwoFrameTwoCam, a.left, o.right, i, j, lambda, nullptr);
      } else if (beyond_anchor == StereoResiduals::kDisparity) {
        visit(VisualKind::kStereoDisparity, a.left, o.right, i, j, lambda, &o.left);
      }
    }
  }
}

/// The rotation that keeps the oldest frame's yaw (the full rotation near pitch +-90 deg, where
/// yaw is ill-defined) from before the solve (`R_before`) to after it (`R_after`).
Matrix3d gaugeCorrection(const Matrix3d& R_before, const Matrix3d& R_after) {
  if (std::abs(R_before(2, 0)) > 0.999 || std::abs(R_after(2, 0)) > 0.999) return R_before * R_after.transpose();
  return yawRotation(yawOf(R_before) - yawOf(R_after));
}

}  // namespace

// ---- WindowParameters ----------------------------------------------------------------------

void WindowParameters::pack(const WindowState& state, const FeatureManager& features, int num_cameras) {
  for (int k = 0; k < state.count(); ++k) {
    const FrameState& s = state.frame(k);
    setPose(pose[k].data(), s.T_world_body.p, s.T_world_body.q);
    Eigen::Map<Eigen::Matrix<double, 9, 1>> sb(speed_bias[k].data());
    sb << s.velocity, s.accel_bias, s.gyro_bias;
  }
  for (int c = 0; c < num_cameras; ++c) setPose(extrinsic[c].data(), state.bodyCamera(c).p, state.bodyCamera(c).q);
  td[0] = state.td();
  lambda.clear();
  lambda_track.clear();
  const auto& tracks = features.tracks();
  for (std::size_t i = 0; i < tracks.size(); ++i) {
    if (!features.usable(tracks[i])) continue;
    lambda.push_back(1.0 / tracks[i].depth);
    lambda_track.push_back(i);
  }
}

void WindowParameters::unpack(WindowState& state, FeatureManager& features, int num_cameras, bool hold_gauge) const {
  Matrix3d correction = Matrix3d::Identity();
  Vector3d origin_after = Vector3d::Zero(), origin_before = state.frame(0).T_world_body.p;
  if (hold_gauge) {
    const Quaterniond q0_after(poseRotation(pose[0].data()));
    correction = gaugeCorrection(state.frame(0).T_world_body.q.toRotationMatrix(), q0_after.toRotationMatrix());
    origin_after = posePosition(pose[0].data());
  }
  for (int k = 0; k < state.count(); ++k) {
    FrameState& s = state.frame(k);
    const Vector3d p = posePosition(pose[k].data());
    const Quaterniond q(poseRotation(pose[k].data()));
    if (hold_gauge) {
      s.T_world_body.q = Quaterniond(correction * q.toRotationMatrix()).normalized();
      s.T_world_body.p = correction * (p - origin_after) + origin_before;
      const Eigen::Map<const Eigen::Matrix<double, 9, 1>> sb(speed_bias[k].data());
      s.velocity = correction * sb.head<3>();
      s.accel_bias = sb.segment<3>(3);
      s.gyro_bias = sb.tail<3>();
    } else {
      s.T_world_body.q = q.normalized();
      s.T_world_body.p = p;
    }
  }
  for (int c = 0; c < num_cameras; ++c) {
    state.bodyCamera(c).p = posePosition(extrinsic[c].data());
    state.bodyCamera(c).q = Quaterniond(poseRotation(extrinsic[c].data())).normalized();
  }
  state.td() = td[0];
  auto& tracks = features.tracks();
  for (std::size_t i = 0; i < lambda.size(); ++i) tracks[lambda_track[i]].depth = 1.0 / lambda[i];
}

double* WindowParameters::shiftedBlock(double* block, int from, int count) {
  for (int k = from + 1; k < count; ++k) {
    if (block == pose[k].data()) return pose[k - 1].data();
    if (block == speed_bias[k].data()) return speed_bias[k - 1].data();
  }
  return block;
}

// ---- WindowProblem: one optimisation -------------------------------------------------------

WindowProblem::WindowProblem(const EstimatorConfig& config)
    : config_(&config),
      gravity_(0.0, 0.0, -config.g_norm),
      sqrt_info_(config.focal_length / config.feature_sigma_px),
      huber_(std::make_unique<ceres::HuberLoss>(config.huber_scale)),
      parameters_(config.window_size + 1) {}

void WindowProblem::reset() {
  prior_ = MarginalizationPrior{};
  extrinsic_open_ = false;
}

void WindowProblem::addStateBlocks(ceres::Problem& problem, const WindowState& state) {
  const EstimatorConfig& config = *config_;
  WindowParameters& para = parameters_;
  for (int k = 0; k < state.count(); ++k) {
    problem.AddParameterBlock(para.pose[k].data(), 7, &pose_manifold_);
    if (config.use_imu) problem.AddParameterBlock(para.speed_bias[k].data(), 9);
  }
  if (!config.use_imu) problem.SetParameterBlockConstant(para.pose[0].data());
  // Extrinsics and td become observable only with motion (VINS: window full, |v| > 0.2 m/s).
  const bool moving = !config.use_imu || state.frame(0).velocity.norm() > 0.2;
  if (config.estimate_extrinsic != ExtrinsicMode::kFixed && state.full() && moving) extrinsic_open_ = true;
  for (int c = 0; c < config.num_cameras; ++c) {
    problem.AddParameterBlock(para.extrinsic[c].data(), 7, &pose_manifold_);
    if (!extrinsic_open_) problem.SetParameterBlockConstant(para.extrinsic[c].data());
  }
  problem.AddParameterBlock(para.td.data(), 1);
  if (!config.estimate_td || !moving) problem.SetParameterBlockConstant(para.td.data());
}

void WindowProblem::addImuFactors(ceres::Problem& problem, const WindowState& state) {
  WindowParameters& para = parameters_;
  // Speed and biases of a slot that no IMU factor or prior touches (both its intervals crossed
  // a gap) have nothing to fix them: held at their prediction.
  const int count = state.count();
  touched_.assign(count, 0);
  for (int j = 1; j < count; ++j) {
    // An interval across an IMU gap (or longer than 10 s) is not a usable pre-integration.
    if (!state.imuFactorUsable(j)) continue;
    problem.AddResidualBlock(new ImuFactor(&state.preintegration(j), gravity_), nullptr, para.pose[j - 1].data(),
                             para.speed_bias[j - 1].data(), para.pose[j].data(), para.speed_bias[j].data());
    touched_[j - 1] = touched_[j] = 1;
  }
  for (int k = 0; k < count; ++k) {
    if (!touched_[k] && !prior_.contains(para.speed_bias[k].data()))
      problem.SetParameterBlockConstant(para.speed_bias[k].data());
  }
}

void WindowProblem::addVisualFactors(ceres::Problem& problem, const FeatureManager& features) {
  WindowParameters& para = parameters_;
  for (double& lambda : para.lambda) problem.AddParameterBlock(&lambda, 1);
  auto* loss = huber_.get();
  forEachVisualFactor(para, features, config_->num_cameras, config_->stereo_beyond_anchor, false,
                      [&](VisualKind kind, const FeatureMeasurement& a, const FeatureMeasurement& b, int i, int j,
                          double* lambda, const FeatureMeasurement* b0) {
                        switch (kind) {
                          case VisualKind::kTwoFrameOneCam:
                            problem.AddResidualBlock(new ReprojectionFactorTwoFrameOneCam(a, b, sqrt_info_), loss,
                                                     para.pose[i].data(), para.pose[j].data(),
                                                     para.extrinsic[0].data(), lambda, para.td.data());
                            break;
                          case VisualKind::kTwoFrameTwoCam:
                            problem.AddResidualBlock(new ReprojectionFactorTwoFrameTwoCam(a, b, sqrt_info_), loss,
                                                     para.pose[i].data(), para.pose[j].data(),
                                                     para.extrinsic[0].data(), para.extrinsic[1].data(), lambda,
                                                     para.td.data());
                            break;
                          case VisualKind::kStereoDisparity:
                            problem.AddResidualBlock(new StereoDisparityFactor(a, *b0, b, sqrt_info_), loss,
                                                     para.pose[i].data(), para.pose[j].data(),
                                                     para.extrinsic[0].data(), para.extrinsic[1].data(), lambda,
                                                     para.td.data());
                            break;
                          case VisualKind::kOneFrameTwoCam:
                            problem.AddResidualBlock(new ReprojectionFactorOneFrameTwoCam(a, b, sqrt_info_), loss,
                                                     para.extrinsic[0].data(), para.extrinsic[1].data(), lambda,
                                                     para.td.data());
                            break;
                        }
                      });
}

int WindowProblem::solve(WindowState& state, FeatureManager& features, bool marginalising_old, int max_iterations,
                         double max_seconds) {
  const EstimatorConfig& config = *config_;
  parameters_.pack(state, features, config.num_cameras);
  ceres::Problem::Options po;
  // The factors are built here from validated state; Ceres' per-block checks cost ~10 % of a solve.
  po.disable_all_safety_checks = true;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  addStateBlocks(problem, state);
  if (!prior_.empty()) problem.AddResidualBlock(new MarginalizationFactor(&prior_), nullptr, prior_.blocks());
  if (config.use_imu) addImuFactors(problem, state);
  addVisualFactors(problem, features);

  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_SCHUR;
  options.trust_region_strategy_type = ceres::DOGLEG;
  options.max_num_iterations = max_iterations > 0 ? max_iterations : config.max_num_iterations;
  // VINS leaves a fifth of the budget for the marginalisation that follows a keyframe.
  options.max_solver_time_in_seconds =
      max_seconds > 0.0 ? max_seconds : config.max_solver_time * (marginalising_old ? 0.8 : 1.0);
  options.num_threads = config.solver_threads;
  options.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  parameters_.unpack(state, features, config.num_cameras, config.use_imu);
  if (config.use_imu) state.repropagateWhereBiasMoved(config.repropagate_accel_bias, config.repropagate_gyro_bias);
  return static_cast<int>(summary.iterations.size());
}

// ---- WindowProblem: the prior --------------------------------------------------------------

void WindowProblem::setBiasPrior(const WindowState& state, const FeatureManager& features) {
  parameters_.pack(state, features, config_->num_cameras);
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(9, 9);
  J.diagonal().segment<3>(3).setConstant(1.0 / config_->init.accel_bias_prior_sigma);
  J.diagonal().segment<3>(6).setConstant(1.0 / config_->init.gyro_bias_prior_sigma);
  prior_ = MarginalizationPrior::fromJacobian({parameters_.speed_bias[0].data()}, {9}, std::move(J));
}

void WindowProblem::addPriorOnBlocksLeaving(const std::vector<const double*>& leaving) {
  std::vector<int> drop;
  for (std::size_t k = 0; k < prior_.blocks().size(); ++k) {
    for (const double* b : leaving) {
      if (prior_.blocks()[k] == b) {
        drop.push_back(static_cast<int>(k));
        break;
      }
    }
  }
  marginalizer_.addFactor(std::make_unique<MarginalizationFactor>(&prior_), nullptr, prior_.blocks(), drop);
}

void WindowProblem::marginaliseOldest(WindowState& state, FeatureManager& features) {
  const EstimatorConfig& config = *config_;
  WindowParameters& para = parameters_;
  para.pack(state, features, config.num_cameras);
  marginalizer_.clear();
  if (!prior_.empty()) addPriorOnBlocksLeaving({para.pose[0].data(), para.speed_bias[0].data()});
  if (config.use_imu && state.count() > 1 && state.imuFactorUsable(1)) {
    marginalizer_.addFactor(
        std::make_unique<ImuFactor>(&state.preintegration(1), gravity_), nullptr,
        {para.pose[0].data(), para.speed_bias[0].data(), para.pose[1].data(), para.speed_bias[1].data()}, {0, 1});
  }
  // Every factor of a track anchored in the leaving frame goes, with its inverse depth.
  const ceres::LossFunction* loss = huber_.get();
  forEachVisualFactor(para, features, config.num_cameras, config.stereo_beyond_anchor, true,
                      [&](VisualKind kind, const FeatureMeasurement& a, const FeatureMeasurement& b, int i, int j,
                          double* lambda, const FeatureMeasurement* b0) {
                        switch (kind) {
                          case VisualKind::kTwoFrameOneCam:
                            marginalizer_.addFactor(
                                std::make_unique<ReprojectionFactorTwoFrameOneCam>(a, b, sqrt_info_), loss,
                                {para.pose[i].data(), para.pose[j].data(), para.extrinsic[0].data(), lambda,
                                 para.td.data()},
                                {0, 3});
                            break;
                          case VisualKind::kTwoFrameTwoCam:
                            marginalizer_.addFactor(
                                std::make_unique<ReprojectionFactorTwoFrameTwoCam>(a, b, sqrt_info_), loss,
                                {para.pose[i].data(), para.pose[j].data(), para.extrinsic[0].data(),
                                 para.extrinsic[1].data(), lambda, para.td.data()},
                                {0, 4});
                            break;
                          case VisualKind::kStereoDisparity:
                            marginalizer_.addFactor(
                                std::make_unique<StereoDisparityFactor>(a, *b0, b, sqrt_info_), loss,
                                {para.pose[i].data(), para.pose[j].data(), para.extrinsic[0].data(),
                                 para.extrinsic[1].data(), lambda, para.td.data()},
                                {0, 4});
                            break;
                          case VisualKind::kOneFrameTwoCam:
                            marginalizer_.addFactor(
                                std::make_unique<ReprojectionFactorOneFrameTwoCam>(a, b, sqrt_info_), loss,
                                {para.extrinsic[0].data(), para.extrinsic[1].data(), lambda, para.td.data()}, {2});
                            break;
                        }
                      });
  marginaliseAtFirstEstimates();
  // Slot k moves to slot k - 1.
  const int count = state.count();
  prior_.remapBlocks([&](double* b) { return para.shiftedBlock(b, 0, count); });
}

void WindowProblem::marginaliseSecondNewest(WindowState& state, FeatureManager& features) {
  WindowParameters& para = parameters_;
  para.pack(state, features, config_->num_cameras);
  if (prior_.empty()) return;
  const int count = state.count();
  const int leaving = count - 2;
  if (prior_.contains(para.pose[leaving].data())) {
    marginalizer_.clear();
    addPriorOnBlocksLeaving({para.pose[leaving].data()});
    marginaliseAtFirstEstimates();
  }
  // The newest slot moves into the leaving one.
  prior_.remapBlocks([&](double* b) { return para.shiftedBlock(b, leaving, count); });
}

/// Runs the marginaliser's factors into the new prior. With `first_estimate_jacobians`, every
/// block the current prior holds is linearised at the prior's linearisation point rather than
/// at its current estimate (first-estimate Jacobians, Dong-Si & Mourikis 2011): the new factors
/// then share the prior's nullspace, and global yaw and position stay unobservable after any
/// number of marginalisations. Relinearising at moving estimates instead (the default, as
/// VINS-Fusion) gives the prior spurious yaw information (docs/benchmarks.md, "Difficult
/// motion (issue 21)").
void WindowProblem::marginaliseAtFirstEstimates() {
  fej_saved_.clear();
  if (config_->first_estimate_jacobians && !prior_.empty()) {
    const auto& blocks = prior_.blocks();
    for (std::size_t k = 0; k < blocks.size(); ++k) {
      Eigen::Map<Eigen::VectorXd> value(blocks[k], prior_.blockSizes()[k]);
      fej_saved_.emplace_back(blocks[k], value);
      value = prior_.linearizationPoint()[k];
    }
  }
  prior_ = marginalizer_.marginalize();
  // Back to the current estimates (the new prior keeps the first estimates as its x0).
  for (auto& [block, value] : fej_saved_) Eigen::Map<Eigen::VectorXd>(block, value.size()) = value;
}

PriorInspection WindowProblem::inspectPrior() const {
  PriorInspection out;
  if (prior_.empty()) return out;
  out.information = prior_.information();
  const auto& blocks = prior_.blocks();
  const WindowParameters& para = parameters_;
  for (std::size_t b = 0; b < blocks.size(); ++b) {
    PriorInspection::Block info;
    info.tangent_offset = prior_.tangentOffset(b);
    info.tangent_size = tangentSizeOf(prior_.blockSizes()[b]);
    info.x0 = prior_.linearizationPoint()[b];
    auto is = [&](PriorInspection::Kind kind, int index, const double* block) {
      if (blocks[b] != block) return;
      info.kind = kind;
      info.index = index;
    };
    for (std::size_t k = 0; k < para.pose.size(); ++k) {
      is(PriorInspection::Kind::kPose, static_cast<int>(k), para.pose[k].data());
      is(PriorInspection::Kind::kSpeedBias, static_cast<int>(k), para.speed_bias[k].data());
    }
    for (int c = 0; c < 2; ++c) is(PriorInspection::Kind::kExtrinsic, c, para.extrinsic[c].data());
    is(PriorInspection::Kind::kTimeOffset, 0, para.td.data());
    out.blocks.push_back(std::move(info));
  }
  return out;
}

}  // namespace supervins
