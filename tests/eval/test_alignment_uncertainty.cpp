// The alignment's rotation uncertainty (EvaluationResult::alignment_rotation_uncertainty_deg):
// it is the spread of the fitted rotation over noise and drift draws, it stays quiet on a real
// multi-metre EuRoC trajectory with decimetres of error (the old atan(rmse / spread) said
// "uncertain by ~14 deg" there), and it still flags the hovering V1_01 clip.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include <Eigen/Eigenvalues>

#include "supervins/eval/trajectory_evaluation.h"
#include "supervins/io/trajectory_io.h"
#include "support/check_list.h"
#include "support/test_support.h"

namespace supervins::eval {
namespace {

constexpr double kDegPerRad = 180.0 / std::numbers::pi;

// The estimate as odometry gives it: the ground truth plus a random-walk drift of
// `drift_m_per_sqrt_s` per axis and white noise, in a world frame turned by 35 deg of yaw and
// shifted by 2 m.
Trajectory driftingEstimate(const Trajectory& ground_truth, double drift_m_per_sqrt_s, double noise_m,
                            std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  const Eigen::Quaterniond frame(Eigen::AngleAxisd(35.0 / kDegPerRad, Eigen::Vector3d::UnitZ()));
  const Eigen::Vector3d offset(2.0, -1.0, 0.5);
  Trajectory estimate;
  Eigen::Vector3d drift = Eigen::Vector3d::Zero();
  for (std::size_t k = 0; k < ground_truth.size(); ++k) {
    if (k > 0) {
      const double dt = toSeconds(ground_truth[k].t - ground_truth[k - 1].t);
      drift += drift_m_per_sqrt_s * std::sqrt(dt) * Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
    }
    const Eigen::Vector3d noise = noise_m * Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
    StampedPose pose = ground_truth[k];
    pose.p = frame * (ground_truth[k].p + drift + noise) + offset;
    pose.q = frame * ground_truth[k].q;
    estimate.push_back(pose);
  }
  return estimate;
}

// Every `step`-th pose of `t` within [from, to].
Trajectory subsample(const Trajectory& t, std::size_t step, TimestampNs from, TimestampNs to) {
  Trajectory out;
  for (std::size_t k = 0; k < t.size(); k += step)
    if (t[k].t >= from && t[k].t <= to) out.push_back(t[k]);
  return out;
}

// Over `draws` draws of a random-walk drift of `drift_m_per_sqrt_s` plus white noise of
// `noise_m` per axis added to `ground_truth`, the fitted rotation's RMS about the axis the
// evaluation reports as the worst (yaw for posyaw) is within [lo, hi] times the mean reported
// uncertainty.
::testing::AssertionResult uncertaintyMatchesTheFitsSpread(const Trajectory& ground_truth, AlignmentKind kind,
                                                           double drift_m_per_sqrt_s, double noise_m, int draws,
                                                           double lo, double hi) {
  // The axis with the least information, trace(S) I - S's smallest eigenvector (z for yaw).
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  if (kind != AlignmentKind::kPositionYaw) {
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& pose : ground_truth) mean += pose.p;
    mean /= static_cast<double>(ground_truth.size());
    Eigen::Matrix3d S = Eigen::Matrix3d::Zero();
    for (const auto& pose : ground_truth) S += (pose.p - mean) * (pose.p - mean).transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(S.trace() * Eigen::Matrix3d::Identity() - S);
    axis = solver.eigenvectors().col(0);
  }
  std::mt19937 rng(7);
  std::normal_distribution<double> normal(0.0, 1.0);
  EvaluationOptions options;
  options.alignment = kind;
  double angle_sq = 0.0;
  double reported = 0.0;
  for (int d = 0; d < draws; ++d) {
    Trajectory estimate = ground_truth;
    Eigen::Vector3d drift = Eigen::Vector3d::Zero();
    for (std::size_t k = 0; k < estimate.size(); ++k) {
      if (k > 0) {
        const double dt = toSeconds(estimate[k].t - estimate[k - 1].t);
        drift += drift_m_per_sqrt_s * std::sqrt(dt) * Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
      }
      estimate[k].p += drift + noise_m * Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
    }
    const EvaluationResult r = evaluateTrajectory(ground_truth, estimate, options);
    const Eigen::AngleAxisd rotation(r.alignment.rotation);
    const double about_axis = rotation.angle() * rotation.axis().dot(axis);
    angle_sq += about_axis * about_axis;
    reported += r.alignment_rotation_uncertainty_deg;
  }
  const double measured_deg = std::sqrt(angle_sq / draws) * kDegPerRad;
  const double reported_deg = reported / draws;
  test::CheckList checks;
  checks.expect(reported_deg >= lo * measured_deg && reported_deg <= hi * measured_deg,
                toString(kind) + ": reported " + std::to_string(reported_deg) + " deg, the fits spread " +
                    std::to_string(measured_deg) + " deg");
  return checks.result();
}

TEST(AlignmentUncertainty, IsTheSpreadOfTheFittedRotationOverNoiseDraws) {
  // An elliptic flight of 120 poses, 3 x 1 m, 0.3 m up and down; 5 cm of white noise per axis.
  // 400 draws estimate a standard deviation to ~4 % (1 sigma); 15 % is 4 of those.
  Trajectory flight;
  for (int k = 0; k < 120; ++k) {
    const double a = 2.0 * std::numbers::pi * k / 120.0;
    StampedPose pose;
    pose.t = static_cast<TimestampNs>(k) * 50'000'000;
    pose.p = {3.0 * std::cos(a), 1.0 * std::sin(a), 0.3 * std::sin(3.0 * a)};
    flight.push_back(pose);
  }
  for (const auto kind : {AlignmentKind::kPositionYaw, AlignmentKind::kSe3, AlignmentKind::kSim3})
    EXPECT_TRUE(uncertaintyMatchesTheFitsSpread(flight, kind, 0.0, 0.05, 400, 0.85, 1.15));
}

TEST(AlignmentUncertainty, FollowsTheFittedRotationsSpreadUnderDrift) {
  SUPERVINS_REQUIRE_SHARED(gt_file, "data/real/openvins_euroc_groundtruth/MH_01_easy.txt");
  // Drift is what odometry's error is: correlated over many poses, so the poses are worth far
  // fewer independent measurements. On the MH_01 flight at 20 Hz with 0.02 m/sqrt(s) of drift
  // the fitted rotation spreads ~30x more than independent residuals of the same size would
  // let it; the reported uncertainty follows it (its autocorrelation time is an approximation:
  // within -40 % .. +60 % here; measured 0.88x for se3 and 1.02x for posyaw in 60 draws).
  const Trajectory full = readTum(gt_file);
  const Trajectory flight = subsample(full, 10, full.front().t, full.back().t);
  for (const auto kind : {AlignmentKind::kPositionYaw, AlignmentKind::kSe3})
    EXPECT_TRUE(uncertaintyMatchesTheFitsSpread(flight, kind, 0.02, 0.01, 60, 0.6, 1.6));
}

TEST(AlignmentUncertainty, DoesNotFireOnTheRealMH01FlightWithDecimetresOfError) {
  SUPERVINS_REQUIRE_SHARED(gt_file, "data/real/openvins_euroc_groundtruth/MH_01_easy.txt");
  const Trajectory ground_truth = readTum(gt_file);
  // 20 Hz (the camera rate) over the whole 182 s, 80 m flight; drift that gives ~0.2 m of ATE.
  const Trajectory estimate =
      driftingEstimate(subsample(ground_truth, 10, ground_truth.front().t, ground_truth.back().t), 0.02, 0.01, 3);
  test::CheckList checks;
  for (const auto kind : {AlignmentKind::kSe3, AlignmentKind::kSim3, AlignmentKind::kPositionYaw}) {
    EvaluationOptions options;
    options.alignment = kind;
    const EvaluationResult r = evaluateTrajectory(ground_truth, estimate, options);
    const std::string name = toString(kind);
    checks.expect(r.ate_translation.rmse > 0.1 && r.ate_translation.rmse < 0.4,
                  name + ": the estimate is not ~0.2 m off: ATE " + std::to_string(r.ate_translation.rmse));
    checks.expect(!r.alignment_rotation_undetermined,
                  name + ": flagged as undetermined, " + std::to_string(r.alignment_rotation_uncertainty_deg) + " deg");
  }
  EXPECT_TRUE(checks.result());
}

TEST(AlignmentUncertainty, FiresOnTheHoveringV101Clip) {
  SUPERVINS_REQUIRE_SHARED(gt_file, "data/real/openvins_euroc_groundtruth/V1_01_easy.csv");
  // The 95 frames of data/real/kimera_micro_euroc_V1_01 (4.7 s): the MAV hovers within 0.4 mm
  // RMS (1.7 cm of path); VIO is a few millimetres off over that time.
  const Trajectory ground_truth = subsample(readEurocTrajectory(gt_file), 1, 1403715273262142976, 1403715277962142976);
  ASSERT_GE(ground_truth.size(), 90u);
  const Trajectory estimate = driftingEstimate(ground_truth, 0.002, 0.001, 5);
  test::CheckList checks;
  for (const auto kind : {AlignmentKind::kSe3, AlignmentKind::kSim3, AlignmentKind::kPositionYaw}) {
    EvaluationOptions options;
    options.alignment = kind;
    const EvaluationResult r = evaluateTrajectory(ground_truth, estimate, options);
    const std::string name = toString(kind);
    checks.expect(r.alignment_rotation_undetermined,
                  name + ": not flagged; uncertainty " + std::to_string(r.alignment_rotation_uncertainty_deg) +
                      " deg, spread " + std::to_string(r.alignment_spread_m) + " m, residual sigma " +
                      std::to_string(r.alignment_residual_sigma_m) + " m");
    checks.expectLess(r.alignment_spread_m, 0.001, name + ": spread [m]");
  }
  EXPECT_TRUE(checks.result());
}

}  // namespace
}  // namespace supervins::eval
