#include "supervins/estimator/sliding_window_estimator.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <memory>
#include <vector>

#include <ceres/loss_function.h>
#include <ceres/problem.h>
#include <ceres/solver.h>
#include <fmt/format.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "supervins/common/error.h"
#include "supervins/common/so3.h"
#include "supervins/estimator/feature_manager.h"
#include "supervins/estimator/imu_buffer.h"
#include "supervins/estimator/imu_factor.h"
#include "supervins/estimator/marginalization.h"
#include "supervins/estimator/pose_manifold.h"
#include "supervins/estimator/reprojection_factors.h"
#include "supervins/estimator/visual_inertial_alignment.h"
#include "supervins/estimator/window_sfm.h"

namespace supervins {

const char* toString(EstimatorStatus status) {
  switch (status) {
    case EstimatorStatus::kInitialising:
      return "initialising";
    case EstimatorStatus::kTracking:
      return "tracking";
    case EstimatorStatus::kReinitialising:
      return "reinitialising";
  }
  return "unknown";
}

namespace {

using Clock = std::chrono::steady_clock;
using Eigen::Matrix3d;
using Eigen::Quaterniond;
using Eigen::Vector3d;

double millisecondsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

/// A body state with its biases.
struct BodyState {
  TimestampNs t = 0;
  Vector3d P = Vector3d::Zero();
  Quaterniond Q = Quaterniond::Identity();
  Vector3d V = Vector3d::Zero();
  Vector3d Ba = Vector3d::Zero();
  Vector3d Bg = Vector3d::Zero();
};

/// Propagates a state over one pre-integrated interval, correcting the deltas to the state's biases.
void propagate(BodyState& s, const ImuPreintegration& pre, const Vector3d& gravity) {
  const ImuPreintegration::Delta d = pre.corrected(s.Ba, s.Bg);
  const double T = pre.sumDt();
  s.P = s.P + s.V * T + 0.5 * gravity * T * T + s.Q * d.p;
  s.V = s.V + gravity * T + s.Q * d.v;
  s.Q = (s.Q * d.q).normalized();
}

Matrix3d yawRotation(double yaw) {
  return Eigen::AngleAxisd(yaw, Vector3d::UnitZ()).toRotationMatrix();
}

}  // namespace

struct SlidingWindowEstimator::Impl {
  enum class Stage { kInitialising, kTracking };

  explicit Impl(const EstimatorConfig& c) : config(c), features(config) {
    capacity = config.window_size + 1;
    gravity = Vector3d(0.0, 0.0, -config.g_norm);
    t.assign(capacity, 0);
    P.assign(capacity, Vector3d::Zero());
    Q.assign(capacity, Quaterniond::Identity());
    V.assign(capacity, Vector3d::Zero());
    Ba.assign(capacity, Vector3d::Zero());
    Bg.assign(capacity, Vector3d::Zero());
    for (int k = 0; k < capacity; ++k) pre.push_back(std::make_unique<ImuPreintegration>());
    imu_ok.assign(capacity, 1);
    para_pose.resize(capacity);
    para_speed_bias.resize(capacity);
    for (int c2 = 0; c2 < 2; ++c2) {
      t_bc[c2] = config.T_body_cam[c2].translation();
      q_bc[c2] = Quaterniond(config.T_body_cam[c2].linear()).normalized();
    }
    td = config.td;
    huber = std::make_unique<ceres::HuberLoss>(config.huber_scale);
    sqrt_info = config.focal_length / config.feature_sigma_px;
  }

  // ---- configuration and fixed objects ----
  EstimatorConfig config;
  int capacity = 0;
  Vector3d gravity;
  double sqrt_info = 1.0;
  PoseManifold pose_manifold;
  std::unique_ptr<ceres::HuberLoss> huber;

  // ---- the window (slots 0 .. count-1) ----
  int count = 0;
  std::vector<TimestampNs> t;
  std::vector<Vector3d> P;
  std::vector<Quaterniond> Q;
  std::vector<Vector3d> V, Ba, Bg;
  /// pre[k]: the interval from the frame before slot k to slot k (pre[0] is the interval that
  /// led to the oldest frame and is not used by the window).
  std::vector<std::unique_ptr<ImuPreintegration>> pre;
  /// imu_ok[k]: pre[k] integrates real samples; false when the interval crosses an IMU gap
  /// (bridged: no IMU factor between slots k - 1 and k).
  std::vector<char> imu_ok;
  FeatureManager features;
  std::array<Vector3d, 2> t_bc;
  std::array<Quaterniond, 2> q_bc;
  double td = 0.0;
  bool extrinsic_open = false;

  // ---- optimisation storage ----
  std::vector<std::array<double, 7>> para_pose;
  std::vector<std::array<double, 9>> para_speed_bias;
  std::array<std::array<double, 7>, 2> para_ex{};
  std::array<double, 1> para_td{};
  std::vector<double> para_lambda;
  std::vector<std::size_t> lambda_track;  // para_lambda[i] belongs to features.tracks()[lambda_track[i]]
  MarginalizationPrior prior;
  Marginalizer marginalizer;
  std::vector<std::pair<double*, Eigen::VectorXd>> fej_saved;  // current values while linearising at x0
  int last_iterations = 0;

  // ---- IMU stream ----
  ImuBuffer imu;
  bool have_previous_frame = false;
  TimestampNs previous_frame_t = 0;
  TimestampNs previous_imu_t = 0;
  ImuSample previous_reading;
  // Screening of the incoming samples (addImu).
  bool have_imu_sample = false;
  TimestampNs first_imu_t = 0, last_imu_t = 0;
  std::vector<TimestampNs> first_intervals;  // the stream's first sample spacings: its nominal period
  TimestampNs gap_threshold = fromSeconds(0.05);
  EstimatorFaultCounts faults;
  bool previous_interval_in_gap = false;

  // ---- status ----
  Stage stage = Stage::kInitialising;
  bool ever_initialised = false;
  bool reinitialising = false;
  TimestampNs failure_t = 0;
  BodyState dead_reckoning;  // last good state propagated by the IMU while re-initialising
  BodyState last_output;
  bool have_last_output = false;
  Vector3d initial_ba = Vector3d::Zero(), initial_bg = Vector3d::Zero();
  TimestampNs last_init_try = 0;
  bool tried_init = false;
  int frames_without_tracks = 0;
  TimestampNs no_tracks_since = 0;  // the first frame of the current run of frames without tracks
  std::string event;

  // Scratch buffers reused across frames.
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> corr;
  std::vector<SfmTrack> sfm_tracks;
  std::vector<char> touched;

  WindowGeometry geometry() const {
    WindowGeometry g;
    g.P = P.data();
    g.Q = Q.data();
    for (int c = 0; c < 2; ++c) {
      g.t_bc[c] = t_bc[c];
      g.R_bc[c] = q_bc[c].toRotationMatrix();
    }
    return g;
  }

