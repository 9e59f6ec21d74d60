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

// A hover of `n` poses: the ground truth moves 1 mm, the estimate is off by `error_m`
// (deterministic, incoherent with the motion).
SyntheticTrajectories hover(int n, double error_m) {
  SyntheticTrajectories data;
  data.ground_truth = straightLine(n, 0.0);
  data.estimate = data.ground_truth;
  for (std::size_t k = 0; k < data.ground_truth.size(); ++k) {
    const double a = 0.3 * static_cast<double>(k);
    data.ground_truth[k].p = {0.001 * std::cos(a), 0.001 * std::sin(a), 0.0005 * std::sin(2 * a)};
    data.estimate[k].p =
        data.ground_truth[k].p + error_m * Eigen::Vector3d(std::sin(1.7 * a), std::cos(1.3 * a), std::sin(0.7 * a));
  }
  return data;
}

TEST(Ate, AHoveringTrajectoryFlagsTheAlignmentRotationAsUndetermined) {
  // 50 poses within 1 mm, the estimate off by ~3 mm (VIO after a few seconds): no rotation can be
  // fitted from that, so the rotation ATE after alignment is arbitrary and must be flagged.
  const auto still = hover(50, 0.003);
  for (const auto kind : {AlignmentKind::kSe3, AlignmentKind::kPositionYaw}) {
    EvaluationOptions options;
    options.alignment = kind;
    const EvaluationResult r = evaluateTrajectory(still.ground_truth, still.estimate, options);
    EXPECT_TRUE(r.alignment_rotation_undetermined) << toString(kind);
    EXPECT_GT(r.alignment_rotation_uncertainty_deg, kMaxAlignmentRotationUncertaintyDeg) << toString(kind);
    EXPECT_LT(r.alignment_spread_m, 0.002) << toString(kind);
  }
  // The same kind of errors on a 60 s flight that spreads over metres: well determined.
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

TEST(Ate, TheAlignmentRotationIsBetterDeterminedByMorePoses) {
  // Every pose is one more measurement of the rotation: 100 times the poses with the same errors
  // and spread fix it 10 times better (the old atan(rmse / spread) did not change at all).
  EvaluationOptions options;
  options.alignment = AlignmentKind::kPositionYaw;
  const auto few = hover(50, 0.0005);
  const auto many = hover(5000, 0.0005);
  const EvaluationResult a = evaluateTrajectory(few.ground_truth, few.estimate, options);
  const EvaluationResult b = evaluateTrajectory(many.ground_truth, many.estimate, options);
  EXPECT_NEAR(a.alignment_rotation_uncertainty_deg / b.alignment_rotation_uncertainty_deg, 10.0, 1.0);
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

// The message `evaluateTrajectory` throws, or "" when it succeeds.
std::string evaluationError(const Trajectory& gt, const Trajectory& est, const EvaluationOptions& options) {
  try {
    evaluateTrajectory(gt, est, options);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return {};
}

TEST(Ate, OneOrTwoOverlappingPosesSayHowManyAndWhichFile) {
  const Trajectory gt = straightLine(10, 1.0);
  // Two estimate poses at ground-truth times, the rest between them (0.5 s off).
  Trajectory est = straightLine(6, 1.0);
  for (std::size_t k = 2; k < est.size(); ++k) est[k].t += kNsPerSecond / 2;
  EvaluationOptions options;
  options.estimate_name = "run.tum";
  const std::string message = evaluationError(gt, est, options);
  EXPECT_NE(message.find("only 2 poses of run.tum overlap the ground truth within --max-dt 0.02 s, need at least 3"),
            std::string::npos)
      << message;
  EXPECT_EQ(message.find("raise --max-dt"), std::string::npos) << message;
  // An estimate of two poses says so.
  const std::string short_message = evaluationError(gt, straightLine(2, 1.0), options);
  EXPECT_NE(short_message.find("run.tum has only 2 poses"), std::string::npos) << short_message;
}

TEST(Ate, ANonFiniteResultIsAnErrorNamingTheEstimate) {
  // Finite coordinates whose squares overflow (the trajectory readers refuse them; a caller
  // building trajectories in memory gets this).
  const Trajectory gt = straightLine(10, 1.0);
  Trajectory est = gt;
  est[4].p.x() = 1e300;
  for (const auto kind : {AlignmentKind::kNone, AlignmentKind::kPositionYaw, AlignmentKind::kSe3}) {
    EvaluationOptions options;
    options.alignment = kind;
    options.estimate_name = "huge.tum";
    const std::string message = evaluationError(gt, est, options);
    EXPECT_NE(message.find("huge.tum"), std::string::npos) << toString(kind) << ": " << message;
    EXPECT_NE(message.find("not finite"), std::string::npos) << toString(kind) << ": " << message;
  }
}

}  // namespace
}  // namespace supervins::eval
