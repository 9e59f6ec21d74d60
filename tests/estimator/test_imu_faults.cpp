// Closed-loop tests of the estimator's handling of IMU faults on synthetic sequences: gaps in
// the stream (bridged or restarting), readings no sensor can produce, an IMU that starts late.
// Every run is compared with the same sequence without the fault.

#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <optional>
#include <vector>

#include <gtest/gtest.h>

#include "estimator_test_config.h"
#include "supervins/estimator/imu_buffer.h"
#include "supervins/estimator/sliding_window_estimator.h"
#include "support/check_list.h"
#include "synthetic_vio.h"
#include "trajectory_alignment.h"

namespace supervins {
namespace {

using Eigen::Vector3d;

EstimatorConfig configFor(const test::SyntheticVio& vio, bool stereo) {
  return test::deterministicConfigFor(vio, stereo);
}

test::SyntheticVioOptions optionsFor(bool stereo) {
  test::SyntheticVioOptions o;
  o.stereo = stereo;
  o.duration = 12.0;
  o.pixel_noise = 0.5;
  o.imu_noise = ImuNoise::fromDensities(2.0e-3, 1.7e-4, 3.0e-3, 2.0e-5, o.imu_rate);
  o.accel_bias = Vector3d(0.05, -0.08, 0.1);
  o.gyro_bias = Vector3d(0.003, -0.002, 0.004);
  return o;
}

/// A fault applied to the IMU stream: returns false to drop the sample, may change it.
using ImuFault = std::function<bool(double t_rel, ImuSample& sample)>;
/// A fault applied to the front end's output: may change the frame (e.g. empty it).
using FrameFault = std::function<void(double t_rel, FeatureFrame& frame)>;

struct FaultRun {
  std::vector<Vector3d> est, truth;  // tracked frames
  std::vector<double> t_rel;         // their times [s after the first frame]
  std::vector<EstimatorStatus> status;
  std::vector<double> status_t;
  EstimatorFaultCounts faults;
  int failures = 0;
  double first_pose_t = -1.0;
  double ate = 0.0;
  EstimatorStatus final_status = EstimatorStatus::kInitialising;