  void resetWindow() {
    count = 0;
    std::fill(imu_ok.begin(), imu_ok.end(), 1);
    features.clear();
    prior = MarginalizationPrior{};
    stage = Stage::kInitialising;
    frames_without_tracks = 0;
    tried_init = false;
    extrinsic_open = false;
  }

  void resetAll() {
    resetWindow();
    imu.clear();
    have_imu_sample = false;
    first_intervals.clear();
    gap_threshold = fromSeconds(0.05);
    have_previous_frame = false;
    ever_initialised = false;
    reinitialising = false;
    have_last_output = false;
    initial_ba.setZero();
    initial_bg.setZero();
    for (int c = 0; c < 2; ++c) {
      t_bc[c] = config.T_body_cam[c].translation();
      q_bc[c] = Quaterniond(config.T_body_cam[c].linear()).normalized();
    }
    td = config.td;
  }

  // ---- IMU screening -------------------------------------------------------------------

  /// Drops what no working IMU produces (and counts it); the hole a dropped sample leaves is
  /// handled like any gap in the stream.
  void screenImu(const ImuSample& s) {
    if (!s.accel.allFinite() || !s.gyro.allFinite()) {
      ++faults.imu_non_finite;
      return;
    }
    if (s.accel.cwiseAbs().maxCoeff() > config.imu_faults.accel_range ||
        s.gyro.cwiseAbs().maxCoeff() > config.imu_faults.gyro_range) {
      ++faults.imu_out_of_range;
      return;
    }
    if (have_imu_sample && s.t <= last_imu_t) {
      ++faults.imu_out_of_order;
      return;
    }
    if (have_imu_sample && first_intervals.size() < 32) {
      first_intervals.push_back(s.t - last_imu_t);
      std::vector<TimestampNs> sorted = first_intervals;
      std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
      gap_threshold = static_cast<TimestampNs>(config.imu_faults.max_gap_periods *
                                                static_cast<double>(sorted[sorted.size() / 2]));
    }
    if (!have_imu_sample) first_imu_t = s.t;
    have_imu_sample = true;
    last_imu_t = s.t;
    imu.add(s);
  }

  bool plausible(const BodyState& s) const {
    constexpr double kFarthest = 1e6;  // [m] no odometry run leaves a 1000 km radius
    return s.P.allFinite() && s.Q.coeffs().allFinite() && s.V.allFinite() && s.P.norm() < kFarthest &&
           s.V.norm() <= config.failure.max_speed;
  }

  // ---- state <-> parameter blocks -------------------------------------------------------

  void statesToParameters() {
    for (int k = 0; k < count; ++k) {
      setPose(para_pose[k].data(), P[k], Q[k]);
      Eigen::Map<Eigen::Matrix<double, 9, 1>> sb(para_speed_bias[k].data());
      sb << V[k], Ba[k], Bg[k];
    }
    for (int c = 0; c < config.num_cameras; ++c) setPose(para_ex[c].data(), t_bc[c], q_bc[c]);
    para_td[0] = td;
    para_lambda.clear();
    lambda_track.clear();
    const auto& tracks = features.tracks();
    for (std::size_t i = 0; i < tracks.size(); ++i) {
      if (!features.usable(tracks[i])) continue;
      para_lambda.push_back(1.0 / tracks[i].depth);
      lambda_track.push_back(i);
    }
  }

  void parametersToStates() {
    // The IMU makes yaw and position unobservable: keep the oldest frame's yaw and position
    // where they were before the solve (VINS-Fusion's double2vector), so the window does not
    // drift through the null space.
    Matrix3d correction = Matrix3d::Identity();
    Vector3d origin_after = Vector3d::Zero(), origin_before = P[0];
    if (config.use_imu) {
      const Quaterniond q0_after(poseRotation(para_pose[0].data()));
      const Matrix3d R_before = Q[0].toRotationMatrix(), R_after = q0_after.toRotationMatrix();
      // Near pitch +-90 deg the yaw is ill-defined: use the full rotation difference instead.
      if (std::abs(R_before(2, 0)) > 0.999 || std::abs(R_after(2, 0)) > 0.999) {
        correction = R_before * R_after.transpose();
      } else {
        correction = yawRotation(yawOf(R_before) - yawOf(R_after));
      }
      origin_after = posePosition(para_pose[0].data());
    }
    for (int k = 0; k < count; ++k) {
      const Vector3d p = posePosition(para_pose[k].data());
      const Quaterniond q(poseRotation(para_pose[k].data()));
      if (config.use_imu) {
        Q[k] = Quaterniond(correction * q.toRotationMatrix()).normalized();
        P[k] = correction * (p - origin_after) + origin_before;
        const Eigen::Map<const Eigen::Matrix<double, 9, 1>> sb(para_speed_bias[k].data());
        V[k] = correction * sb.head<3>();
        Ba[k] = sb.segment<3>(3);
        Bg[k] = sb.tail<3>();
      } else {
        Q[k] = q.normalized();
        P[k] = p;
      }
    }
    for (int c = 0; c < config.num_cameras; ++c) {
      t_bc[c] = posePosition(para_ex[c].data());
      q_bc[c] = Quaterniond(poseRotation(para_ex[c].data())).normalized();
    }
    td = para_td[0];
    auto& tracks = features.tracks();
    for (std::size_t i = 0; i < para_lambda.size(); ++i) tracks[lambda_track[i]].depth = 1.0 / para_lambda[i];
  }

  // ---- the window problem --------------------------------------------------------------

  enum class VisualKind { kTwoFrameOneCam, kTwoFrameTwoCam, kOneFrameTwoCam };

  /// Calls visit(kind, anchor measurement, other measurement, anchor slot, other slot, lambda)
  /// for every reprojection factor of the usable tracks (only those anchored in slot 0 when
  /// `only_anchor_zero`).
  template <typename Visit>
  void forEachVisualFactor(bool only_anchor_zero, Visit&& visit) {
    const auto& tracks = features.tracks();
    for (std::size_t f = 0; f < lambda_track.size(); ++f) {
      const FeatureTrack& tr = tracks[lambda_track[f]];
      const int i = tr.anchorFrame();
      if (only_anchor_zero && i != 0) continue;
      const TrackObservation& a = tr.observations.front();
      double* lambda = &para_lambda[f];
      for (const TrackObservation& o : tr.observations) {
        const int j = o.frame;
        if (j != i) visit(VisualKind::kTwoFrameOneCam, a.left, o.left, i, j, lambda);
        if (config.num_cameras == 2 && o.has_right) {
          visit(j != i ? VisualKind::kTwoFrameTwoCam : VisualKind::kOneFrameTwoCam, a.left, o.right, i, j, lambda);
        }
      }
    }
  }

