#include <gtest/gtest.h>

#include <cmath>

#include "supervins/common/so3.h"
#include "supervins/eval/error_statistics.h"
#include "supervins/eval/synthetic_drift.h"
#include "supervins/eval/trajectory_evaluation.h"

namespace supervins::eval {
namespace {

TEST(ErrorStatistics, HandComputed) {
  const ErrorStatistics s = computeStatistics({3.0, 1.0, 4.0, 2.0});
  EXPECT_EQ(s.count, 4u);
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  EXPECT_DOUBLE_EQ(s.median, 2.5);  // mean of the middle two
  EXPECT_DOUBLE_EQ(s.rmse, std::sqrt(30.0 / 4.0));
  EXPECT_DOUBLE_EQ(s.std, std::sqrt(1.25));  // population std
  EXPECT_DOUBLE_EQ(s.min, 1.0);
  EXPECT_DOUBLE_EQ(s.max, 4.0);
  EXPECT_DOUBLE_EQ(s.sse, 30.0);
  EXPECT_DOUBLE_EQ(computeStatistics({5.0, 1.0, 2.0}).median, 2.0);
  EXPECT_THROW(computeStatistics({}), std::invalid_argument);
}

Trajectory straightLine(int n, double step_x) {
  Trajectory t;
  for (int k = 0; k < n; ++k) {
    StampedPose p;
    p.t = k * kNsPerSecond;
    p.p = {step_x * k, 0.0, 0.0};
    t.push_back(p);
  }
  return t;
}

TEST(Rpe, ScaleErrorGivesTheExpectedTranslationError) {
  const Trajectory gt = straightLine(11, 1.0);
  const Trajectory est = straightLine(11, 1.1);
  RpeOptions meters;
  meters.delta = 1.0;
  const RelativeErrors r = relativeErrors(gt, est, meters);
  // A pose is taken each time the path reaches 1 m: poses 1..10, so 9 consecutive pairs.
  ASSERT_EQ(r.translation_m.size(), 9u);
  for (const double e : r.translation_m) EXPECT_NEAR(e, 0.1, 1e-12);
  for (const double e : r.rotation_deg) EXPECT_NEAR(e, 0.0, 1e-12);
  RpeOptions frames;
  frames.unit = RpeUnit::kFrames;
  frames.delta = 2.0;
  const RelativeErrors f = relativeErrors(gt, est, frames);
  ASSERT_EQ(f.translation_m.size(), 5u);  // ids 0, 2, 4, 6, 8, 10
  for (const double e : f.translation_m) EXPECT_NEAR(e, 0.2, 1e-12);
}

TEST(Rpe, HeadingErrorHandComputed) {
  // Same positions; the estimate turns 1 degree per pose. For the pair (i, i+1) the error pose
  // is [Rz(1 deg) | Rz(-i deg) e_x - e_x]: rotation 1 deg, translation 2 sin(i deg / 2).
  const Trajectory gt = straightLine(20, 1.0);
  Trajectory est = gt;
  for (std::size_t k = 0; k < est.size(); ++k)
    est[k].q = Eigen::Quaterniond(Eigen::AngleAxisd(static_cast<double>(k) * M_PI / 180.0, Eigen::Vector3d::UnitZ()));
  RpeOptions options;
  options.unit = RpeUnit::kFrames;
  options.delta = 1.0;
  const RelativeErrors r = relativeErrors(gt, est, options);
  ASSERT_EQ(r.translation_m.size(), 19u);
  for (std::size_t k = 0; k < r.translation_m.size(); ++k) {
    const double i_deg = static_cast<double>(r.first_index[k]);
    EXPECT_NEAR(r.translation_m[k], 2.0 * std::sin(i_deg * M_PI / 360.0), 1e-12);
    EXPECT_NEAR(r.rotation_deg[k], 1.0, 1e-9);
  }
}

TEST(Ate, KnownOffsetsWithoutAlignment) {
  const Trajectory gt = straightLine(4, 1.0);
  Trajectory est = gt;
  const double offsets[] = {0.1, 0.2, 0.3, 0.4};
  for (int k = 0; k < 4; ++k) est[static_cast<std::size_t>(k)].p.y() += offsets[k];
  EvaluationOptions options;
  options.alignment = AlignmentKind::kNone;
  const EvaluationResult r = evaluateTrajectory(gt, est, options);
  EXPECT_NEAR(r.ate_translation.rmse, std::sqrt((0.01 + 0.04 + 0.09 + 0.16) / 4), 1e-12);
  EXPECT_NEAR(r.ate_translation.median, 0.25, 1e-12);
  EXPECT_NEAR(r.ground_truth_path_length_m, 3.0, 1e-12);
}

TEST(Ate, AlignmentRemovesAFrameChange) {
  // The synthetic drift generator with no drift and no noise only moves the world frame:
  // every alignment that can express that change must give zero error.
  SyntheticDriftOptions o;
  o.position_noise_m = 0;
  o.position_drift_m_per_sqrt_s = 0;
  o.yaw_drift_deg_per_sqrt_s = 0;
  o.duration_s = 20;
  const auto data = makeSyntheticDrift(o);
  for (const auto kind : {AlignmentKind::kSe3, AlignmentKind::kSim3, AlignmentKind::kPositionYaw}) {
    EvaluationOptions options;
    options.alignment = kind;
    const EvaluationResult r = evaluateTrajectory(data.ground_truth, data.estimate, options);
    EXPECT_LT(r.ate_translation.max, 1e-9) << toString(kind);
    EXPECT_LT(r.ate_rotation.max, 1e-6) << toString(kind);
  }
  EvaluationOptions none;
  none.alignment = AlignmentKind::kNone;
  EXPECT_GT(evaluateTrajectory(data.ground_truth, data.estimate, none).ate_translation.min, 0.5);
}

TEST(Ate, DriftIsMeasured) {
  SyntheticDriftOptions o;
  o.duration_s = 60;
  const auto data = makeSyntheticDrift(o);
  EvaluationOptions options;
  const EvaluationResult r = evaluateTrajectory(data.ground_truth, data.estimate, options);
  // 0.02 m/sqrt(s) random walk over 60 s: a few centimetres to decimetres, never zero.
  EXPECT_GT(r.ate_translation.rmse, 0.01);
  EXPECT_LT(r.ate_translation.rmse, 1.0);
  EXPECT_EQ(r.pairs.size(), data.ground_truth.size());
}

TEST(Ate, AHoveringTrajectoryFlagsTheAlignmentRotationAsUndetermined) {
  // A hover: the ground truth moves 1 mm, the estimate is off by up to 0.5 mm. No rotation can
  // be fitted from that, so the rotation ATE after alignment is arbitrary and must be flagged.
  Trajectory gt = straightLine(50, 0.0);
  Trajectory est = gt;
  for (std::size_t k = 0; k < gt.size(); ++k) {
    const double a = 0.3 * static_cast<double>(k);
    gt[k].p = {0.001 * std::cos(a), 0.001 * std::sin(a), 0.0005 * std::sin(2 * a)};
    est[k].p = gt[k].p + Eigen::Vector3d(0.0005 * std::sin(1.7 * a), 0.0005 * std::cos(1.3 * a), 0.0);
  }
  for (const auto kind : {AlignmentKind::kSe3, AlignmentKind::kPositionYaw}) {
    EvaluationOptions options;
    options.alignment = kind;
    const EvaluationResult r = evaluateTrajectory(gt, est, options);
    EXPECT_TRUE(r.alignment_rotation_undetermined) << toString(kind);
    EXPECT_GT(r.alignment_rotation_uncertainty_deg, kMaxAlignmentRotationUncertaintyDeg) << toString(kind);
    EXPECT_LT(r.alignment_spread_m, 0.002) << toString(kind);
  }
  // The same errors on a 60 s flight that spreads over metres: well determined.
  SyntheticDriftOptions o;
  o.duration_s = 60;
  const auto data = makeSyntheticDrift(o);
  for (const auto kind : {AlignmentKind::kSe3, AlignmentKind::kPositionYaw}) {
    EvaluationOptions options;
    options.alignment = kind;
    const EvaluationResult r = evaluateTrajectory(data.ground_truth, data.estimate, options);
    EXPECT_FALSE(r.alignment_rotation_undetermined) << toString(kind);
    EXPECT_GT(r.alignment_spread_m, 0.5) << toString(kind);
  }
}

TEST(Ate, TooFewPairsExplainsWhy) {
  const Trajectory gt = straightLine(10, 1.0);
  Trajectory est = gt;
  for (auto& p : est) p.t += 100 * kNsPerSecond;
  try {
    evaluateTrajectory(gt, est, {});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("same clock"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace supervins::eval
