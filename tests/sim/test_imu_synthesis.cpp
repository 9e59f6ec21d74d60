// IMU synthesis: integrating the noise-free measurements reproduces the ground truth within a
// bound derived from the integration scheme and the motion's own derivatives; the noise has
// the configured densities; the output is a pure function of the seed.

#include <cmath>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "supervins/common/so3.h"
#include "supervins/io/trajectory_io.h"
#include "supervins/sim/imu_synthesizer.h"
#include "supervins/sim/procedural_path.h"
#include "support/check_list.h"
#include "support/test_support.h"

namespace supervins::sim {
namespace {

constexpr double kGravity = 9.81;

struct IntegrationResult {
  double rotation_error = 0.0;  ///< rad, at the end
  double velocity_error = 0.0;  ///< m/s
  double position_error = 0.0;  ///< m
};

/// Strapdown integration of 200 Hz samples from the true initial state:
///   R_{k+1} = R_k Exp(dt (w_k + w_{k+1}) / 2)                         (trapezoid on omega)
///   a_k = R_k f_k + g
///   v_{k+1} = v_k + dt (a_k + a_{k+1}) / 2                            (trapezoid)
///   p_{k+1} = p_k + dt v_k + dt^2 (2 a_k + a_{k+1}) / 6               (exact for linear a)
IntegrationResult integrate(const SyntheticImu& imu, double dt) {
  const Eigen::Vector3d g(0.0, 0.0, -kGravity);
  const auto& gt = imu.ground_truth;
  Eigen::Quaterniond q = gt.front().pose.q;
  Eigen::Vector3d v = gt.front().velocity;
  Eigen::Vector3d p = gt.front().pose.p;
  for (std::size_t k = 0; k + 1 < imu.samples.size(); ++k) {
    const auto& s0 = imu.samples[k];
    const auto& s1 = imu.samples[k + 1];
    const Eigen::Quaterniond q1 = (q * so3::exp(Eigen::Vector3d(0.5 * dt * (s0.gyro + s1.gyro)))).normalized();
    const Eigen::Vector3d a0 = q * s0.accel + g;
    const Eigen::Vector3d a1 = q1 * s1.accel + g;
    p += dt * v + dt * dt * (2.0 * a0 + a1) / 6.0;
    v += 0.5 * dt * (a0 + a1);
    q = q1;
  }
  IntegrationResult r;
  r.rotation_error = so3::angleBetween(q, gt.back().pose.q);
  r.velocity_error = (v - gt.back().velocity).norm();
  r.position_error = (p - gt.back().pose.p).norm();
  return r;
}

/// The bound on the integration error, accumulated step by step from the leading error terms
/// of the scheme above (higher-order terms are O(dt |omega|) ~ 1 % smaller; the factor 1.5
/// covers them). With M_k the maxima of the named quantities over step k:
///  - rotation: the trapezoid on omega errs by dt^3/12 |omega''|, and the coning (Magnus
///    commutator) term it ignores is dt^3/12 |omega x omega'|:
///      e_R(k+1) = e_R(k) + dt^3/12 M_k(|omega''| + |omega| |omega'|)
///  - velocity: the trapezoid on a = p'' errs by dt^3/12 |p''''|, and the rotation error turns
///    the specific force:  e_v(k+1) = e_v(k) + dt^3/12 M_k|p''''| + dt M_k|f| e_R(k+1)
///  - position: the rule is exact for linear a and errs by dt^4/24 |p''''| otherwise, on top of
///    the velocity and rotation errors it integrates:
///      e_p(k+1) = e_p(k) + dt e_v(k+1) + dt^4/24 M_k|p''''| + dt^2/2 M_k|f| e_R(k+1)
/// The maxima come from the splines' derivatives at 6 instants per step (omega'' by central
/// differences of the analytic omega').
IntegrationResult derivedBound(const BodyMotion& motion, std::size_t steps, double dt) {
  const double h = 1e-5;
  double e_r = 0.0, e_v = 0.0, e_p = 0.0;
  for (std::size_t k = 0; k < steps; ++k) {
    double m_w = 0.0, m_p4 = 0.0, m_f = 0.0;
    for (int i = 0; i <= 5; ++i) {
      const double t = (static_cast<double>(k) + i / 5.0) * dt;
      const BodyState s = motion.state(t);
      const Eigen::Vector3d w1 = motion.angularAcceleration(t);
      const Eigen::Vector3d w2 = (motion.angularAcceleration(t + h) - motion.angularAcceleration(t - h)) / (2.0 * h);
      m_w = std::max(m_w, w2.norm() + s.angular_velocity.norm() * w1.norm());
      m_p4 = std::max(m_p4, motion.positionDerivative(t, 4).norm());
      m_f = std::max(m_f, (s.acceleration - Eigen::Vector3d(0.0, 0.0, -kGravity)).norm());
    }
    e_r += dt * dt * dt / 12.0 * m_w;
    e_v += dt * dt * dt / 12.0 * m_p4 + dt * m_f * e_r;
    e_p += dt * e_v + dt * dt * dt * dt / 24.0 * m_p4 + 0.5 * dt * dt * m_f * e_r;
  }
  return {1.5 * e_r, 1.5 * e_v, 1.5 * e_p};
}

IntegrationResult integrateAt(const BodyMotion& motion, TimestampNs period) {
  ImuTiming timing;
  timing.start = 1'000'000'000;
  timing.period = period;
  timing.count = static_cast<std::size_t>(10'000'000'000 / period) + 1;  // 10 s
  ImuNoiseConfig noise;
  noise.enabled = false;
  return integrate(synthesizeImu(motion, timing, noise, kGravity, 1), toSeconds(period));
}

/// `tight_rotation` / `tight_position`: upper limits on the bound itself, so that the test
/// cannot pass with a bound too loose to catch a real error.
::testing::AssertionResult integrationWithinBound(const BodyMotion& motion, const std::string& what,
                                                  double tight_rotation, double tight_position) {
  test::CheckList checks;
  const IntegrationResult error = integrateAt(motion, 5'000'000);
  const IntegrationResult bound = derivedBound(motion, 2000, 0.005);
  std::cout << what << ": rotation " << error.rotation_error << " rad (bound " << bound.rotation_error << "), velocity "
            << error.velocity_error << " m/s (bound " << bound.velocity_error << "), position " << error.position_error
            << " m (bound " << bound.position_error << ")\n";
  checks.expectLess(error.rotation_error, bound.rotation_error, what + " rotation error vs bound");
  checks.expectLess(error.velocity_error, bound.velocity_error, what + " velocity error vs bound");
  checks.expectLess(error.position_error, bound.position_error, what + " position error vs bound");
  checks.expectLess(bound.rotation_error, tight_rotation, what + " rotation bound");
  checks.expectLess(bound.position_error, tight_position, what + " position bound");
  // The measurements are exact, so the only error is the scheme's O(dt^2): sampling 4x faster
  // must shrink it ~16x. Any error in the measurements themselves (a time shift, a frame or
  // gravity mistake, a wrong speed scaling) would not shrink with dt; demand at least 10x.
  const IntegrationResult fine = integrateAt(motion, 1'250'000);
  std::cout << what << " at 800 Hz: rotation " << fine.rotation_error << " rad, velocity " << fine.velocity_error
            << " m/s, position " << fine.position_error << " m\n";
  checks.expectLess(fine.rotation_error, error.rotation_error / 10.0, what + " rotation at 800 Hz vs 200 Hz / 10");
  checks.expectLess(fine.velocity_error, error.velocity_error / 10.0, what + " velocity at 800 Hz vs 200 Hz / 10");
  checks.expectLess(fine.position_error, error.position_error / 10.0, what + " position at 800 Hz vs 200 Hz / 10");
  return checks.result();
}

TEST(ImuSynthesis, NoiseFreeIntegrationReproducesProceduralGroundTruth) {
  const Trajectory path = proceduralTrajectory(12.0, 0);
  const BodyMotion motion = BodyMotion::fitTrajectory(path, 0.5, 10.0, 1.0, 0.1);
  // The smooth path gives a bound of ~1e-5 rad and ~2 mm: a gyroscope late by a tenth of a
  // sample (0.5 ms at ~0.5 rad/s: 2.5e-4 rad) or gravity off by 1e-3 m/s^2 (5 cm in 10 s)
  // would break it.
  EXPECT_TRUE(integrationWithinBound(motion, "procedural", 5e-5, 0.01));
}

TEST(ImuSynthesis, NoiseFreeIntegrationReproducesEurocGroundTruth) {
  SUPERVINS_REQUIRE_SHARED(gt, "data/real/openvins_euroc_groundtruth/V1_02_medium.csv");
  // V1_02 from 20 s on, its most dynamic part (|omega| to 1.2 rad/s, |omega'| to 13 rad/s^2):
  // the real flight's fast wobbles make the bound looser, still well under a degree and 0.2 m.
  const Trajectory source = readTrajectory(gt);
  EXPECT_TRUE(integrationWithinBound(BodyMotion::fitTrajectory(source, 20.0, 10.0, 1.0, 0.1), "V1_02", 5e-3, 0.2));
}

TEST(ImuSynthesis, NoiseFreeIntegrationConvergesAtDoubleSpeed) {
  SUPERVINS_REQUIRE_SHARED(gt, "data/real/openvins_euroc_groundtruth/V1_02_medium.csv");
  // The fast preset's playback (2x: angular rates to 2.1 rad/s, |omega'| to 68 rad/s^2): the
  // step-wise bound holds but is loose there (the wobbles' local errors alternate in sign), so
  // the convergence check carries the weight.
  const Trajectory source = readTrajectory(gt);
  EXPECT_TRUE(integrationWithinBound(BodyMotion::fitTrajectory(source, 20.0, 10.0, 2.0, 0.1), "V1_02 x2", 0.05, 5.0));
}

TEST(ImuSynthesis, WhiteNoiseAndBiasWalkHaveTheConfiguredDensities) {
  const Trajectory path = proceduralTrajectory(62.0, 0);
  const BodyMotion motion = BodyMotion::fitTrajectory(path, 0.0, 60.0, 1.0, 0.1);
  ImuTiming timing;
  timing.period = 5'000'000;
  timing.count = 12001;
  ImuNoiseConfig exact;
  exact.enabled = false;
  const ImuNoiseConfig noisy;  // EuRoC densities
  const SyntheticImu clean = synthesizeImu(motion, timing, exact, kGravity, 5);
  const SyntheticImu measured = synthesizeImu(motion, timing, noisy, kGravity, 5);
  // measured - clean - bias = white noise of std density / sqrt(dt) per axis.
  double gyro_sq = 0.0, accel_sq = 0.0;
  for (std::size_t k = 0; k < timing.count; ++k) {
    gyro_sq += (measured.samples[k].gyro - clean.samples[k].gyro - measured.ground_truth[k].gyro_bias).squaredNorm();
    accel_sq +=
        (measured.samples[k].accel - clean.samples[k].accel - measured.ground_truth[k].accel_bias).squaredNorm();
  }
  const double n = 3.0 * static_cast<double>(timing.count);
  const double dt = 0.005;
  const double gyro_std = std::sqrt(gyro_sq / n);
  const double accel_std = std::sqrt(accel_sq / n);
  // 36003 squared normals: the sample std is within 1 % of the truth with > 99.9 % probability
  // (relative std of the estimate 1/sqrt(2n) = 0.37 %); 2 % is a fixed, seed-independent margin.
  EXPECT_NEAR(gyro_std, noisy.gyroscope_noise_density / std::sqrt(dt), 0.02 * gyro_std);
  EXPECT_NEAR(accel_std, noisy.accelerometer_noise_density / std::sqrt(dt), 0.02 * accel_std);
  // Bias increments are white with std sigma_b sqrt(dt).
  double walk_sq = 0.0;
  for (std::size_t k = 0; k + 1 < timing.count; ++k)
    walk_sq += (measured.ground_truth[k + 1].accel_bias - measured.ground_truth[k].accel_bias).squaredNorm();
  const double walk_std = std::sqrt(walk_sq / (3.0 * static_cast<double>(timing.count - 1)));
  EXPECT_NEAR(walk_std, noisy.accelerometer_random_walk * std::sqrt(dt), 0.02 * walk_std);
  // Same seed, same numbers; another seed, other numbers.
  const SyntheticImu again = synthesizeImu(motion, timing, noisy, kGravity, 5);
  const SyntheticImu other = synthesizeImu(motion, timing, noisy, kGravity, 6);
  EXPECT_EQ(again.samples[777].accel, measured.samples[777].accel);
  EXPECT_NE(other.samples[777].accel, measured.samples[777].accel);
}

TEST(ImuSynthesis, AtRestTheAccelerometerReadsGravityUpwards) {
  Trajectory still;
  for (int k = 0; k <= 400; ++k) {
    StampedPose pose;
    pose.t = static_cast<TimestampNs>(k) * 5'000'000;
    pose.p = Eigen::Vector3d(1.0, 2.0, 3.0);
    pose.q = Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Eigen::Vector3d(1.0, 2.0, 0.5).normalized()));
    still.push_back(pose);
  }
  const BodyMotion motion = BodyMotion::fitTrajectory(still, 0.2, 1.0, 1.0, 0.1);
  ImuTiming timing;
  timing.count = 201;
  ImuNoiseConfig exact;
  exact.enabled = false;
  const SyntheticImu imu = synthesizeImu(motion, timing, exact, kGravity, 1);
  const Eigen::Vector3d expected = still.front().q.conjugate() * Eigen::Vector3d(0.0, 0.0, kGravity);
  for (const auto& s : imu.samples) {
    EXPECT_LT((s.accel - expected).norm(), 1e-9);
    EXPECT_LT(s.gyro.norm(), 1e-9);
  }
}

}  // namespace
}  // namespace supervins::sim