  /// Solves the window; returns the solve time [ms].
  double optimise(bool marginalising_old, int max_iterations = -1, double max_seconds = -1.0) {
    const auto start = Clock::now();
    statesToParameters();
    ceres::Problem::Options po;
    // The factors are built here from validated state; Ceres' per-block checks cost ~10 % of a solve.
    po.disable_all_safety_checks = true;
    po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(po);
    for (int k = 0; k < count; ++k) {
      problem.AddParameterBlock(para_pose[k].data(), 7, &pose_manifold);
      if (config.use_imu) problem.AddParameterBlock(para_speed_bias[k].data(), 9);
    }
    if (!config.use_imu) problem.SetParameterBlockConstant(para_pose[0].data());
    // Extrinsics and td become observable only with motion (VINS: window full, |v| > 0.2 m/s).
    const bool moving = !config.use_imu || V[0].norm() > 0.2;
    if (config.estimate_extrinsic != ExtrinsicMode::kFixed && count == capacity && moving) extrinsic_open = true;
    for (int c = 0; c < config.num_cameras; ++c) {
      problem.AddParameterBlock(para_ex[c].data(), 7, &pose_manifold);
      if (!extrinsic_open) problem.SetParameterBlockConstant(para_ex[c].data());
    }
    problem.AddParameterBlock(para_td.data(), 1);
    if (!config.estimate_td || !moving) problem.SetParameterBlockConstant(para_td.data());

    if (!prior.empty()) problem.AddResidualBlock(new MarginalizationFactor(&prior), nullptr, prior.blocks());
    if (config.use_imu) {
      // Speed and biases of a slot that no IMU factor or prior touches (both its intervals
      // crossed a gap) have nothing to fix them: held at their prediction.
      touched.assign(count, 0);
      for (int j = 1; j < count; ++j) {
        // An interval across an IMU gap (or longer than 10 s) is not a usable pre-integration.
        if (!imu_ok[j] || pre[j]->sumDt() > 10.0) continue;
        problem.AddResidualBlock(new ImuFactor(pre[j].get(), gravity), nullptr, para_pose[j - 1].data(),
                                 para_speed_bias[j - 1].data(), para_pose[j].data(), para_speed_bias[j].data());
        touched[j - 1] = touched[j] = 1;
      }
      for (int k = 0; k < count; ++k) {
        if (!touched[k] && !prior.contains(para_speed_bias[k].data()))
          problem.SetParameterBlockConstant(para_speed_bias[k].data());
      }
    }
    for (double& lambda : para_lambda) problem.AddParameterBlock(&lambda, 1);
    forEachVisualFactor(false, [&](VisualKind kind, const FeatureMeasurement& a, const FeatureMeasurement& b, int i,
                                   int j, double* lambda) {
      switch (kind) {
        case VisualKind::kTwoFrameOneCam:
          problem.AddResidualBlock(new ReprojectionFactorTwoFrameOneCam(a, b, sqrt_info), huber.get(),
                                   para_pose[i].data(), para_pose[j].data(), para_ex[0].data(), lambda, para_td.data());
          break;
        case VisualKind::kTwoFrameTwoCam:
          problem.AddResidualBlock(new ReprojectionFactorTwoFrameTwoCam(a, b, sqrt_info), huber.get(),
                                   para_pose[i].data(), para_pose[j].data(), para_ex[0].data(), para_ex[1].data(),
                                   lambda, para_td.data());
          break;
        case VisualKind::kOneFrameTwoCam:
          problem.AddResidualBlock(new ReprojectionFactorOneFrameTwoCam(a, b, sqrt_info), huber.get(),
                                   para_ex[0].data(), para_ex[1].data(), lambda, para_td.data());
          break;
      }
    });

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
    last_iterations = static_cast<int>(summary.iterations.size());
    parametersToStates();
    repropagateWhereBiasMoved();
    return millisecondsSince(start);
  }

  void repropagateWhereBiasMoved() {
    if (!config.use_imu) return;
    for (int j = 1; j < count; ++j) {
      ImuPreintegration& p = *pre[j];
      if ((Ba[j - 1] - p.linearizedAccelBias()).norm() > config.repropagate_accel_bias ||
          (Bg[j - 1] - p.linearizedGyroBias()).norm() > config.repropagate_gyro_bias) {
        p.repropagate(Ba[j - 1], Bg[j - 1]);
      }
    }
  }

  /// Marginalises the oldest frame (keyframe case) or the second newest (its visual
  /// measurements are dropped; only the prior is re-marginalised if it touches that frame).
  double marginalise(bool old) {
    const auto start = Clock::now();
    statesToParameters();
    if (old) {
      marginalizer.clear();
      if (!prior.empty()) {
        std::vector<int> drop;
        for (std::size_t k = 0; k < prior.blocks().size(); ++k) {
          const double* b = prior.blocks()[k];
          if (b == para_pose[0].data() || b == para_speed_bias[0].data()) drop.push_back(static_cast<int>(k));
        }
        marginalizer.addFactor(std::make_unique<MarginalizationFactor>(&prior), nullptr, prior.blocks(), drop);
      }
      if (config.use_imu && count > 1 && imu_ok[1] && pre[1]->sumDt() <= 10.0) {
        marginalizer.addFactor(
            std::make_unique<ImuFactor>(pre[1].get(), gravity), nullptr,
            {para_pose[0].data(), para_speed_bias[0].data(), para_pose[1].data(), para_speed_bias[1].data()}, {0, 1});
      }
      // Every factor of a track anchored in the leaving frame goes, with its inverse depth.
      forEachVisualFactor(true, [&](VisualKind kind, const FeatureMeasurement& a, const FeatureMeasurement& b, int i,
                                    int j, double* lambda) {
        const ceres::LossFunction* loss = huber.get();
        switch (kind) {
          case VisualKind::kTwoFrameOneCam:
            marginalizer.addFactor(
                std::make_unique<ReprojectionFactorTwoFrameOneCam>(a, b, sqrt_info), loss,
                {para_pose[i].data(), para_pose[j].data(), para_ex[0].data(), lambda, para_td.data()}, {0, 3});
            break;
          case VisualKind::kTwoFrameTwoCam:
            marginalizer.addFactor(std::make_unique<ReprojectionFactorTwoFrameTwoCam>(a, b, sqrt_info), loss,
                                   {para_pose[i].data(), para_pose[j].data(), para_ex[0].data(), para_ex[1].data(),
                                    lambda, para_td.data()},
                                   {0, 4});
            break;
          case VisualKind::kOneFrameTwoCam:
            marginalizer.addFactor(std::make_unique<ReprojectionFactorOneFrameTwoCam>(a, b, sqrt_info), loss,
                                   {para_ex[0].data(), para_ex[1].data(), lambda, para_td.data()}, {2});
            break;
        }
      });
      marginaliseAtFirstEstimates();
      // Slot k moves to slot k - 1.
      prior.remapBlocks([&](double* b) { return shiftedBlock(b, 0); });
    } else if (!prior.empty()) {
      const int leaving = count - 2;
      if (prior.contains(para_pose[leaving].data())) {
        marginalizer.clear();
        std::vector<int> drop;
        for (std::size_t k = 0; k < prior.blocks().size(); ++k) {
          if (prior.blocks()[k] == para_pose[leaving].data()) drop.push_back(static_cast<int>(k));
        }
        marginalizer.addFactor(std::make_unique<MarginalizationFactor>(&prior), nullptr, prior.blocks(), drop);
        marginaliseAtFirstEstimates();
      }
      // The newest slot moves into the leaving one.
      prior.remapBlocks([&](double* b) { return shiftedBlock(b, leaving); });
    }
    return millisecondsSince(start);
  }

