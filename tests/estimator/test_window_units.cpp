// The units the sliding-window estimator is built from, each on its own: the window state's
// slides, the problem builder's packing of the state into parameter blocks, and the failure
// monitor's checks and recovery state.

#include <cmath>
#include <string>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "support/check_list.h"
#include "supervins/estimator/failure_monitor.h"
#include "supervins/estimator/feature_manager.h"
#include "supervins/estimator/imu_stream.h"
#include "supervins/estimator/window_problem.h"
#include "supervins/estimator/window_state.h"

namespace supervins {
namespace {

using Eigen::Quaterniond;
using Eigen::Vector3d;
using test::CheckList;

/// A distinct state per slot: slot k at t = k s, position (k, 2k, 3k), yaw 0.1 k, velocity
/// (k, 0, 0), biases 0.01 k, and an interval of k + 1 IMU steps of 5 ms.
void fillWindow(WindowState& state, int count) {
  for (int k = 0; k < count; ++k) {
    const int slot = state.append();
    FrameState& s = state.frame(slot);
    s.t = fromSeconds(static_cast<double>(k));
    s.T_world_body.p = Vector3d(k, 2.0 * k, 3.0 * k);
    s.T_world_body.q = Quaterniond(Eigen::AngleAxisd(0.1 * k, Vector3d::UnitZ()));
    s.velocity = Vector3d(k, 0.0, 0.0);
    s.accel_bias = Vector3d::Constant(0.01 * k);
    s.gyro_bias = Vector3d::Constant(0.001 * k);
    ImuPreintegration& pre = state.preintegration(slot);
    pre.reset(ImuNoise{}, Vector3d(0.0, 0.0, 9.81), Vector3d::Zero(), Vector3d::Zero(), Vector3d::Zero());
    for (int i = 0; i <= k; ++i) pre.integrate(0.005, Vector3d(0.0, 0.0, 9.81), Vector3d::Zero());
    state.setImuOk(slot, k != 2);
  }
}

/// Slot `slot` holds what fillWindow put into slot `original`.
::testing::AssertionResult holdsOriginal(const WindowState& state, int slot, int original) {
  CheckList check;
  const FrameState& s = state.frame(slot);
  const std::string what = "slot " + std::to_string(slot);
  check.expect(s.t == fromSeconds(static_cast<double>(original)), what + ": time");
  check.expect(s.T_world_body.p == Vector3d(original, 2.0 * original, 3.0 * original), what + ": position");
  check.expect(s.velocity.x() == original, what + ": velocity");
  check.expect(s.accel_bias.x() == 0.01 * original, what + ": accelerometer bias");
  return check.result();
}

TEST(WindowState, SlideOldestMovesEverySlotDownWithItsInterval) {
  WindowState state(6);
  fillWindow(state, 6);
  ASSERT_TRUE(state.full());
  state.slideOldest();
  EXPECT_EQ(state.count(), 5);
  for (int k = 0; k < 5; ++k) {
    EXPECT_TRUE(holdsOriginal(state, k, k + 1));
    // The interval travels with its frame: slot k's has k + 2 steps.
    EXPECT_NEAR(state.preintegration(k).sumDt(), 0.005 * (k + 2), 1e-12) << "slot " << k;
    EXPECT_EQ(state.imuOk(k), k + 1 != 2) << "slot " << k;
  }
}

TEST(WindowState, SlideSecondNewestAppendsItsIntervalToTheNewest) {
  WindowState state(6);
  fillWindow(state, 6);
  const double leaving = state.preintegration(4).sumDt(), newest = state.preintegration(5).sumDt();
  state.slideSecondNewest();
  EXPECT_EQ(state.count(), 5);
  for (int k = 0; k < 4; ++k) EXPECT_TRUE(holdsOriginal(state, k, k));
  EXPECT_TRUE(holdsOriginal(state, 4, 5));
  // The newest frame's interval now starts at the frame before the one that left.
  EXPECT_NEAR(state.preintegration(4).sumDt(), leaving + newest, 1e-12);
}

TEST(WindowState, AnIntervalAcrossAGapStaysMarkedWhenFramesMerge) {
  WindowState state(4);
  fillWindow(state, 4);  // slot 2's interval crosses a gap
  state.slideSecondNewest();  // slot 3 merges into slot 2
  EXPECT_FALSE(state.imuOk(2));
  EXPECT_FALSE(state.imuFactorUsable(2));
  EXPECT_TRUE(state.imuFactorUsable(1));
}

TEST(WindowState, GeometryReadsTheCurrentPosesAndExtrinsics) {
  WindowState state(3);
  fillWindow(state, 3);
  state.bodyCamera(0).p = Vector3d(0.1, 0.0, 0.0);
  const WindowGeometry g = state.geometry();
  // Camera 0 of slot 2: body at (2, 4, 6) yawed by 0.2 rad, camera 0.1 m along body x.
  const Vector3d expected = Vector3d(2.0, 4.0, 6.0) + 0.1 * Vector3d(std::cos(0.2), std::sin(0.2), 0.0);
  EXPECT_LT((g.cameraPosition(2, 0) - expected).norm(), 1e-12);
}

// ---- the problem builder's packing ---------------------------------------------------------

::testing::AssertionResult sameStates(const WindowState& a, const WindowState& b, double tolerance) {
  CheckList check;
  for (int k = 0; k < a.count(); ++k) {
    const FrameState& x = a.frame(k);
    const FrameState& y = b.frame(k);
    const std::string what = "slot " + std::to_string(k);
    check.expectNear((x.T_world_body.p - y.T_world_body.p).norm(), 0.0, tolerance, what + ": position");
    check.expectNear(x.T_world_body.q.angularDistance(y.T_world_body.q), 0.0, tolerance, what + ": orientation");
    check.expectNear((x.velocity - y.velocity).norm(), 0.0, tolerance, what + ": velocity");
    check.expectNear((x.accel_bias - y.accel_bias).norm(), 0.0, tolerance, what + ": accelerometer bias");
    check.expectNear((x.gyro_bias - y.gyro_bias).norm(), 0.0, tolerance, what + ": gyroscope bias");
  }
  return check.result();
}

/// A window of 5 slots packed into parameter blocks, and a second, identical one to compare with.
struct PackingFixture : ::testing::Test {
  PackingFixture() : features(config), state(5), copy(5), para(5) {
    fillWindow(state, 5);
    fillWindow(copy, 5);
    para.pack(state, features, 1);
  }
  EstimatorConfig config;
  FeatureManager features;
  WindowState state, copy;
  WindowParameters para;
};

TEST_F(PackingFixture, PackThenUnpackGivesTheStateBack) {
  EXPECT_EQ(para.pose[3][0], 3.0);
  EXPECT_EQ(para.speed_bias[3][0], 3.0);  // v.x
  EXPECT_EQ(para.speed_bias[3][3], 0.03);  // ba.x
  // Disturb the state (all but the oldest frame's pose, the gauge): unpacking must restore it
  // from the blocks alone.
  for (int k = 0; k < 5; ++k) {
    FrameState& s = copy.frame(k);
    if (k > 0) s.T_world_body.p.x() += 1.0;
    if (k > 0) s.T_world_body.q = Quaterniond(Eigen::AngleAxisd(0.5, Vector3d::UnitX())) * s.T_world_body.q;
    s.velocity.y() -= 2.0;
    s.accel_bias.z() += 0.1;
    s.gyro_bias.x() += 0.01;
  }
  para.unpack(copy, features, 1, true);
  EXPECT_TRUE(sameStates(copy, state, 1e-12));
}

TEST_F(PackingFixture, UnpackHoldsTheOldestFramesYawAndPosition) {
  // A solve that moved the whole window along the IMU problem's null space (yaw about z and a
  // translation) comes back where it was.
  const Quaterniond yaw(Eigen::AngleAxisd(0.3, Vector3d::UnitZ()));
  const Vector3d shift(0.5, -1.0, 0.2);
  for (int k = 0; k < 5; ++k) {
    Eigen::Map<Vector3d> p(para.pose[k].data());
    Eigen::Map<Quaterniond> q(para.pose[k].data() + 3);
    p = yaw * p + shift;
    q = yaw * q;
    Eigen::Map<Vector3d> v(para.speed_bias[k].data());
    v = yaw * v;
  }
  para.unpack(state, features, 1, true);
  EXPECT_TRUE(sameStates(state, copy, 1e-9));
  // Without the hold (visual-only) the moved poses are taken as they are.
  para.unpack(state, features, 1, false);
  EXPECT_NEAR((state.frame(0).T_world_body.p - shift).norm(), 0.0, 1e-12);
}

TEST(WindowParameters, ShiftedBlockMovesOnlyTheSlotsAboveTheLeavingOne) {
  WindowParameters para(5);
  EXPECT_EQ(para.shiftedBlock(para.pose[3].data(), 0, 5), para.pose[2].data());
  EXPECT_EQ(para.shiftedBlock(para.speed_bias[4].data(), 3, 5), para.speed_bias[3].data());
  EXPECT_EQ(para.shiftedBlock(para.pose[2].data(), 3, 5), para.pose[2].data());
  EXPECT_EQ(para.shiftedBlock(para.td.data(), 0, 5), para.td.data());
}

// ---- the failure monitor -------------------------------------------------------------------

struct MonitorFixture : ::testing::Test {
  MonitorFixture() : features(config), state(3), monitor(config) {
    config.failure.min_tracked_features = 0;  // no tracks needed: the checks below are on the state
    fillWindow(state, 3);
  }
  EstimatorConfig config;
  FeatureManager features;
  WindowState state;
  FailureMonitor monitor;
};

TEST_F(MonitorFixture, AcceptsAStateWithinTheBounds) {
  EXPECT_EQ(monitor.detect(state, 2, features), "");
}

TEST_F(MonitorFixture, FlagsTooLargeBiases) {
  state.frame(2).accel_bias = Vector3d(config.failure.max_accel_bias + 0.1, 0.0, 0.0);
  EXPECT_NE(monitor.detect(state, 2, features).find("accelerometer bias"), std::string::npos);
  state.frame(2).accel_bias.setZero();
  state.frame(2).gyro_bias = Vector3d(0.0, 0.0, config.failure.max_gyro_bias + 0.1);
  EXPECT_NE(monitor.detect(state, 2, features).find("gyroscope bias"), std::string::npos);
}

TEST_F(MonitorFixture, FlagsAJumpFromTheLastOutput) {
  monitor.recordOutput(state.frame(1));
  EXPECT_EQ(monitor.detect(state, 1, features), "");
  state.frame(2).T_world_body.p = state.frame(1).T_world_body.p + Vector3d(config.failure.max_translation_jump + 0.1, 0, 0);
  state.frame(2).T_world_body.q = state.frame(1).T_world_body.q;
  EXPECT_NE(monitor.detect(state, 2, features).find("position jumped"), std::string::npos);
}

TEST_F(MonitorFixture, FlagsTooFewTracksOnlyAfterTheAllowedTime) {
  config.failure.min_tracked_features = 1;  // the window has no tracks at all
  for (int k = 0; k < 3; ++k) state.frame(k).t = fromSeconds(0.5 * config.failure.max_seconds_without_tracks * k);
  EXPECT_EQ(monitor.detect(state, 0, features), "");
  EXPECT_EQ(monitor.detect(state, 1, features), "");
  state.frame(2).t += fromSeconds(0.01);
  EXPECT_NE(monitor.detect(state, 2, features).find("tracked landmarks"), std::string::npos);
}

TEST_F(MonitorFixture, RecoveryStartsFromTheLastOutputAndDropsInsaneBiases) {
  FrameState last = state.frame(1);
  last.accel_bias = Vector3d(config.failure.max_accel_bias * 2.0, 0.0, 0.0);
  monitor.recordOutput(last);
  const std::string event = monitor.enter("test", last.t + fromSeconds(1.0), nullptr, state);
  EXPECT_NE(event.find("re-initialising"), std::string::npos);
  EXPECT_TRUE(monitor.reinitialising());
  // No interval (an IMU gap): carried at constant velocity (1, 0, 0) m/s for 1 s.
  EXPECT_NEAR((monitor.deadReckoning().T_world_body.p - (last.T_world_body.p + Vector3d(1.0, 0.0, 0.0))).norm(), 0.0,
              1e-12);
  EXPECT_TRUE(monitor.initialAccelBias().isZero());
  EXPECT_TRUE(monitor.deadReckoning().accel_bias.isZero());
  monitor.recovered();
  EXPECT_FALSE(monitor.reinitialising());
}

TEST_F(MonitorFixture, ImplausibleStatesAreRecognised) {
  FrameState s = state.frame(0);
  EXPECT_TRUE(monitor.plausible(s));
  s.velocity = Vector3d(config.failure.max_speed * 2.0, 0.0, 0.0);
  EXPECT_FALSE(monitor.plausible(s));
  s.velocity = Vector3d(std::nan(""), 0.0, 0.0);
  EXPECT_FALSE(monitor.plausible(s));
}

// ---- the IMU stream ------------------------------------------------------------------------

ImuSample imuSample(double t_s, double accel_z = 9.81) {
  ImuSample s;
  s.t = fromSeconds(t_s);
  s.accel = Vector3d(0.0, 0.0, accel_z);
  s.gyro = Vector3d::Zero();
  return s;
}

TEST(ImuStream, DropsWhatNoWorkingImuProducesAndCountsIt) {
  EstimatorImuFaultConfig config;
  ImuStream stream(config);
  EstimatorFaultCounts faults;
  stream.add(imuSample(0.0), faults);
  stream.add(imuSample(0.005, std::nan("")), faults);
  stream.add(imuSample(0.010, 2.0 * config.accel_range), faults);
  stream.add(imuSample(0.0), faults);  // not after the previous one
  stream.add(imuSample(0.015), faults);
  EXPECT_EQ(faults.imu_non_finite, 1);
  EXPECT_EQ(faults.imu_out_of_range, 1);
  EXPECT_EQ(faults.imu_out_of_order, 1);
  EXPECT_TRUE(stream.covers(fromSeconds(0.01)));
  EXPECT_FALSE(stream.covers(fromSeconds(-0.01)));
}

TEST(ImuStream, LearnsTheGapFromTheSamplePeriodAndIntegratesFrameToFrame) {
  EstimatorImuFaultConfig config;
  ImuStream stream(config);
  EstimatorFaultCounts faults;
  for (int i = 0; i <= 200; ++i) stream.add(imuSample(0.005 * i), faults);  // 200 Hz for 1 s
  EXPECT_EQ(stream.gapThreshold(), fromSeconds(config.max_gap_periods * 0.005));
  ImuPreintegration pre;
  stream.integrateTo(fromSeconds(0.1), ImuNoise{}, Vector3d::Zero(), Vector3d::Zero(), pre);
  EXPECT_TRUE(stream.hasPrevious());
  EXPECT_EQ(pre.sumDt(), 0.0);  // the first frame: an empty interval
  stream.integrateTo(fromSeconds(0.35), ImuNoise{}, Vector3d::Zero(), Vector3d::Zero(), pre);
  EXPECT_NEAR(pre.sumDt(), 0.25, 1e-9);
  EXPECT_LE(stream.holeBefore(fromSeconds(0.5)), stream.gapThreshold());
  stream.reset();
  EXPECT_FALSE(stream.hasPrevious());
  EXPECT_FALSE(stream.covers(fromSeconds(0.5)));
}

}  // namespace
}  // namespace supervins
