// Closed-loop tests of SlidingWindowEstimator on synthetic sequences (mono and stereo with IMU):
// initialisation time, trajectory error over 20 s, gravity direction, monocular scale, and the
// handling of bad input.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "estimator_test_config.h"
#include "supervins/common/error.h"
#include "supervins/common/so3.h"
#include "supervins/estimator/sliding_window_estimator.h"
#include "support/check_list.h"
#include "synthetic_vio.h"
#include "trajectory_alignment.h"

namespace supervins {
namespace {

using Eigen::Vector3d;

EstimatorConfig configFor(const test::SyntheticVio& vio, bool stereo, const ImuNoise& noise) {
  EstimatorConfig c = test::deterministicConfigFor(vio, stereo);
  c.imu_noise = noise;
  return c;
}

struct RunResult {
  std::vector<EstimatorUpdate> updates;
  std::vector<Vector3d> est, truth;      // positions of the tracked frames
  double max_gravity_error_deg = 0.0;    // over the frames from 5 s on
  double init_gravity_error_deg = -1.0;  // at the first tracked frame
  double init_scale = -1.0;              // similarity scale of the first window vs truth
  double first_pose_time = -1.0;         // seconds after the first frame
  int failures = 0;
  double max_solve_ms = 0.0, mean_solve_ms = 0.0;
};

RunResult run(const test::SyntheticVio& vio, const EstimatorConfig& config) {
  SlidingWindowEstimator estimator(config);
  RunResult r;
  std::size_t next_imu = 0;
  double solve_sum = 0;
  int solves = 0;
  for (std::size_t f = 0; f < vio.frames.size(); ++f) {
    const FeatureFrame& frame = vio.frames[f];
    // The IMU up to 50 ms past the frame time (a front end hands over what has arrived; the
    // estimator needs readings up to frame time + td).
    while (next_imu < vio.imu.size() && vio.imu[next_imu].t <= frame.t + kNsPerSecond / 20) {
      estimator.addImu(vio.imu[next_imu++]);
    }
    EstimatorUpdate u = estimator.addFeatureFrame(frame);
    if (u.status == EstimatorStatus::kReinitialising && (r.updates.empty() || r.updates.back().status != u.status)) {
      ++r.failures;
    }
    if (u.status == EstimatorStatus::kTracking) {
      if (r.first_pose_time < 0) r.first_pose_time = toSeconds(frame.t - vio.frames.front().t);
      r.est.push_back(u.T_world_body.p);
      r.truth.push_back(vio.truth[f].p);
      // Gravity direction: the world's z axis seen from the body, estimate vs truth (world z is
      // up in both, so this is the tilt error and ignores the unobservable yaw).
      const Vector3d z_est = u.T_world_body.q.conjugate() * Vector3d::UnitZ();
      const Vector3d z_true = vio.truth[f].q.conjugate() * Vector3d::UnitZ();
      const double tilt = std::acos(std::clamp(z_est.dot(z_true), -1.0, 1.0)) * 180.0 / M_PI;
      if (r.init_gravity_error_deg < 0) {
        r.init_gravity_error_deg = tilt;
        // Scale of the initialised window: its keyframes against the truth at the same times.
        std::vector<Vector3d> est, truth;
        for (const WindowKeyframe& kf : u.window) {
          for (std::size_t g = 0; g < vio.truth.size(); ++g) {
            if (vio.truth[g].t == kf.t) {
              est.push_back(kf.T_world_body.p);
              truth.push_back(vio.truth[g].p);
            }
          }
        }
        if (est.size() >= 3) r.init_scale = test::alignYawTranslation(est, truth, true).scale;
      }
      if (toSeconds(frame.t - vio.frames.front().t) >= 5.0)
        r.max_gravity_error_deg = std::max(r.max_gravity_error_deg, tilt);
      if (u.timings.optimisation_ms > 0) {
        solve_sum += u.timings.optimisation_ms;
        ++solves;
        r.max_solve_ms = std::max(r.max_solve_ms, u.timings.optimisation_ms);
      }
    }
    r.updates.push_back(std::move(u));
  }
  r.mean_solve_ms = solves > 0 ? solve_sum / solves : 0.0;
  return r;
}

void report(const char* name, const RunResult& r, const test::Alignment& a) {
  std::printf(
      "%s: first pose after %.2f s (tilt error %.3f deg, window scale %.4f), %zu tracked frames, "
      "ATE(4-DoF) %.4f m, max tilt error after 5 s %.3f deg, failures %d, solve mean %.1f ms max %.1f ms\n",
      name, r.first_pose_time, r.init_gravity_error_deg, r.init_scale, r.est.size(), a.rmse, r.max_gravity_error_deg,
      r.failures, r.mean_solve_ms, r.max_solve_ms);
}

test::SyntheticVioOptions noisyOptionsFor(bool stereo) {
  return test::noisyVioOptions(stereo);
}

TEST(SlidingWindowEstimator, StereoInertialTracksNoiseFreeSequence) {
  test::SyntheticVioOptions o;
  o.stereo = true;
  o.duration = 10.0;
  const test::SyntheticVio vio(o);
  const RunResult r = run(vio, configFor(vio, true, ImuNoise{}));
  ASSERT_GT(r.est.size(), vio.frames.size() * 9 / 10);
  const test::Alignment a = test::alignYawTranslation(r.est, r.truth);
  report("stereo, noise-free", r, a);
  // Exact measurements: what remains is the solver stopping after max_num_iterations with a
  // tolerance-level residual; a centimetre is 100x what a correct estimator leaves.
  EXPECT_LT(a.rmse, 0.01);
  EXPECT_LT(r.init_gravity_error_deg, 0.1);
  EXPECT_LT(r.max_gravity_error_deg, 0.1);
  EXPECT_EQ(r.failures, 0);
}

TEST(SlidingWindowEstimator, StereoInertialTwentySecondsWithNoise) {
  const test::SyntheticVio vio(noisyOptionsFor(true));
  const RunResult r = run(vio, configFor(vio, true, ImuNoise{}));
  ASSERT_GT(r.est.size(), vio.frames.size() * 9 / 10);
  const test::Alignment a = test::alignYawTranslation(r.est, r.truth);
  report("stereo, noisy", r, a);
  // The target for stereo+IMU on the simulator's 60 s sequences is an ATE <= 0.06 m;
  // this 20 s sequence with clean geometry must meet it.
  EXPECT_LT(a.rmse, 0.06);
  EXPECT_LT(r.first_pose_time, 3.0);
  // The initialisation target: gravity direction within 1 deg. Over a short first
  // window the horizontal accelerometer bias (0.09 m/s^2 here) is indistinguishable from a tilt
  // of up to |b_a,horizontal| / g ~ 0.6 deg; once the body has rotated they separate, and
  // after 5 s the tilt must be down to noise (0.5 deg leaves 4x margin over the ~0.1 deg seen).
  EXPECT_LT(r.init_gravity_error_deg, 1.0);
  EXPECT_LT(r.max_gravity_error_deg, 0.5);
  EXPECT_EQ(r.failures, 0);
}

TEST(SlidingWindowEstimator, MonoInertialTwentySecondsWithNoise) {
  const test::SyntheticVio vio(noisyOptionsFor(false));
  const RunResult r = run(vio, configFor(vio, false, ImuNoise{}));
  ASSERT_GT(r.est.size(), vio.frames.size() * 8 / 10);
  const test::Alignment a = test::alignYawTranslation(r.est, r.truth);
  const test::Alignment s = test::alignYawTranslation(r.est, r.truth, true);
  report("mono, noisy", r, a);
  std::printf("  similarity scale of the whole run %.4f\n", s.scale);
  // The mono+IMU target on 60 s sequences: ATE <= 0.10 m; initialisation within 3 s
  // with the scale within 5 % and gravity within 1 deg (same tilt reasoning as for stereo).
  EXPECT_LT(a.rmse, 0.10);
  EXPECT_LT(r.first_pose_time, 3.0);
  EXPECT_NEAR(r.init_scale, 1.0, 0.05);
  EXPECT_LT(r.init_gravity_error_deg, 1.0);
  EXPECT_NEAR(s.scale, 1.0, 0.05);
  EXPECT_LT(r.max_gravity_error_deg, 0.5);
  EXPECT_EQ(r.failures, 0);
}

// `run --deterministic` and the node's unlimited mode: no wall-clock budget may remain, or the
// iteration count (and the trajectory) depends on the machine's load. The monocular SfM's 0.2 s
// was missed once: folder and bag runs of one sequence differed under load 6.
// window_times names every frame the window holds, initialising too (when `window` is empty):
// loop closure keeps those frames' images and features, since any of them may become a keyframe.
TEST(SlidingWindowEstimator, WindowTimesNameTheFramesTheWindowHoldsWhileInitialising) {
  test::SyntheticVioOptions o = noisyOptionsFor(false);
  o.duration = 8.0;
  const test::SyntheticVio vio(o);
  const EstimatorConfig config = configFor(vio, false, ImuNoise{});
  const RunResult r = run(vio, config);
  ASSERT_FALSE(r.est.empty()) << "mono initialises within 8 s";
  int initialising_with_times = 0;
  std::vector<TimestampNs> last_initialising;
  bool checked_first_window = false;
  for (const EstimatorUpdate& u : r.updates) {
    if (u.window_times.empty()) continue;
    EXPECT_TRUE(std::is_sorted(u.window_times.begin(), u.window_times.end()));
    EXPECT_EQ(u.window_times.back(), u.t) << "the newest frame is in the window";
    EXPECT_LE(u.window_times.size(), static_cast<std::size_t>(config.window_size) + 1);
    if (u.status != EstimatorStatus::kTracking) {
      ++initialising_with_times;
      EXPECT_TRUE(u.window.empty());
      last_initialising = u.window_times;
      continue;
    }
    for (const WindowKeyframe& kf : u.window) {
      EXPECT_TRUE(std::binary_search(u.window_times.begin(), u.window_times.end(), kf.t));
      // The first tracking window's keyframes were all named while initialising (but the newest).
      if (!checked_first_window && kf.t < u.t) {
        EXPECT_TRUE(std::binary_search(last_initialising.begin(), last_initialising.end(), kf.t)) << kf.t;
      }
    }
    checked_first_window = true;
  }
  EXPECT_GT(initialising_with_times, 5);
  EXPECT_TRUE(checked_first_window);
}

TEST(SlidingWindowEstimator, WithoutTimeBudgetsLiftsEveryWallClockBudget) {
  EstimatorConfig c;
  c.solver_threads = 2;
  const EstimatorConfig u = c.withoutTimeBudgets();
  EXPECT_GE(u.max_solver_time, 100.0);
  EXPECT_GE(u.init.max_ba_seconds, 100.0);
  EXPECT_GE(u.init.sfm_ba_seconds, 100.0);
  EXPECT_EQ(u.solver_threads, 1);
  EXPECT_NO_THROW(u.validate());
  // Everything else is the configuration's own.
  EXPECT_EQ(u.max_num_iterations, c.max_num_iterations);
  EXPECT_EQ(u.init.max_ba_iterations, c.init.max_ba_iterations);
}

TEST(SlidingWindowEstimator, RejectsBadInput) {
  const test::SyntheticVio vio(test::SyntheticVioOptions{.duration = 1.0});
  SlidingWindowEstimator estimator(configFor(vio, false, ImuNoise{}));
  estimator.addImu(vio.imu[0]);
  // Samples no working IMU produces are dropped and counted, not fatal (test_imu_faults.cpp).
  estimator.addImu(vio.imu[0]);  // repeated time stamp
  ImuSample nan_sample = vio.imu[1];
  nan_sample.accel.x() = std::nan("");
  estimator.addImu(nan_sample);
  estimator.addImu(vio.imu[1]);
  const EstimatorUpdate first = estimator.addFeatureFrame(vio.frames[0]);
  EXPECT_EQ(first.faults.imu_out_of_order, 1);
  EXPECT_EQ(first.faults.imu_non_finite, 1);
  EXPECT_THROW(estimator.addFeatureFrame(vio.frames[0]), InputError);  // time does not increase
  FeatureFrame bad = vio.frames[1];
  bad.observations.at(0).xy.x() = std::numeric_limits<double>::infinity();
  EXPECT_THROW(estimator.addFeatureFrame(bad), InputError);

  EstimatorConfig c = configFor(vio, false, ImuNoise{});
  c.num_cameras = 3;
  EXPECT_THROW(SlidingWindowEstimator{c}, ConfigError);
  c = configFor(vio, false, ImuNoise{});
  c.T_body_cam[0].linear() *= 2.0;
  try {
    SlidingWindowEstimator e(c);
    ADD_FAILURE() << "a scaled rotation must be rejected";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("body_T_cam0"), std::string::npos) << e.what();
  }
}

// ---- failure and recovery -------------------------------------------------------------------

struct RecoveryResult {
  int failures = 0, recoveries = 0;
  std::string failure_event, recovery_event;
  double recovered_after = -1.0;  // seconds after the blackout ends
  // Largest jump between consecutive output poses beyond the true motion between them [m], and
  // when it happened [s from the start].
  double max_step = 0.0, max_step_t = -1.0;
  double max_error_after = 0.0;  // position error after recovery, in the frame fitted before it [m]
  double pre_failure_ate = 0.0;
};

RecoveryResult runWithBlackout(bool stereo, double duration, double blackout_begin, double blackout_end) {
  test::SyntheticVioOptions o = noisyOptionsFor(stereo);
  o.duration = duration;
  o.blackout_begin = blackout_begin;
  o.blackout_end = blackout_end;
  const test::SyntheticVio vio(o);
  const RunResult r = run(vio, configFor(vio, stereo, ImuNoise{}));
  RecoveryResult out;
  std::vector<Vector3d> est_before, truth_before;
  EstimatorStatus previous = EstimatorStatus::kInitialising;
  for (std::size_t f = 0; f < r.updates.size(); ++f) {
    const EstimatorUpdate& u = r.updates[f];
    const double ts = toSeconds(u.t - vio.frames.front().t);
    if (u.status == EstimatorStatus::kReinitialising && previous != EstimatorStatus::kReinitialising) {
      ++out.failures;
      out.failure_event = u.event;
    }
    if (u.status == EstimatorStatus::kTracking && previous == EstimatorStatus::kReinitialising) {
      ++out.recoveries;
      out.recovery_event = u.event;
      out.recovered_after = ts - blackout_end;
    }
    previous = u.status;
    if (!u.has_pose) continue;
    if (out.failures == 0) {
      est_before.push_back(u.T_world_body.p);
      truth_before.push_back(vio.truth[f].p);
    }
  }
  const test::Alignment a = test::alignYawTranslation(est_before, truth_before);
  out.pre_failure_ate = a.rmse;
  const Eigen::Matrix3d R = Eigen::AngleAxisd(a.yaw, Vector3d::UnitZ()).toRotationMatrix();
  std::size_t last = r.updates.size();  // the previous frame with a pose
  for (std::size_t f = 0; f < r.updates.size(); ++f) {
    const EstimatorUpdate& u = r.updates[f];
    if (!u.has_pose) continue;
    if (last < r.updates.size()) {
      const Vector3d step = R * (u.T_world_body.p - r.updates[last].T_world_body.p);
      const double excess = (step - (vio.truth[f].p - vio.truth[last].p)).norm();
      if (excess > out.max_step) {
        out.max_step = excess;
        out.max_step_t = toSeconds(u.t - vio.frames.front().t);
      }
    }
    last = f;
    if (toSeconds(u.t - vio.frames.front().t) < blackout_begin) continue;
    out.max_error_after = std::max(out.max_error_after, (R * u.T_world_body.p + a.translation - vio.truth[f].p).norm());
  }
  std::printf(
      "%s blackout [%.1f, %.1f) s: failures %d (\"%s\"), recoveries %d after %.2f s (\"%s\"), ATE before %.3f m, "
      "max error from the failure on %.3f m, max step beyond the true motion %.3f m at %.2f s\n",
      stereo ? "stereo" : "mono", blackout_begin, blackout_end, out.failures, out.failure_event.c_str(), out.recoveries,
      out.recovered_after, out.recovery_event.c_str(), out.pre_failure_ate, out.max_error_after, out.max_step,
      out.max_step_t);
  return out;
}

::testing::AssertionResult recoveredWithin(const RecoveryResult& r, double max_error) {
  test::CheckList checks;
  checks.expect(r.failures == 1, "failures: " + std::to_string(r.failures) + ", expected 1");
  checks.expect(r.failure_event.find("failure") != std::string::npos, "failure event: '" + r.failure_event + "'");
  checks.expect(r.recoveries == 1, "recoveries: " + std::to_string(r.recoveries) + ", expected 1");
  checks.expect(r.recovery_event.find("re-initialised") != std::string::npos,
                "recovery event: '" + r.recovery_event + "'");
  // Re-initialisation needs a new window (stereo: 11 frames, mono: a 1.8 s span): within 3 s
  // of the features coming back, as for the first initialisation.
  checks.expectLess(0.0, r.recovered_after, "recovered after [s] (must be positive)");
  checks.expectLess(r.recovered_after, 3.0, "recovered after [s]");
  // The output stays continuous: between consecutive frames the estimate moves as the body
  // does, give or take 0.05 m (the dead-reckoning drift absorbed when re-anchoring; a tracking
  // frame's own step error is ~1 cm: velocity error ~0.05 m/s x 50 ms plus pose noise).
  checks.expectLess(r.max_step, 0.05, "largest step [m] (at " + std::to_string(r.max_step_t) + " s)");
  checks.expectLess(r.max_error_after, max_error, "largest error after recovery [m]");
  return checks.result();
}

TEST(SlidingWindowEstimator, MonoRecoversFromABlackoutWithAContinuousTrajectory) {
  // 1.5 s of darkness: beyond failure.max_seconds_without_tracks (1 s; shorter black-outs are
  // ridden out on the IMU, ImuFaults.HalfSecondVisualBlackoutIsRiddenOutOnTheImu).
  const RecoveryResult r = runWithBlackout(false, 14.0, 6.0, 7.5);
  // Dead reckoning covers ~0.5 s of darkness after the failure plus ~2.3 s of re-initialisation. With the biases
  // known to ~0.02 m/s^2 and the tilt to ~0.1 deg (what the window reaches before the failure,
  // see the 20 s tests), 3.3 s of IMU integration drift by 1/2 (0.02 + 9.81 * 0.0017) * 3.3^2
  // ~ 0.2 m, plus velocity error x time (0.02 m/s x 3.3 s); 0.4 m bounds that with margin.
  EXPECT_TRUE(recoveredWithin(r, 0.4));
}

TEST(SlidingWindowEstimator, StereoRecoversFromABlackoutWithAContinuousTrajectory) {
  const RecoveryResult r = runWithBlackout(true, 12.0, 6.0, 7.5);  // beyond the 1 s without tracks
  // ~1.5 s of dead reckoning: ~0.05 m by the same budget; 0.2 m bounds it.
  EXPECT_TRUE(recoveredWithin(r, 0.2));
}

}  // namespace
}  // namespace supervins