  /// Runs the marginaliser's factors into the new prior. With `first_estimate_jacobians`, every
  /// block the current prior holds is linearised at the prior's linearisation point rather than
  /// at its current estimate (first-estimate Jacobians, Dong-Si & Mourikis 2011): the new factors
  /// then share the prior's nullspace, and global yaw and position stay unobservable after any
  /// number of marginalisations. Relinearising at moving estimates instead (the default, as
  /// VINS-Fusion) gives the prior spurious yaw information (docs/benchmarks.md, "Difficult
  /// motion (issue 21)").
  void marginaliseAtFirstEstimates() {
    fej_saved.clear();
    if (config.first_estimate_jacobians && !prior.empty()) {
      const auto& blocks = prior.blocks();
      for (std::size_t k = 0; k < blocks.size(); ++k) {
        Eigen::Map<Eigen::VectorXd> value(blocks[k], prior.blockSizes()[k]);
        fej_saved.emplace_back(blocks[k], value);
        value = prior.linearizationPoint()[k];
      }
    }
    prior = marginalizer.marginalize();
    // Back to the current estimates (the new prior keeps the first estimates as its x0).
    for (auto& [block, value] : fej_saved) Eigen::Map<Eigen::VectorXd>(block, value.size()) = value;
  }

  /// Where a block of slot k > from lands after the slots above `from` move down by one.
  double* shiftedBlock(double* b, int from) {
    for (int k = from + 1; k < count; ++k) {
      if (b == para_pose[k].data()) return para_pose[k - 1].data();
      if (b == para_speed_bias[k].data()) return para_speed_bias[k - 1].data();
    }
    return b;
  }

  // ---- sliding ---------------------------------------------------------------------------

  void slide(bool old) {
    if (old) {
      const WindowGeometry g = geometry();
      features.removeOldest(stage == Stage::kTracking ? &g : nullptr);
      for (int k = 0; k + 1 < count; ++k) {
        t[k] = t[k + 1];
        P[k] = P[k + 1];
        Q[k] = Q[k + 1];
        V[k] = V[k + 1];
        Ba[k] = Ba[k + 1];
        Bg[k] = Bg[k + 1];
        std::swap(pre[k], pre[k + 1]);
        imu_ok[k] = imu_ok[k + 1];
      }
    } else {
      const int newest = count - 1;
      features.removeSecondNewest(newest, geometry());
      pre[newest - 1]->append(*pre[newest]);
      imu_ok[newest - 1] = imu_ok[newest - 1] && imu_ok[newest];
      t[newest - 1] = t[newest];
      P[newest - 1] = P[newest];
      Q[newest - 1] = Q[newest];
      V[newest - 1] = V[newest];
      Ba[newest - 1] = Ba[newest];
      Bg[newest - 1] = Bg[newest];
    }
    --count;
  }

  // ---- initialisation --------------------------------------------------------------------

  /// Orientation from the mean accelerometer reading (gravity), yaw zero.
  Quaterniond gravityAlignedOrientation(TimestampNs t_imu) const {
    Vector3d mean;
    if (!imu.meanAccel(t_imu, kNsPerSecond, mean) || mean.norm() < 1e-6) return Quaterniond::Identity();
    // The accelerometer measures -gravity in the body frame when at rest: R * mean = (0, 0, g).
    Matrix3d R = Quaterniond::FromTwoVectors(mean.normalized(), Vector3d::UnitZ()).toRotationMatrix();
    R = yawRotation(-yawOf(R)) * R;
    return Quaterniond(R).normalized();
  }

  /// PnP of slot k against the triangulated landmarks (initial guess: the current state).
  bool poseByPnP(int k) {
    std::vector<cv::Point3d> object;
    std::vector<cv::Point2d> image;
    const WindowGeometry g = geometry();
    for (const FeatureTrack& tr : features.tracks()) {
      if (!tr.triangulated || tr.anchorFrame() >= k) continue;
      const TrackObservation* o = tr.in(k);
      if (o == nullptr) continue;
      const Vector3d p = features.landmark(tr, g);
      object.emplace_back(p.x(), p.y(), p.z());
      image.emplace_back(o->left.xy.x(), o->left.xy.y());
    }
    if (object.size() < 6) return false;
    const Matrix3d R_wc = Q[k].toRotationMatrix() * q_bc[0].toRotationMatrix();
    const Vector3d p_wc = P[k] + Q[k] * t_bc[0];
    const Matrix3d R_cw = R_wc.transpose();
    const Vector3d t_cw = -R_cw * p_wc;
    cv::Mat R_cv, rvec, tvec;
    cv::eigen2cv(R_cw, R_cv);
    cv::Rodrigues(R_cv, rvec);
    cv::eigen2cv(t_cw, tvec);
    if (!cv::solvePnP(object, image, cv::Mat::eye(3, 3, CV_64F), cv::Mat(), rvec, tvec, true, cv::SOLVEPNP_ITERATIVE)) {
      return false;
    }
    cv::Rodrigues(rvec, R_cv);
    Matrix3d R_new;
    Vector3d t_new;
    cv::cv2eigen(R_cv, R_new);
    cv::cv2eigen(tvec, t_new);
    if (!R_new.allFinite() || !t_new.allFinite()) return false;
    const Matrix3d R_wc_new = R_new.transpose();
    const Vector3d p_wc_new = -R_new.transpose() * t_new;
    const Matrix3d R_wb = R_wc_new * q_bc[0].toRotationMatrix().transpose();
    Q[k] = Quaterniond(R_wb).normalized();
    P[k] = p_wc_new - R_wb * t_bc[0];
    return true;
  }

  /// Gyro bias from the window's frame rotations (after SfM or PnP); re-propagates.
  void estimateGyroBias() {
    std::vector<AlignmentFrame> frames(count);
    for (int k = 0; k < count; ++k) {
      frames[k].R_c0_body = Q[k].toRotationMatrix();
      frames[k].preintegration = pre[k].get();
    }
    const Vector3d bg = solveGyroscopeBias(frames, Bg[0]);
    for (int k = 0; k < count; ++k) Bg[k] = bg;
  }