  /// Seconds from `after` until the status is tracking again (and stays so for 0.5 s); -1 if never.
  double trackingAgainAfter(double after) const {
    for (std::size_t i = 0; i < status.size(); ++i) {
      if (status_t[i] < after || status[i] != EstimatorStatus::kTracking) continue;
      bool stays = true;
      for (std::size_t j = i; j < status.size() && status_t[j] < status_t[i] + 0.5; ++j)
        stays = stays && status[j] == EstimatorStatus::kTracking;
      if (stays) return status_t[i] - after;
    }
    return -1.0;
  }
};

FaultRun run(const test::SyntheticVio& vio, const EstimatorConfig& config, const ImuFault& fault,
             const FrameFault& frame_fault = {}) {
  SlidingWindowEstimator estimator(config);
  FaultRun r;
  std::size_t next_imu = 0;
  const TimestampNs t0 = vio.frames.front().t;
  EstimatorStatus previous = EstimatorStatus::kInitialising;
  // As the pipeline does (EstimatorStage): a frame is processed once an IMU sample at or after
  // its time has arrived, or at the end of the data; during a hole in the stream frames wait.
  std::optional<TimestampNs> last_fed;
  std::size_t f = 0;
  auto feedUpTo = [&](TimestampNs t) {
    while (next_imu < vio.imu.size() && vio.imu[next_imu].t <= t) {
      ImuSample s = vio.imu[next_imu++];
      if (!fault || fault(toSeconds(s.t - t0), s)) {
        estimator.addImu(s);
        last_fed = s.t;
      }
    }
  };
  auto process = [&](std::size_t i) {
    FeatureFrame frame = vio.frames[i];
    const double t_rel = toSeconds(frame.t - t0);
    if (frame_fault) frame_fault(t_rel, frame);
    const EstimatorUpdate u = estimator.addFeatureFrame(frame);
    if (u.status == EstimatorStatus::kReinitialising && previous != EstimatorStatus::kReinitialising) ++r.failures;
    previous = u.status;
    r.status.push_back(u.status);
    r.status_t.push_back(t_rel);
    if (u.status == EstimatorStatus::kTracking) {
      if (r.first_pose_t < 0) r.first_pose_t = t_rel;
      r.est.push_back(u.T_world_body.p);
      r.truth.push_back(vio.truth[i].p);
      r.t_rel.push_back(t_rel);
    }
    r.faults = u.faults;
    r.final_status = u.status;
  };
  for (std::size_t arrived = 0; arrived < vio.frames.size(); ++arrived) {
    feedUpTo(vio.frames[arrived].t + kNsPerSecond / 20);
    while (f <= arrived && last_fed && *last_fed >= vio.frames[f].t) process(f++);
  }
  feedUpTo(std::numeric_limits<TimestampNs>::max());
  while (f < vio.frames.size()) process(f++);
  if (r.est.size() >= 3) r.ate = test::alignYawTranslation(r.est, r.truth).rmse;
  return r;
}

const test::SyntheticVio& sequence(bool stereo) {
  static const test::SyntheticVio mono(optionsFor(false)), both(optionsFor(true));
  return stereo ? both : mono;
}

const FaultRun& cleanRun(bool stereo) {
  static const FaultRun mono = run(sequence(false), configFor(sequence(false), false), {});
  static const FaultRun both = run(sequence(true), configFor(sequence(true), true), {});
  return stereo ? both : mono;
}

ImuFault gapAt(double begin, double length) {
  return [=](double t, ImuSample&) { return t < begin || t >= begin + length; };
}

void print(const char* name, const FaultRun& r, const FaultRun* clean) {
  std::printf("%s: ATE %.4f m (clean %.4f), failures %d, first pose %.2f s, bridged %d, restarts %d, "
              "longest gap %.3f s, dropped: %d non-finite %d out of range %d out of order, %d frames without IMU\n",
              name, r.ate, clean != nullptr ? clean->ate : -1.0, r.failures, r.first_pose_t, r.faults.imu_gaps_bridged,
              r.faults.imu_gap_restarts, r.faults.longest_imu_gap_s, r.faults.imu_non_finite,
              r.faults.imu_out_of_range, r.faults.imu_out_of_order, r.faults.frames_without_imu);
}

TEST(ImuBuffer, LongestHoleSeesGapsDropsAndTheEnds) {
  ImuBuffer b;
  for (int i = 0; i <= 10; ++i) b.add(ImuSample{i * 5'000'000LL, Vector3d::Zero(), Vector3d::Zero()});  // 0..50 ms
  // Regular 5 ms samples: the spacing.
  EXPECT_EQ(b.longestHole(2'000'000, 48'000'000), 5'000'000);
  // Beyond the last sample: the part of the interval after it.
  EXPECT_EQ(b.longestHole(45'000'000, 80'000'000), 30'000'000);
  // Before the first sample.
  ImuBuffer late;
  late.add(ImuSample{100'000'000LL, Vector3d::Zero(), Vector3d::Zero()});
  late.add(ImuSample{105'000'000LL, Vector3d::Zero(), Vector3d::Zero()});
  EXPECT_EQ(late.longestHole(40'000'000, 102'000'000), 60'000'000);
  // An interval inside one gap gets the gap's length.
  ImuBuffer gap;
  gap.add(ImuSample{0, Vector3d::Zero(), Vector3d::Zero()});
  gap.add(ImuSample{200'000'000LL, Vector3d::Zero(), Vector3d::Zero()});
  EXPECT_EQ(gap.longestHole(50'000'000, 100'000'000), 200'000'000);
  EXPECT_EQ(gap.longestHole(100'000'000, 100'000'000), 0);
}

class ImuFaults : public ::testing::TestWithParam<bool> {};

// A 100 ms hole while tracking is bridged: no failure, and the run stays as accurate as the
// clean one within a margin (before the fix the interpolated readings across the hole were
// integrated as if real: 5x the clean ATE in stereo, a lost run in mono).
TEST_P(ImuFaults, ShortGapIsBridgedWithoutFailure) {
  const bool stereo = GetParam();
  const test::SyntheticVio& vio = sequence(stereo);
  const EstimatorConfig config = configFor(vio, stereo);
  const FaultRun& clean = cleanRun(stereo);
  for (const double begin : {4.0, 7.3}) {
    const FaultRun r = run(vio, config, gapAt(begin, 0.1));
    print(stereo ? "stereo, 100 ms gap" : "mono, 100 ms gap", r, &clean);
    EXPECT_GE(r.faults.imu_gaps_bridged, 1);
    EXPECT_EQ(r.faults.imu_gap_restarts, 0);
    EXPECT_EQ(r.failures, 0);
    EXPECT_EQ(r.final_status, EstimatorStatus::kTracking);
    EXPECT_NEAR(r.faults.longest_imu_gap_s, 0.1, 0.011);
    EXPECT_LT(r.ate, std::max(2.0 * clean.ate, clean.ate + 0.01));
  }
}

// A 1 s hole while tracking is bridged too: the landmarks carry the pose across it (before the
// fix: "position jumped 117 m", re-initialisation, ATE 140x).
TEST_P(ImuFaults, OneSecondGapIsBridged) {
  const bool stereo = GetParam();
  const FaultRun& clean = cleanRun(stereo);
  const FaultRun r = run(sequence(stereo), configFor(sequence(stereo), stereo), gapAt(6.0, 1.0));
  print(stereo ? "stereo, 1 s gap" : "mono, 1 s gap", r, &clean);
  EXPECT_EQ(r.faults.imu_gaps_bridged, 1);
  EXPECT_EQ(r.faults.imu_gap_restarts, 0);
  EXPECT_EQ(r.failures, 0);
  EXPECT_EQ(r.final_status, EstimatorStatus::kTracking);
  EXPECT_LT(r.ate, std::max(2.0 * clean.ate, clean.ate + 0.01));
}

// A hole longer than imu_max_bridged_gap restarts the estimator explicitly: the frames across
// it are reported lost (re-initialising), never as tracked, and it tracks again soon after the
// hole's end with a metric, consistent window.
TEST_P(ImuFaults, LongerGapRestartsAndRecovers) {
  const bool stereo = GetParam();
  const test::SyntheticVio& vio = sequence(stereo);
  const FaultRun r = run(vio, configFor(vio, stereo), gapAt(5.0, 3.0));
  print(stereo ? "stereo, 3 s gap" : "mono, 3 s gap", r, nullptr);
  EXPECT_EQ(r.faults.imu_gap_restarts, 1);
  EXPECT_EQ(r.failures, 1);
  for (std::size_t i = 0; i < r.status.size(); ++i) {
    if (r.status_t[i] > 5.1 && r.status_t[i] < 8.0) {
      EXPECT_NE(r.status[i], EstimatorStatus::kTracking) << "a frame in the hole reported as tracked, t = " << r.status_t[i];
    }
  }
  const double recovery = r.trackingAgainAfter(8.0);
  std::printf("  tracking again %.2f s after the gap\n", recovery);
  EXPECT_GE(recovery, 0.0);
  // Stereo needs a full window (0.5 s); mono a window spanning init.min_window_span (1.8 s).
  EXPECT_LE(recovery, stereo ? 1.0 : 2.5);
  EXPECT_EQ(r.final_status, EstimatorStatus::kTracking);
  // The re-initialised segment on its own is metric and accurate.
  std::vector<Vector3d> est, truth;
  for (std::size_t i = 0; i < r.est.size(); ++i) {
    if (r.t_rel[i] > 8.0) {
      est.push_back(r.est[i]);
      truth.push_back(r.truth[i]);
    }
  }
  ASSERT_GE(est.size(), 20u);
  const test::Alignment after = test::alignYawTranslation(est, truth);
  std::printf("  ATE of the segment after recovery %.4f m (%zu poses)\n", after.rmse, est.size());
  EXPECT_LT(after.rmse, 0.05);
}

// Rows of 1e30 are dropped and counted; the run is as good as the clean one (before: positions
// ~1e28 m for the rest of the run, exit 0).
TEST_P(ImuFaults, AbsurdReadingsAreDroppedAndCounted) {
  const bool stereo = GetParam();
  const test::SyntheticVio& vio = sequence(stereo);
  const EstimatorConfig config = configFor(vio, stereo);
  const FaultRun& clean = cleanRun(stereo);
  int injected = 0;
  const FaultRun r = run(vio, config, [&](double t, ImuSample& s) {
    if (t >= 6.0 && t < 6.02) {
      s.accel.x() = 1e30;
      ++injected;
    }
    if (t >= 9.0 && t < 9.01) s.gyro.z() = std::numeric_limits<double>::quiet_NaN();
    return true;
  });
  print(stereo ? "stereo, absurd rows" : "mono, absurd rows", r, &clean);
  EXPECT_EQ(r.faults.imu_out_of_range, 4);
  EXPECT_EQ(r.faults.imu_non_finite, 2);
  EXPECT_EQ(r.failures, 0);
  EXPECT_LT(r.ate, std::max(1.5 * clean.ate, clean.ate + 0.005));
}

// An IMU that starts 5 s after the images: nothing is initialised from frames without IMU
// (before: "initialised stereo-inertial" at 0.5 s with zero IMU samples, 35 m off).
TEST_P(ImuFaults, LateImuIsWaitedFor) {
  const bool stereo = GetParam();
  const test::SyntheticVio& vio = sequence(stereo);
  const EstimatorConfig config = configFor(vio, stereo);
  const FaultRun& clean = cleanRun(stereo);
  const FaultRun r = run(vio, config, [](double t, ImuSample&) { return t >= 5.0; });
  print(stereo ? "stereo, IMU from 5 s" : "mono, IMU from 5 s", r, &clean);
  EXPECT_GE(r.first_pose_t, 5.0);
  EXPECT_GE(r.faults.frames_without_imu, 95);  // 20 Hz for 5 s, less the frames just before 5 s
  EXPECT_EQ(r.failures, 0);
  EXPECT_EQ(r.final_status, EstimatorStatus::kTracking);
  EXPECT_LT(r.ate, std::max(2.0 * clean.ate, clean.ate + 0.01));
}

/// The camera sees nothing from `begin` for `length` seconds (black, saturated or covered: the
/// front end gives empty frames); the tracks found afterwards are new ones, as a real front end's.
FrameFault blackoutAt(double begin, double length) {
  return [=](double t, FeatureFrame& frame) {
    if (t >= begin && t < begin + length) {
      frame.observations.clear();
    } else if (t >= begin + length) {
      for (FeatureObservation& o : frame.observations) o.id += 1'000'000;
    }
  };
}

// (A longer black-out is a failure and a re-initialisation: SlidingWindowEstimator.*RecoversFromABlackout.)

// Half a second without any feature while tracking is ridden out on the IMU: no failure, every
// frame keeps a tracked pose, and the accuracy stays near the clean run's (before: a failure after
// 10 frames without tracks and a monocular re-initialisation 2.25 s after the images came back,
// the fault benchmark's black_frames/saturated_frames rows).
TEST_P(ImuFaults, HalfSecondVisualBlackoutIsRiddenOutOnTheImu) {
  const bool stereo = GetParam();
  const test::SyntheticVio& vio = sequence(stereo);
  const FaultRun& clean = cleanRun(stereo);
  const FaultRun r = run(vio, configFor(vio, stereo), {}, blackoutAt(6.0, 0.5));
  print(stereo ? "stereo, 0.5 s black-out" : "mono, 0.5 s black-out", r, &clean);
  EXPECT_EQ(r.failures, 0);
  int frames_in_blackout = 0;
  for (std::size_t i = 0; i < r.status.size(); ++i) {
    if (r.status_t[i] >= clean.first_pose_t + 0.1) {
      EXPECT_EQ(r.status[i], EstimatorStatus::kTracking) << "t = " << r.status_t[i];
    }
    if (r.status_t[i] >= 6.0 && r.status_t[i] < 6.5) ++frames_in_blackout;
  }
  EXPECT_GE(frames_in_blackout, 9);
  EXPECT_EQ(r.final_status, EstimatorStatus::kTracking);
  EXPECT_LT(r.ate, std::max(2.0 * clean.ate, clean.ate + 0.01));
}

INSTANTIATE_TEST_SUITE_P(MonoAndStereo, ImuFaults, ::testing::Values(false, true),
                         [](const ::testing::TestParamInfo<bool>& p) { return p.param ? "Stereo" : "Mono"; });

}  // namespace
}  // namespace supervins
