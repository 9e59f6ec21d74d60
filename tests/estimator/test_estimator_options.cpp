// Closed-loop proofs of the estimator's options on synthetic sequences with known truth
// (issue 18): the camera-IMU time offset (`estimate_td: 1`) and the extrinsics
// (`estimate_extrinsic: 1`) recovered from wrong initial values, visual-only stereo (`imu: 0`)
// scored against the truth, and the 4-dimensional nullspace (yaw + position) of the
// marginalisation prior of a real window.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include "estimator_test_config.h"
#include "supervins/common/so3.h"
#include "supervins/estimator/sliding_window_estimator.h"
#include "supervins/eval/alignment.h"
#include "support/check_list.h"
#include "synthetic_vio.h"
#include "trajectory_alignment.h"

namespace supervins {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

EstimatorConfig configFor(const test::SyntheticVio& vio, bool stereo) {
  return test::deterministicConfigFor(vio, stereo);
}

test::SyntheticVioOptions noisyOptions(bool stereo, double duration) {
  test::SyntheticVioOptions o = test::noisyVioOptions(stereo);
  o.duration = duration;
  return o;
}

struct RunRecord {
  std::vector<EstimatorUpdate> updates;  // one per frame
  std::vector<Vector3d> est, truth;      // positions of the tracked frames
  std::vector<Eigen::Quaterniond> est_q, truth_q;
  int failures = 0;
};

/// Feeds the sequence to `estimator`; `after(frame index, update)` is called after every frame
/// and stops the run when it returns false.
RunRecord drive(const test::SyntheticVio& vio, SlidingWindowEstimator& estimator,
                const std::function<bool(std::size_t, const EstimatorUpdate&)>& after = nullptr) {
  RunRecord r;
  std::size_t next_imu = 0;
  for (std::size_t f = 0; f < vio.frames.size(); ++f) {
    const FeatureFrame& frame = vio.frames[f];
    // The IMU up to 50 ms past the frame time stamp (the estimator needs it up to t + td).
    while (next_imu < vio.imu.size() && vio.imu[next_imu].t <= frame.t + kNsPerSecond / 20) {
      estimator.addImu(vio.imu[next_imu++]);
    }
    EstimatorUpdate u = estimator.addFeatureFrame(frame);
    if (u.status == EstimatorStatus::kReinitialising &&
        (r.updates.empty() || r.updates.back().status != EstimatorStatus::kReinitialising)) {
      ++r.failures;
    }
    if (u.status == EstimatorStatus::kTracking) {
      r.est.push_back(u.T_world_body.p);
      r.est_q.push_back(u.T_world_body.q);
      r.truth.push_back(vio.truth[f].p);
      r.truth_q.push_back(vio.truth[f].q);
    }
    r.updates.push_back(std::move(u));
    if (after && !after(f, r.updates.back())) break;
  }
  return r;
}

RunRecord runSequence(const test::SyntheticVio& vio, const EstimatorConfig& config) {
  SlidingWindowEstimator estimator(config);
  return drive(vio, estimator);
}

/// Seconds of the sequence at frame f.
double secondsAt(const test::SyntheticVio& vio, std::size_t f) {
  return toSeconds(vio.truth[f].t - vio.truth[0].t);
}

// ---- estimate_td ----------------------------------------------------------------------------

// The motion of the option runs: the synthetic path at twice its speed of change (angular rates
// and accelerations x2). A time offset shows only in how the motion changes between frames; at
// the normal rate (~0.5 rad/s, ~1 m/s^2) a camera-IMU offset moves the estimate by less than the
// noise does, and the estimate crawls (measured: 8 ms -> 1.1 ms after 10 s, noise-free).
constexpr double kOptionMotionRate = 2.0;

struct TdResult {
  double final_td = 0.0;
  double max_td_error_late = 0.0;  // over the last 2 s [s]
  double ate = 0.0;
  std::size_t tracked = 0;
  int failures = 0;
};

TdResult runWithTimeOffset(bool stereo, double true_td, bool estimate) {
  test::SyntheticVioOptions o = noisyOptions(stereo, 8.0);
  o.motion_rate = kOptionMotionRate;
  o.td = true_td;
  const test::SyntheticVio vio(o);
  EstimatorConfig c = configFor(vio, stereo);
  c.estimate_td = estimate;
  const RunRecord r = runSequence(vio, c);
  TdResult out;
  out.tracked = r.est.size();
  out.failures = r.failures;
  if (!r.est.empty()) out.ate = test::alignYawTranslation(r.est, r.truth).rmse;
  out.final_td = r.updates.back().td;
  for (std::size_t f = 0; f < r.updates.size(); ++f) {
    if (secondsAt(vio, f) < o.duration - 2.0 || r.updates[f].status != EstimatorStatus::kTracking) continue;
    out.max_td_error_late = std::max(out.max_td_error_late, std::abs(r.updates[f].td - true_td));
  }
  std::printf(
      "%s, td %+.1f ms (%s): final estimate %+.3f ms, max error over the last 2 s %.3f ms, ATE %.4f m, "
      "%zu tracked, %d failures\n",
      stereo ? "stereo" : "mono", true_td * 1e3, estimate ? "estimated" : "not estimated", out.final_td * 1e3,
      out.max_td_error_late * 1e3, out.ate, out.tracked, out.failures);
  return out;
}

// Without an offset, estimating one must find none: before the fix in FeatureManager::addFrame
// (the velocity that corrects a measurement for td shared that measurement's noise) the
// estimate drifted to +13.6 ms (stereo) and +16.5 ms (mono) on this sequence, with an ATE 3.6x
// (stereo) and 6x (mono) that of the same run with td fixed.
TEST(EstimatorOptions, EstimateTdFindsNoOffsetWhereThereIsNone) {
  for (const bool stereo : {true, false}) {
    const TdResult off = runWithTimeOffset(stereo, 0.0, false);
    const TdResult on = runWithTimeOffset(stereo, 0.0, true);
    test::CheckList checks;
    checks.expect(on.failures == 0, "failures: " + std::to_string(on.failures));
    checks.expectLess(on.max_td_error_late, 1e-3, "|td| over the last 2 s [s]");
    checks.expectLess(on.ate, 1.1 * off.ate, "ATE [m] with td estimated vs 1.1 x ATE with it fixed");
    EXPECT_TRUE(checks.result()) << (stereo ? "stereo" : "mono");
  }
}

// An injected offset (+8 ms, -15 ms). The issue asks for the offset to within 1 ms and the ATE
// within 10 % of the ATE without an offset; the estimator does not reach that yet: the estimate
// settles at about half the offset, noise-free too (docs/benchmarks.md, "Estimator options";
// open). What is checked here is what holds without a tuned bound: the estimate moves from 0
// towards the truth without overshooting it, and the trajectory is better than with the
// offset ignored.
TEST(EstimatorOptions, EstimateTdMovesTowardsAnInjectedOffset) {
  for (const double td : {0.008, -0.015}) {
    const TdResult with = runWithTimeOffset(true, td, true);
    test::CheckList checks;
    checks.expect(with.failures == 0, "failures: " + std::to_string(with.failures));
    checks.expect(with.final_td * td > 0.0, "the estimate has the sign of the offset");
    checks.expectLess(with.max_td_error_late, std::abs(td), "td error over the last 2 s [s] vs the offset");
    if (td < 0.0) {
      const TdResult ignored = runWithTimeOffset(true, td, false);
      checks.expectLess(with.ate, ignored.ate, "ATE [m] with td estimated vs ignored");
    }
    EXPECT_TRUE(checks.result()) << "injected td " << td << " s";
  }
}

// ---- estimate_extrinsic ---------------------------------------------------------------------

struct ExtrinsicResult {
  double rotation_error_deg = 0.0, translation_error_m = 0.0;  // cam0, end of the run
  double start_rotation_error_deg = 0.0, start_translation_error_m = 0.0;
  double ate = 0.0;
  int failures = 0;
};

/// The extrinsics the estimator is told: the whole rig turned by 2 deg about an oblique axis
/// and shifted by 2 cm (a camera mount that is off, the stereo calibration itself intact).
std::array<Eigen::Isometry3d, 2> perturbedRig(const std::array<Eigen::Isometry3d, 2>& truth) {
  Eigen::Isometry3d error = Eigen::Isometry3d::Identity();
  error.linear() = Eigen::AngleAxisd(2.0 * M_PI / 180.0, Vector3d(1.0, -2.0, 1.5).normalized()).toRotationMatrix();
  error.translation() = Vector3d(0.012, -0.010, 0.012);  // 1.96 cm
  return {error * truth[0], error * truth[1]};
}

ExtrinsicResult runWithWrongExtrinsics(bool stereo, ExtrinsicMode mode, double duration) {
  test::SyntheticVioOptions o = noisyOptions(stereo, duration);
  // The extrinsic translation shows only through the lever arm of the rotations.
  o.motion_rate = kOptionMotionRate;
  const test::SyntheticVio vio(o);
  EstimatorConfig c = configFor(vio, stereo);
  c.T_body_cam = perturbedRig(vio.T_body_cam);
  c.estimate_extrinsic = mode;
  const RunRecord r = runSequence(vio, c);
  ExtrinsicResult out;
  out.failures = r.failures;
  if (!r.est.empty()) out.ate = test::alignYawTranslation(r.est, r.truth).rmse;
  auto errors = [&](const Eigen::Isometry3d& T, double& deg, double& m) {
    deg = so3::angleBetween(Eigen::Quaterniond(T.linear()), Eigen::Quaterniond(vio.T_body_cam[0].linear())) * 180.0 /
          M_PI;
    m = (T.translation() - vio.T_body_cam[0].translation()).norm();
  };
  errors(c.T_body_cam[0], out.start_rotation_error_deg, out.start_translation_error_m);
  errors(r.updates.back().T_body_cam0, out.rotation_error_deg, out.translation_error_m);
  std::printf(
      "%s, estimate_extrinsic %d, cam0 extrinsic off by %.2f deg / %.1f mm: after %.0f s %.3f deg / %.2f mm, "
      "ATE %.4f m, %d failures\n",
      stereo ? "stereo" : "mono", static_cast<int>(mode), out.start_rotation_error_deg,
      out.start_translation_error_m * 1e3, duration, out.rotation_error_deg, out.translation_error_m * 1e3, out.ate,
      out.failures);
  return out;
}

::testing::AssertionResult recoversExtrinsic(const ExtrinsicResult& r) {
  test::CheckList checks;
  checks.expect(r.failures == 0, "failures: " + std::to_string(r.failures));
  // The bounds: 0.3 deg and 5 mm from a 2 deg / 2 cm start.
  checks.expectLess(r.rotation_error_deg, 0.3, "cam0 rotation error [deg]");
  checks.expectLess(r.translation_error_m, 0.005, "cam0 translation error [m]");
  return checks.result();
}

TEST(EstimatorOptions, EstimateExtrinsicRefinesAPerturbedMonoCamera) {
  const ExtrinsicResult r = runWithWrongExtrinsics(false, ExtrinsicMode::kRefine, 15.0);
  ASSERT_GT(r.start_rotation_error_deg, 1.9);
  ASSERT_GT(r.start_translation_error_m, 0.019);
  EXPECT_TRUE(recoversExtrinsic(r));
  // Fixed (estimate_extrinsic: 0), the same error stays where it is: the check above can fail.
  const ExtrinsicResult fixed = runWithWrongExtrinsics(false, ExtrinsicMode::kFixed, 3.0);
  EXPECT_NEAR(fixed.rotation_error_deg, r.start_rotation_error_deg, 1e-9);
}

// Stereo refines the rotation to the bound, not yet the translation (15 mm left of 20
// after 10 s, measured; mono reaches 3 mm on the same motion): open, docs/benchmarks.md.
TEST(EstimatorOptions, EstimateExtrinsicRefinesTheRotationOfAPerturbedStereoRig) {
  const ExtrinsicResult r = runWithWrongExtrinsics(true, ExtrinsicMode::kRefine, 10.0);
  EXPECT_EQ(r.failures, 0);
  EXPECT_LT(r.rotation_error_deg, 0.3);
  EXPECT_LT(r.translation_error_m, r.start_translation_error_m);
}

// ---- imu: 0 ---------------------------------------------------------------------------------

/// Rigid (6-DoF) alignment of the estimate onto the truth (the eval module's Umeyama): without
/// an IMU the estimator's world is its first frame, not gravity aligned. Returns the RMS
/// position error after it.
double rigidAte(const std::vector<Vector3d>& est, const std::vector<Vector3d>& truth) {
  const eval::Alignment a = eval::alignPositions(est, truth, eval::AlignmentKind::kSe3);
  double sq = 0.0;
  for (std::size_t i = 0; i < est.size(); ++i) sq += (a.apply(est[i]) - truth[i]).squaredNorm();
  return std::sqrt(sq / static_cast<double>(est.size()));
}

TEST(EstimatorOptions, VisualOnlyStereoTracksAndIsScored) {
  const test::SyntheticVio vio(noisyOptions(true, 10.0));
  EstimatorConfig c = configFor(vio, true);
  c.use_imu = false;
  const RunRecord r = runSequence(vio, c);
  ASSERT_FALSE(r.est.empty()) << "visual-only stereo never initialised";
  const double ate = rigidAte(r.est, r.truth);
  double path = 0.0;
  for (std::size_t i = 1; i < r.truth.size(); ++i) path += (r.truth[i] - r.truth[i - 1]).norm();
  std::printf("imu: 0 stereo: %zu of %zu frames tracked, ATE(SE3) %.4f m over a %.1f m path (%.2f %%), %d failures\n",
              r.est.size(), vio.frames.size(), ate, path, 100.0 * ate / path, r.failures);
  EXPECT_GT(r.est.size(), vio.frames.size() * 9 / 10);
  EXPECT_EQ(r.failures, 0);
  // Visual-only stereo odometry on clean geometry drifts by well under 1 % of the distance
  // travelled (KITTI-class stereo VO: ~1 %); its ATE must be below 0.5 % of the path.
  EXPECT_LT(ate, 0.005 * path);
}

// estimator.init.min_accel_std_stereo: a stereo-inertial window initialises only once its accelerations
// vary by that much (the harness's motion: about 1 m/s^2), and says why it waits.
TEST(EstimatorOptions, StereoInitialisationWaitsForExcitationWhenAsked) {
  const test::SyntheticVio vio(noisyOptions(true, 3.0));
  for (const double min_std : {0.05, 2.0}) {
    EstimatorConfig c = configFor(vio, true);
    c.init.min_accel_std_stereo = min_std;
    const RunRecord r = runSequence(vio, c);
    bool said_why = false;
    for (const EstimatorUpdate& u : r.updates) said_why |= u.event.find("too little excitation") != std::string::npos;
    if (min_std < 1.0) {
      EXPECT_GT(r.est.size(), vio.frames.size() / 2) << "min_accel_std_stereo " << min_std << ": did not initialise";
      EXPECT_FALSE(said_why) << "min_accel_std_stereo " << min_std;
    } else {
      EXPECT_TRUE(r.est.empty()) << "initialised although the window's accelerations vary by less than " << min_std;
      EXPECT_TRUE(said_why) << "no event says why the initialisation waits";
    }
  }
}

// estimator.stereo_beyond_anchor (issue 21: later cam1 matches repeat the cam0 track's drift):
// `none` keeps cam1 only at the anchor, `disparity` measures it against the same frame's cam0.
// Each must change the problem (the trajectory differs from VINS-Fusion's `reprojection`), and
// stereo must still track the 20 s sequence to its target.
TEST(EstimatorOptions, StereoBeyondAnchorModesChangeTheProblemAndStillTrack) {
  const test::SyntheticVio vio(noisyOptions(true, 20.0));
  std::vector<RunRecord> runs;
  const std::pair<StereoResiduals, const char*> modes[] = {{StereoResiduals::kReprojection, "reprojection"},
                                                           {StereoResiduals::kNone, "none"},
                                                           {StereoResiduals::kDisparity, "disparity"}};
  for (const auto& [mode, name] : modes) {
    EstimatorConfig c = configFor(vio, true);
    c.stereo_beyond_anchor = mode;
    runs.push_back(runSequence(vio, c));
    const RunRecord& r = runs.back();
    ASSERT_GT(r.est.size(), vio.frames.size() * 9 / 10) << name;
    const test::Alignment a = test::alignYawTranslation(r.est, r.truth);
    std::printf("stereo_beyond_anchor %s: ATE(4-DoF) %.4f m, %d failures\n", name, a.rmse, r.failures);
    EXPECT_EQ(r.failures, 0) << name;
    // The stereo target of the 20 s sequence (test_sliding_window: ATE <= 0.06 m), every way.
    EXPECT_LT(a.rmse, 0.06) << name;
  }
  for (std::size_t m = 1; m < runs.size(); ++m) {
    double largest = 0.0;
    const std::size_t n = std::min(runs[0].est.size(), runs[m].est.size());
    for (std::size_t i = 0; i < n; ++i) largest = std::max(largest, (runs[0].est[i] - runs[m].est[i]).norm());
    EXPECT_GT(largest, 1e-3) << modes[m].second << " changed nothing: the cam1 residuals are still VINS-Fusion's";
  }
}

// ---- the marginalisation prior's nullspace ------------------------------------------------

struct Direction {
  std::string name;
  Eigen::VectorXd v;
};

/// A global motion of the whole window in the prior's tangent coordinates: a translation `dp`
/// of the world and a small rotation `w` of the world about its origin (p -> p + w x p,
/// R -> Exp(w) R, i.e. dtheta = R^T w with right perturbations, v -> v + w x v). Biases,
/// extrinsics and td do not change.
Eigen::VectorXd globalMotion(const PriorInspection& prior, const Vector3d& dp, const Vector3d& w) {
  Eigen::VectorXd v = Eigen::VectorXd::Zero(prior.information.rows());
  for (const PriorInspection::Block& b : prior.blocks) {
    if (b.kind == PriorInspection::Kind::kPose) {
      const Vector3d p = b.x0.head<3>();
      const Eigen::Quaterniond q(b.x0[6], b.x0[3], b.x0[4], b.x0[5]);
      v.segment<3>(b.tangent_offset) = dp + w.cross(p);
      v.segment<3>(b.tangent_offset + 3) = q.conjugate() * w;
    } else if (b.kind == PriorInspection::Kind::kSpeedBias) {
      v.segment<3>(b.tangent_offset) = w.cross(Vector3d(b.x0.head<3>()));
    }
  }
  return v;
}

/// v^T H v / v^T v relative to the largest eigenvalue of H: 0 for a direction the prior has no
/// information on, 1 for its best-determined one.
double relativeInformation(const Eigen::MatrixXd& H, double lambda_max, const Eigen::VectorXd& v) {
  return v.dot(H * v) / v.squaredNorm() / lambda_max;
}

struct NullspaceCheck {
  double lambda_max = 0.0;
  Eigen::VectorXd eigenvalues;                              // ascending, relative to the largest
  std::vector<std::pair<std::string, double>> gauge, tilt;  // relative information of each direction
  double yaw_sigma_deg = 0.0, tilt_sigma_deg = 0.0;         // what the prior alone pins them to
};

/// The prior's information along the gauge directions of VIO (translations x, y, z, yaw) and
/// along the observable tilts (roll, pitch).
NullspaceCheck checkNullspace(const PriorInspection& prior, const char* name) {
  NullspaceCheck out;
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(prior.information);
  out.lambda_max = eig.eigenvalues()[eig.eigenvalues().size() - 1];
  out.eigenvalues = eig.eigenvalues() / out.lambda_max;
  const Eigen::MatrixXd& H = prior.information;
  auto rel = [&](const Eigen::VectorXd& v) { return relativeInformation(H, out.lambda_max, v); };
  const Eigen::VectorXd yaw = globalMotion(prior, Vector3d::Zero(), Vector3d::UnitZ());
  const Eigen::VectorXd roll = globalMotion(prior, Vector3d::Zero(), Vector3d::UnitX());
  const Eigen::VectorXd pitch = globalMotion(prior, Vector3d::Zero(), Vector3d::UnitY());
  out.gauge = {{"x", rel(globalMotion(prior, Vector3d::UnitX(), Vector3d::Zero()))},
               {"y", rel(globalMotion(prior, Vector3d::UnitY(), Vector3d::Zero()))},
               {"z", rel(globalMotion(prior, Vector3d::UnitZ(), Vector3d::Zero()))},
               {"yaw", rel(yaw)}};
  out.tilt = {{"roll", rel(roll)}, {"pitch", rel(pitch)}};
  // A rotation of the whole window by 1 rad: 1 / sqrt(information) is its standard deviation
  // under the prior alone.
  out.yaw_sigma_deg = 180.0 / M_PI / std::sqrt(std::max(yaw.dot(H * yaw), 1e-300));
  out.tilt_sigma_deg = 180.0 / M_PI /
                       std::sqrt(std::max(roll.dot(H * roll), pitch.dot(H * pitch)) > 0
                                     ? std::min(roll.dot(H * roll), pitch.dot(H * pitch))
                                     : 1e-300);
  std::printf(
      "%s: %zu blocks, dimension %ld; eigenvalues / largest: %.1e %.1e %.1e %.1e | %.1e %.1e; relative "
      "information x %.1e y %.1e z %.1e yaw %.1e | roll %.1e pitch %.1e; the prior alone pins yaw to %.3g deg, "
      "tilt to %.3g deg\n",
      name, prior.blocks.size(), static_cast<long>(H.rows()), out.eigenvalues[0], out.eigenvalues[1],
      out.eigenvalues[2], out.eigenvalues[3], out.eigenvalues[4], out.eigenvalues[5], out.gauge[0].second,
      out.gauge[1].second, out.gauge[2].second, out.gauge[3].second, out.tilt[0].second, out.tilt[1].second,
      out.yaw_sigma_deg, out.tilt_sigma_deg);
  return out;
}

/// The prior after the first keyframe marginalisation (when `at_seconds` < 0) or at the first
/// keyframe from `at_seconds` into the run.
PriorInspection priorOfARun(bool stereo, double at_seconds, bool first_estimate_jacobians) {
  const test::SyntheticVio vio(noisyOptions(stereo, std::max(at_seconds, 0.0) + 4.0));
  EstimatorConfig config = configFor(vio, stereo);
  config.first_estimate_jacobians = first_estimate_jacobians;
  SlidingWindowEstimator estimator(config);
  PriorInspection prior;
  drive(vio, estimator, [&](std::size_t f, const EstimatorUpdate& u) {
    if (secondsAt(vio, f) < at_seconds || u.status != EstimatorStatus::kTracking || !u.is_keyframe) return true;
    PriorInspection p = estimator.inspectPrior();
    for (const auto& b : p.blocks) {
      if (b.kind == PriorInspection::Kind::kPose) {
        prior = std::move(p);
        return false;
      }
    }
    return true;
  });
  return prior;
}

int poseBlocks(const PriorInspection& prior) {
  int n = 0;
  for (const auto& b : prior.blocks) n += b.kind == PriorInspection::Kind::kPose ? 1 : 0;
  return n;
}

// Every factor of the first marginalisation is linearised at one state: the four gauge
// directions of VIO must be in the prior's nullspace, to rounding. (The first prior has more
// null directions than these: one marginalised frame does not constrain every relative motion
// of the others.)
TEST(EstimatorOptions, FirstMarginalisationPriorHasExactlyTheFourUnobservableDirections) {
  for (const bool stereo : {true, false}) {
    const PriorInspection prior = priorOfARun(stereo, -1.0, /*first_estimate_jacobians=*/false);
    ASSERT_GE(poseBlocks(prior), 5) << (stereo ? "stereo" : "mono") << ": no prior spanning the window";
    const NullspaceCheck n = checkNullspace(prior, stereo ? "stereo, first prior" : "mono, first prior");
    test::CheckList checks;
    // 1e-12 of the largest eigenvalue: far above rounding (1e-16 x the condition), far below
    // any real constraint (the tilts, observable through gravity, below).
    for (const auto& [name, rel] : n.gauge) checks.expectLess(rel, 1e-12, name + " relative information");
    for (const auto& [name, rel] : n.tilt) checks.expectLess(1e-9, rel, name + " relative information (observable)");
    EXPECT_TRUE(checks.result()) << (stereo ? "stereo" : "mono");
  }
}

// 6 s into a run, after ~25 marginalisations, relinearising at the current estimates as
// VINS-Fusion does (first_estimate_jacobians: 0): position stays exactly unobservable (its
// direction does not depend on the state); yaw picks up the spurious information that
// re-linearising at newer estimates leaves (Dong-Si & Mourikis, ICRA 2011).
TEST(EstimatorOptions, RealWindowPriorKeepsPositionUnobservableAndYawNearlySo) {
  for (const bool stereo : {true, false}) {
    const PriorInspection prior = priorOfARun(stereo, 6.0, /*first_estimate_jacobians=*/false);
    ASSERT_GE(poseBlocks(prior), 5) << (stereo ? "stereo" : "mono") << ": no prior spanning the window";
    const NullspaceCheck n = checkNullspace(prior, stereo ? "stereo, prior at 6 s" : "mono, prior at 6 s");
    test::CheckList checks;
    for (int i = 0; i < 3; ++i) checks.expectLess(n.gauge[i].second, 1e-12, n.gauge[i].first + " relative information");
    // The spurious yaw information must stay small against the real tilt information: the
    // prior alone must leave yaw 30x less certain than tilt (information ratio below 1e-3).
    const double tilt = std::min(n.tilt[0].second, n.tilt[1].second);
    checks.expectLess(n.gauge[3].second, 1e-3 * tilt, "yaw relative information vs 1e-3 x the tilts'");
    EXPECT_TRUE(checks.result()) << (stereo ? "stereo" : "mono");
  }
}

// The same run with first_estimate_jacobians: 1: every factor marginalised onto the prior is
// linearised where the prior was, so after ~25 marginalisations yaw is as unobservable as
// position, to rounding, as in the first prior (measured 3e-16 stereo, 5e-14 mono; 2e-10 and
// 2e-7 without FEJ, the test above, which this threshold fails; still 2e-16 / 3e-16 at 12 s).
// Without FEJ the prior alone pins yaw to 1-5 deg within 6 s (docs/notes/benchmarks-log.md,
// "Difficult motion (issue 21)").
TEST(EstimatorOptions, FirstEstimateJacobiansKeepYawUnobservableAfterManyMarginalisations) {
  for (const bool stereo : {true, false}) {
    const char* name = stereo ? "stereo, prior at 6 s, FEJ" : "mono, prior at 6 s, FEJ";
    const PriorInspection prior = priorOfARun(stereo, 6.0, /*first_estimate_jacobians=*/true);
    ASSERT_GE(poseBlocks(prior), 5) << name << ": no prior spanning the window";
    const NullspaceCheck n = checkNullspace(prior, name);
    test::CheckList checks;
    for (const auto& [dir, rel] : n.gauge) checks.expectLess(rel, 1e-12, dir + " relative information");
    for (const auto& [dir, rel] : n.tilt) checks.expectLess(1e-9, rel, dir + " relative information (observable)");
    EXPECT_TRUE(checks.result()) << name;
  }
}

}  // namespace
}  // namespace supervins