  /// Whether the window's mean accelerations (per interval) vary by at least `min_std` [m/s^2];
  /// 0 always passes.
  bool excitedEnough(double min_std, std::string& why) const {
    if (!(min_std > 0.0) || !config.use_imu || count < 3) return true;
    Vector3d mean = Vector3d::Zero();
    for (int k = 1; k < count; ++k) mean += pre[k]->delta().v / pre[k]->sumDt();
    mean /= (count - 1);
    double var = 0.0;
    for (int k = 1; k < count; ++k) var += (pre[k]->delta().v / pre[k]->sumDt() - mean).squaredNorm();
    const double sd = std::sqrt(var / (count - 1));
    if (sd >= min_std) return true;
    why = fmt::format("too little excitation (accelerometer std {:.3f} < {:.3f} m/s^2)", sd, min_std);
    return false;
  }

  /// Stereo(-inertial) initialisation once the window is full: poses came from PnP. Needs every
  /// frame of the window to see enough triangulated landmarks: a frame without them (right after
  /// a blackout, say) has only an IMU-propagated guess for its pose, which spoils the gyro bias
  /// and the PnP velocities below, and the first solves then move the whole window (measured: an
  /// 8 cm jump in the output one frame after a re-initialisation whose window held 9 such frames).
  bool initialiseStereo(std::string& why) {
    if (!excitedEnough(config.init.min_accel_std_stereo, why)) return false;
    for (int k = 0; k < count; ++k) {
      const int seen = features.trackedLandmarksIn(k);
      if (seen < config.init.min_correspondences) {
        why = fmt::format("only {} triangulated landmarks in window frame {} of {} (need {})", seen, k, count,
                          config.init.min_correspondences);
        return false;
      }
    }
    if (config.use_imu) {
      estimateGyroBias();
      // Velocities from the PnP positions (central differences), a far better start than the
      // zero velocity VINS-Fusion leaves to the optimiser.
      for (int k = 0; k < count; ++k) {
        const int a = std::max(k - 1, 0), b = std::min(k + 1, count - 1);
        const double dt = toSeconds(t[b] - t[a]);
        if (dt > 0.0) V[k] = (P[b] - P[a]) / dt;
      }
    }
    event = fmt::format("initialised: stereo{} over {} frames, {} landmarks", config.use_imu ? "-inertial" : "", count,
                        countUsable());
    return true;
  }

  int countUsable() const {
    int n = 0;
    for (const FeatureTrack& tr : features.tracks()) n += features.usable(tr) ? 1 : 0;
    return n;
  }

  /// Monocular-inertial initialisation: SfM on the window, then gyro bias, velocities, gravity
  /// and scale. On success the window states are metric and gravity aligned.
  bool initialiseMonocular(std::string& why) {
    const int newest = count - 1;
    if (!excitedEnough(config.init.min_accel_std, why)) return false;
    // A reference frame with enough shared features and parallax to the newest.
    SfmOptions sfm_options;
    sfm_options.ransac_threshold = config.init.relative_pose_threshold_px / config.focal_length;
    sfm_options.min_inliers = config.init.min_relative_pose_inliers;
    sfm_options.max_ba_seconds = config.init.sfm_ba_seconds;
    int reference = -1;
    Matrix3d R_rel;
    Vector3d t_rel;
    double best_parallax = 0.0;
    for (int l = 0; l < newest; ++l) {
      features.correspondences(l, newest, corr);
      if (static_cast<int>(corr.size()) < config.init.min_correspondences) continue;
      double parallax = 0.0;
      for (const auto& [a, b] : corr) parallax += (a - b).norm();
      parallax = parallax / static_cast<double>(corr.size()) * config.focal_length;
      best_parallax = std::max(best_parallax, parallax);
      if (parallax < config.init.min_parallax_px) continue;
      if (relativePoseFivePoint(corr, sfm_options, R_rel, t_rel)) {
        reference = l;
        break;
      }
    }
    if (reference < 0) {
      why = fmt::format("not enough parallax for monocular SfM yet (best {:.1f} px, need {:.1f})", best_parallax,
                        config.init.min_parallax_px);
      return false;
    }
    sfm_tracks.clear();
    for (const FeatureTrack& tr : features.tracks()) {
      if (tr.observations.size() < 2) continue;
      SfmTrack s;
      for (const TrackObservation& o : tr.observations) s.observations.emplace_back(o.frame, o.left.xy);
      sfm_tracks.push_back(std::move(s));
    }
    const SfmResult sfm = reconstructWindow(count, reference, R_rel, t_rel, sfm_tracks, sfm_options);
    if (!sfm.ok) {
      why = sfm.failure;
      return false;
    }
    const Matrix3d R_bc = q_bc[0].toRotationMatrix();
    std::vector<AlignmentFrame> frames(count);
    for (int k = 0; k < count; ++k) {
      frames[k].R_c0_body = sfm.R_ref_cam[k] * R_bc.transpose();
      frames[k].p_c0_cam = sfm.p_ref_cam[k];
      frames[k].preintegration = pre[k].get();
    }
    // Save the pre-integrations' biases: a failed alignment must leave them as they were.
    const Vector3d bg_before = Bg[0];
    const Vector3d bg = solveGyroscopeBias(frames, bg_before);
    AlignmentOptions align_options{config.g_norm, config.init.max_gravity_norm_error, config.init.max_scale};
    const AlignmentResult aligned = alignVisualInertial(frames, t_bc[0], align_options);
    if (!aligned.ok) {
      for (int k = 1; k < count; ++k) pre[k]->repropagate(pre[k]->linearizedAccelBias(), bg_before);
      why = aligned.failure;
      return false;
    }
    // Metric, gravity-aligned states with the oldest frame at the origin and zero yaw.
    Matrix3d R0 = rotationGravityToWorld(aligned.gravity_c0);
    R0 = yawRotation(-yawOf(R0 * frames[0].R_c0_body)) * R0;
    const double s = aligned.scale;
    const Vector3d origin = s * frames[0].p_c0_cam - frames[0].R_c0_body * t_bc[0];
    for (int k = 0; k < count; ++k) {
      const Matrix3d& R = frames[k].R_c0_body;
      P[k] = R0 * (s * frames[k].p_c0_cam - R * t_bc[0] - origin);
      Q[k] = Quaterniond(R0 * R).normalized();
      V[k] = R0 * (R * aligned.velocity_body[k]);
      Bg[k] = bg;
      Ba[k].setZero();
    }
    for (FeatureTrack& tr : features.tracks()) {
      tr.triangulated = false;
      tr.depth = -1.0;
    }
    features.triangulate(geometry());
    event = fmt::format(
        "initialised: monocular SfM (reference frame {} of {}, {} points) + visual-inertial alignment, scale {:.3f}",
        reference, count, countUsable(), s);
    return true;
  }

  /// The initial prior: the oldest frame's biases around their current estimates.
  void setBiasPrior() {
    statesToParameters();
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(9, 9);
    J.diagonal().segment<3>(3).setConstant(1.0 / config.init.accel_bias_prior_sigma);
    J.diagonal().segment<3>(6).setConstant(1.0 / config.init.gyro_bias_prior_sigma);
    prior = MarginalizationPrior::fromJacobian({para_speed_bias[0].data()}, {9}, std::move(J));
  }

  /// Applies a yaw rotation + translation so that slot k coincides with `target` (re-anchoring
  /// after a re-initialisation; gravity alignment is untouched).
  void anchorTo(int k, const BodyState& target) {
    const Matrix3d R = yawRotation(yawOf(target.Q.toRotationMatrix()) - yawOf(Q[k].toRotationMatrix()));
    const Vector3d offset = target.P - R * P[k];
    for (int i = 0; i < count; ++i) {
      P[i] = R * P[i] + offset;
      Q[i] = Quaterniond(R * Q[i].toRotationMatrix()).normalized();
      V[i] = R * V[i];
    }
  }

  // ---- failure ---------------------------------------------------------------------------

  std::string detectFailure(int k) {
    const auto& f = config.failure;
    const int tracked = features.trackedLandmarksIn(k);
    if (tracked >= f.min_tracked_features) {
      frames_without_tracks = 0;
    } else if (frames_without_tracks++ == 0) {
      no_tracks_since = t[k];
    }
    // With the IMU the window's states ride through a visual outage on the IMU factors alone
    // for up to max_seconds_without_tracks; without it nothing carries them.
    const bool too_long = config.use_imu
                              ? frames_without_tracks > 0 && toSeconds(t[k] - no_tracks_since) > f.max_seconds_without_tracks
                              : frames_without_tracks > f.max_frames_without_tracks;
    if (too_long) {
      return fmt::format("only {} tracked landmarks for {} frames, {:.2f} s (need {})", tracked,
                         frames_without_tracks, toSeconds(t[k] - no_tracks_since), f.min_tracked_features);
    }
    if (config.use_imu) {
      if (Ba[k].norm() > f.max_accel_bias) {
        return fmt::format("accelerometer bias {:.2f} m/s^2 > {:.2f}", Ba[k].norm(), f.max_accel_bias);
      }
      if (Bg[k].norm() > f.max_gyro_bias) {
        return fmt::format("gyroscope bias {:.2f} rad/s > {:.2f}", Bg[k].norm(), f.max_gyro_bias);
      }
    }
    if (!P[k].allFinite() || !Q[k].coeffs().allFinite() || !V[k].allFinite()) return "non-finite state";
    if (config.use_imu && V[k].norm() > f.max_speed) {
      return fmt::format("speed {:.1f} m/s > failure.max_speed {:.1f}", V[k].norm(), f.max_speed);
    }
    if (have_last_output) {
      const double jump = (P[k] - last_output.P).norm();
      if (jump > f.max_translation_jump) {
        return fmt::format("position jumped {:.2f} m in one frame (> {:.2f})", jump, f.max_translation_jump);
      }
      const double dz = std::abs(P[k].z() - last_output.P.z());
      if (dz > f.max_vertical_jump) {
        return fmt::format("height jumped {:.2f} m in one frame (> {:.2f})", dz, f.max_vertical_jump);
      }
      const double angle = so3::angleBetween(Q[k], last_output.Q) * 180.0 / M_PI;
      if (angle > f.max_rotation_jump_deg) {
        return fmt::format("orientation jumped {:.1f} deg in one frame (> {:.1f})", angle, f.max_rotation_jump_deg);
      }
    }
    return {};
  }

  /// `interval`: the pre-integration from the last output to now, or nullptr when there is
  /// none (an IMU gap): the last good state is then carried at constant velocity.
  void enterFailure(const std::string& reason, TimestampNs now, const ImuPreintegration* interval) {
    if (have_last_output) {
      dead_reckoning = last_output;
      if (config.use_imu && interval != nullptr) {
        propagate(dead_reckoning, *interval, gravity);
      } else {
        dead_reckoning.P += dead_reckoning.V * toSeconds(now - last_output.t);
      }
    } else if (count > 0) {
      const int k = count - 1;
      dead_reckoning = BodyState{now, P[k], Q[k], V[k], Ba[k], Bg[k]};
    }
    // Never carry on from a state no vehicle can be in (a diverged solve): hold the last good one.
    if (!plausible(dead_reckoning) && have_last_output) {
      dead_reckoning = last_output;
      dead_reckoning.V.setZero();
    }
    dead_reckoning.t = now;
    const bool biases_sane = dead_reckoning.Ba.norm() <= config.failure.max_accel_bias &&
                             dead_reckoning.Bg.norm() <= config.failure.max_gyro_bias;
    initial_ba = biases_sane ? dead_reckoning.Ba : Vector3d::Zero();
    initial_bg = biases_sane ? dead_reckoning.Bg : Vector3d::Zero();
    if (!biases_sane) dead_reckoning.Ba = dead_reckoning.Bg = Vector3d::Zero();
    if (!reinitialising) failure_t = now;
    reinitialising = true;
    event = fmt::format("failure: {}; re-initialising", reason);
    resetWindow();
  }

  // ---- one frame -------------------------------------------------------------------------

  void validateFrame(const FeatureFrame& frame) const {
    if (have_previous_frame && frame.t <= previous_frame_t) {
      throw InputError(fmt::format("feature frame at t = {} s does not come after the previous one (t = {} s)",
                                   formatSeconds(frame.t), formatSeconds(previous_frame_t)));
    }
    for (const FeatureObservation& o : frame.observations) {
      if (!o.xy.allFinite() || !o.uv.allFinite() || !o.velocity.allFinite()) {
        throw InputError(fmt::format("feature frame at t = {} s: feature {} has non-finite coordinates",
                                     formatSeconds(frame.t), o.id));
      }
      if (o.camera != 0 && o.camera != 1) {
        throw InputError(fmt::format("feature frame at t = {} s: feature {} has camera {} (expected 0 or 1)",
                                     formatSeconds(frame.t), o.id, o.camera));
      }
    }
  }

  void fillOutput(EstimatorUpdate& u, int k) {
    u.faults = faults;
    u.status = stage == Stage::kTracking ? EstimatorStatus::kTracking
               : reinitialising          ? EstimatorStatus::kReinitialising
                                         : EstimatorStatus::kInitialising;
    u.T_body_cam0 = Eigen::Isometry3d::Identity();
    u.T_body_cam0.linear() = q_bc[0].toRotationMatrix();
    u.T_body_cam0.translation() = t_bc[0];
    u.td = td;
    if (stage == Stage::kTracking) {
      u.has_pose = true;
      u.T_world_body.t = t[k];
      u.T_world_body.p = P[k];
      u.T_world_body.q = Q[k];
      u.velocity = V[k];
      u.accel_bias = Ba[k];
      u.gyro_bias = Bg[k];
      u.num_tracked_landmarks = features.trackedLandmarksIn(k);
      last_output = BodyState{t[k], P[k], Q[k], V[k], Ba[k], Bg[k]};
      have_last_output = true;
    } else if (reinitialising) {
      u.has_pose = true;
      u.T_world_body.t = u.t;
      u.T_world_body.p = dead_reckoning.P;
      u.T_world_body.q = dead_reckoning.Q;
      u.velocity = dead_reckoning.V;
      u.accel_bias = dead_reckoning.Ba;
      u.gyro_bias = dead_reckoning.Bg;
    }
  }

  void fillWindow(EstimatorUpdate& u, bool newest_minus_one_stays) {
    std::size_t n = 0;
    if (stage == Stage::kTracking) {
      const int keyframes = count - 1 - (newest_minus_one_stays ? 0 : 1);
      const WindowGeometry g = geometry();
      u.window.resize(std::max(keyframes, 0));
      for (int k = 0; k < keyframes; ++k) {
        WindowKeyframe& kf = u.window[n++];
        kf.t = t[k];
        kf.T_world_body = StampedPose{t[k], P[k], Q[k]};
        kf.landmarks.clear();
        for (const FeatureTrack& tr : features.tracks()) {
          if (!features.usable(tr)) continue;
          const TrackObservation* o = tr.in(k);
          if (o == nullptr) continue;
          kf.landmarks.push_back(WindowLandmarkObservation{tr.id, features.landmark(tr, g), o->left.xy, o->left_uv});
        }
      }
    }
    u.window.resize(n);
  }

  void process(const FeatureFrame& frame, EstimatorUpdate& u) {
    const auto start = Clock::now();
    validateFrame(frame);
    event.clear();
    u.t = frame.t;
    u.has_pose = false;
    u.is_keyframe = false;
    u.num_tracked_landmarks = 0;
    u.solver_iterations = 0;
    u.timings = EstimatorTimings{};
    u.num_features = 0;
    for (std::size_t i = 0; i < frame.observations.size(); ++i) {
      if (frame.observations[i].camera == 0 && (i == 0 || frame.observations[i - 1].id != frame.observations[i].id)) {
        ++u.num_features;
      }
    }

    const TimestampNs t_imu = frame.t + fromSeconds(td);
    // A frame before the IMU stream starts has nothing to tie it to the others (holding the
    // first reading would claim the body stood still).
    if (config.use_imu && (imu.empty() || t_imu < first_imu_t)) {
      ++faults.frames_without_imu;
      u.event = "waiting for IMU samples";
      u.status = reinitialising ? EstimatorStatus::kReinitialising : EstimatorStatus::kInitialising;
      u.faults = faults;
      u.timings.total_ms = millisecondsSince(start);
      return;
    }

    // 0. A hole in the IMU stream since the previous frame: bridge it (tracking, short) or
    //    restart the window.
    bool imu_interval_ok = true;
    if (config.use_imu && have_previous_frame) {
      const TimestampNs hole = imu.longestHole(previous_imu_t, t_imu);
      if (hole > gap_threshold) {
        imu_interval_ok = false;
        const double hole_s = toSeconds(hole);
        faults.longest_imu_gap_s = std::max(faults.longest_imu_gap_s, hole_s);
        // Frames that arrived during one hole all have intervals in it: count the hole once.
        const bool new_gap = !previous_interval_in_gap;
        if (stage == Stage::kTracking && count > 0 && hole_s <= config.imu_faults.max_bridged_gap_s) {
          faults.imu_gaps_bridged += new_gap ? 1 : 0;
          event = fmt::format("IMU gap of {:.0f} ms bridged (no IMU factor across it; pose from the landmarks)",
                              hole_s * 1e3);
        } else if (stage == Stage::kTracking) {
          faults.imu_gap_restarts += new_gap ? 1 : 0;
          enterFailure(fmt::format("IMU gap of {:.2f} s (longer than imu_max_bridged_gap {:.2f} s)", hole_s,
                                   config.imu_faults.max_bridged_gap_s),
                       frame.t, nullptr);
        } else {
          // The window being initialised needs an unbroken IMU chain: start it again here.
          if (count > 0 && new_gap) ++faults.imu_gap_restarts;
          if (reinitialising) {
            dead_reckoning.P += dead_reckoning.V * toSeconds(frame.t - dead_reckoning.t);
            dead_reckoning.t = frame.t;
          }
          resetWindow();
          event = fmt::format("IMU gap of {:.2f} s while initialising: window restarted", hole_s);
        }
      }
    }

    if (config.use_imu && have_previous_frame) previous_interval_in_gap = !imu_interval_ok;

    // 1. Pre-integrate up to this frame and predict its state.
    const auto t_pre = Clock::now();
    const int k = count;
    t[k] = frame.t;
    imu_ok[k] = imu_interval_ok ? 1 : 0;
    if (config.use_imu) {
      const Vector3d ba = k > 0 ? Ba[k - 1] : initial_ba;
      const Vector3d bg = k > 0 ? Bg[k - 1] : initial_bg;
      if (have_previous_frame && t_imu > previous_imu_t) {
        pre[k]->reset(config.imu_noise, previous_reading.accel, previous_reading.gyro, ba, bg);
        imu.integrate(previous_imu_t, t_imu, *pre[k]);
      } else {
        const ImuSample now = imu.sampleAt(t_imu);
        pre[k]->reset(config.imu_noise, now.accel, now.gyro, ba, bg);
      }
      previous_reading = imu.sampleAt(t_imu);
      previous_imu_t = t_imu;
      if (k > 0) {
        BodyState s{t[k - 1], P[k - 1], Q[k - 1], V[k - 1], Ba[k - 1], Bg[k - 1]};
        propagate(s, *pre[k], gravity);
        P[k] = imu_interval_ok ? s.P : Vector3d(P[k - 1] + V[k - 1] * toSeconds(t[k] - t[k - 1]));
        Q[k] = s.Q;
        V[k] = imu_interval_ok ? s.V : V[k - 1];
        Ba[k] = s.Ba;
        Bg[k] = s.Bg;
      }
      if (reinitialising && have_previous_frame && pre[k]->sumDt() > 0.0 && imu_interval_ok) {
        if (toSeconds(frame.t - failure_t) <= config.failure.max_dead_reckoning_s) {
          propagate(dead_reckoning, *pre[k], gravity);
        } else {
          dead_reckoning.V.setZero();  // held: the IMU alone has drifted too far to be worth following
        }
        dead_reckoning.t = frame.t;
      }
    } else if (k > 0) {
      P[k] = P[k - 1];
      Q[k] = Q[k - 1];
    }
    if (k == 0) {
      // The first frame of a window: from the dead-reckoned state when recovering, else at the
      // origin, gravity aligned with zero yaw.
      if (reinitialising && plausible(dead_reckoning)) {
        P[0] = dead_reckoning.P;
        Q[0] = dead_reckoning.Q;
        V[0] = dead_reckoning.V;
      } else {
        P[0].setZero();
        Q[0] = config.use_imu ? gravityAlignedOrientation(t_imu) : Quaterniond::Identity();
        V[0].setZero();
      }
      Ba[0] = initial_ba;
      Bg[0] = initial_bg;
    }
    have_previous_frame = true;
    previous_frame_t = frame.t;
    count = k + 1;
    u.timings.preintegration_ms = millisecondsSince(t_pre);

    // 2. Features and the keyframe decision (about the frame before this one).
    bool keep_previous = features.addFrame(k, frame, td);
    if (stage == Stage::kInitialising && config.num_cameras == 1 && k >= 2 &&
        toSeconds(t[k - 1] - t[k - 2]) < config.init.min_keyframe_interval) {
      keep_previous = false;  // spread the initialisation window over time
    }
    const bool window_full = count == capacity;
    u.is_keyframe = keep_previous;

    // 3. Initialise or track.
    if (stage == Stage::kInitialising) {
      const auto t_init = Clock::now();
      bool initialised = false;
      if (config.num_cameras == 2) {
        if (k > 0) poseByPnP(k);
        features.triangulate(geometry());
        if (window_full) {
          std::string why;
          initialised = initialiseStereo(why);
          if (!initialised) event = "stereo initialisation: " + why;
        }
      } else if (window_full) {
        const bool spans = toSeconds(t[k] - t[0]) >= config.init.min_window_span;
        const bool due =
            spans && (!tried_init || toSeconds(frame.t - last_init_try) >= config.init.min_seconds_between_tries);
        if (due) {
          tried_init = true;
          last_init_try = frame.t;
          std::string why;
          initialised = initialiseMonocular(why);
          if (!initialised) event = "monocular initialisation: " + why;
        }
      }
      u.timings.initialisation_ms = millisecondsSince(t_init);
      if (initialised) {
        stage = Stage::kTracking;
        ever_initialised = true;
        if (config.use_imu) setBiasPrior();
        // The first solve starts from the linear initialisation, far from converged: give it
        // the initialisation's own budget.
        u.timings.optimisation_ms = optimise(keep_previous, config.init.max_ba_iterations, config.init.max_ba_seconds);
        u.solver_iterations = last_iterations;
        features.removeOutliers(geometry());
        if (reinitialising) {
          // Continue the output trajectory from where dead reckoning got to (after the solve, so
          // that the frame reported now is the one anchored); from the last good pose if the
          // dead reckoning is not a state a vehicle can be in.
          const bool dr_ok = plausible(dead_reckoning);
          if (dr_ok || have_last_output) anchorTo(k, dr_ok ? dead_reckoning : last_output);
          event += fmt::format("; re-initialised {:.2f} s after the failure, anchored to the {}",
                               toSeconds(frame.t - failure_t),
                               dr_ok ? "IMU-propagated last good pose" : "last good pose (dead reckoning implausible)");
          reinitialising = false;
        }
      }
    } else {
      if (!config.use_imu || !imu_interval_ok) {
        if (poseByPnP(k) && !imu_interval_ok && k > 0) {
          const double dt = toSeconds(t[k] - t[k - 1]);
          if (dt > 0.0) V[k] = (P[k] - P[k - 1]) / dt;
        }
      }
      features.triangulate(geometry());
      u.timings.optimisation_ms = optimise(keep_previous && window_full);
      u.solver_iterations = last_iterations;
      const std::string failure = detectFailure(k);
      if (!failure.empty()) {
        enterFailure(failure, frame.t, pre[k].get());
        fillOutput(u, k);
        u.event = event;
        u.window.clear();
        u.timings.total_ms = millisecondsSince(start);
        return;
      }
      features.removeOutliers(geometry());
    }

    fillOutput(u, k);
    if (config.report_window) fillWindow(u, keep_previous);

    // 4. Marginalise and slide when the window is full.
    if (window_full) {
      if (stage == Stage::kTracking) u.timings.marginalisation_ms = marginalise(keep_previous);
      const auto t_slide = Clock::now();
      slide(keep_previous);
      u.timings.marginalisation_ms += millisecondsSince(t_slide);
    }
    u.event = event;
    u.timings.total_ms = millisecondsSince(start);
  }
};

SlidingWindowEstimator::SlidingWindowEstimator(const EstimatorConfig& config) {
  config.validate();
  impl_ = std::make_unique<Impl>(config);
}
SlidingWindowEstimator::~SlidingWindowEstimator() = default;
SlidingWindowEstimator::SlidingWindowEstimator(SlidingWindowEstimator&&) noexcept = default;
SlidingWindowEstimator& SlidingWindowEstimator::operator=(SlidingWindowEstimator&&) noexcept = default;

void SlidingWindowEstimator::addImu(const ImuSample& sample) {
  if (impl_->config.use_imu) impl_->screenImu(sample);
}

EstimatorUpdate SlidingWindowEstimator::addFeatureFrame(const FeatureFrame& frame) {
  EstimatorUpdate update;
  addFeatureFrame(frame, update);
  return update;
}

void SlidingWindowEstimator::addFeatureFrame(const FeatureFrame& frame, EstimatorUpdate& update) {
  impl_->process(frame, update);
}

void SlidingWindowEstimator::reset() {
  impl_->resetAll();
}

const EstimatorConfig& SlidingWindowEstimator::config() const {
  return impl_->config;
}

PriorInspection SlidingWindowEstimator::inspectPrior() const {
  const Impl& m = *impl_;
  PriorInspection out;
  if (m.prior.empty()) return out;
  out.information = m.prior.information();
  const auto& blocks = m.prior.blocks();
  for (std::size_t b = 0; b < blocks.size(); ++b) {
    PriorInspection::Block info;
    info.tangent_offset = m.prior.tangentOffset(b);
    info.tangent_size = tangentSizeOf(m.prior.blockSizes()[b]);
    info.x0 = m.prior.linearizationPoint()[b];
    auto is = [&](PriorInspection::Kind kind, int index, const double* block) {
      if (blocks[b] != block) return;
      info.kind = kind;
      info.index = index;
    };
    for (int k = 0; k < m.capacity; ++k) {
      is(PriorInspection::Kind::kPose, k, m.para_pose[k].data());
      is(PriorInspection::Kind::kSpeedBias, k, m.para_speed_bias[k].data());
    }
    for (int c = 0; c < 2; ++c) is(PriorInspection::Kind::kExtrinsic, c, m.para_ex[c].data());
    is(PriorInspection::Kind::kTimeOffset, 0, m.para_td.data());
    out.blocks.push_back(std::move(info));
  }
  return out;
}

}  // namespace supervins
