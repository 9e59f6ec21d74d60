// IMU pre-integration: against an analytic trajectory, its bias Jacobians against
// re-integration, its covariance against Monte Carlo, and on real EuRoC V1_02 IMU + ground truth.

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "supervins/common/so3.h"
#include "supervins/common/text_file.h"
#include "supervins/imu/imu_preintegration.h"
#include "supervins/io/trajectory_io.h"
#include "synthetic_motion.h"
#include "support/test_support.h"

namespace supervins {
namespace {

using Eigen::Quaterniond;
using Eigen::Vector3d;

const Vector3d kGravity(0.0, 0.0, -9.81);

// Integrates the analytic motion over [t0, t0 + duration] at `rate_hz` with the given biases
// added to the readings and `bias_lin` as the linearisation point.
ImuPreintegration integrateMotion(const test::SyntheticMotion& motion, double t0, double duration, double rate_hz,
                                  const Vector3d& accel_bias, const Vector3d& gyro_bias, const Vector3d& ba_lin,
                                  const Vector3d& bg_lin, const ImuNoise& noise = ImuNoise{}) {
  const double dt = 1.0 / rate_hz;
  ImuPreintegration pre(noise, motion.accel(t0) + accel_bias, motion.gyro(t0) + gyro_bias, ba_lin, bg_lin);
  const int n = static_cast<int>(std::lround(duration * rate_hz));
  for (int k = 1; k <= n; ++k) {
    const double t = t0 + k * dt;
    pre.integrate(dt, motion.accel(t) + accel_bias, motion.gyro(t) + gyro_bias);
  }
  return pre;
}

TEST(ImuPreintegration, MatchesAnalyticTrajectory) {
  const test::SyntheticMotion motion{.g = 9.81};
  const double t0 = 1.3, T = 1.0;
  const ImuPreintegration pre =
      integrateMotion(motion, t0, T, 200.0, Vector3d::Zero(), Vector3d::Zero(), Vector3d::Zero(), Vector3d::Zero());
  ASSERT_NEAR(pre.sumDt(), T, 1e-12);
  Vector3d p_j, v_j;
  Quaterniond q_j;
  pre.predict(motion.position(t0), motion.orientation(t0), motion.velocity(t0), kGravity, p_j, q_j, v_j);
  // Midpoint integration has a local error O(dt^3), global O(dt^2): with rates of ~1 rad/s and
  // accelerations of ~1 m/s^2 at dt = 5 ms the expected error is ~1e-5; 1e-3 leaves margin but
  // still catches any wrong sign, frame or missing gravity term (those give errors > 0.1).
  EXPECT_LT((p_j - motion.position(t0 + T)).norm(), 1e-3);
  EXPECT_LT((v_j - motion.velocity(t0 + T)).norm(), 1e-3);
  EXPECT_LT(so3::angleBetween(q_j, motion.orientation(t0 + T)), 1e-4);
  // Second-order convergence: halving dt cuts the position error about 4x.
  const ImuPreintegration fine =
      integrateMotion(motion, t0, T, 400.0, Vector3d::Zero(), Vector3d::Zero(), Vector3d::Zero(), Vector3d::Zero());
  Vector3d p_f, v_f;
  Quaterniond q_f;
  fine.predict(motion.position(t0), motion.orientation(t0), motion.velocity(t0), kGravity, p_f, q_f, v_f);
  const double e_coarse = (v_j - motion.velocity(t0 + T)).norm();
  const double e_fine = (v_f - motion.velocity(t0 + T)).norm();
  EXPECT_GT(e_coarse / e_fine, 3.0);
  EXPECT_LT(e_coarse / e_fine, 5.0);
  // And the residual between the true states is near zero.
  const auto r = pre.residual(motion.position(t0), motion.orientation(t0), motion.velocity(t0), Vector3d::Zero(),
                              Vector3d::Zero(), motion.position(t0 + T), motion.orientation(t0 + T),
                              motion.velocity(t0 + T), Vector3d::Zero(), Vector3d::Zero(), kGravity);
  EXPECT_LT(r.norm(), 1e-3);
}

TEST(ImuPreintegration, BiasJacobiansMatchReintegration) {
  const test::SyntheticMotion motion;
  const double t0 = 0.4, T = 0.5;
  const Vector3d ba(0.05, -0.1, 0.08), bg(0.01, -0.02, 0.015);
  const ImuPreintegration base = integrateMotion(motion, t0, T, 200.0, ba, bg, ba, bg);
  const double eps = 1e-6;
  for (int axis = 0; axis < 6; ++axis) {
    Vector3d dba = Vector3d::Zero(), dbg = Vector3d::Zero();
    (axis < 3 ? dba : dbg)(axis % 3) = eps;
    // Readings fixed, linearisation point moved: the true deltas at bias + eps.
    const ImuPreintegration moved = integrateMotion(motion, t0, T, 200.0, ba, bg, ba + dba, bg + dbg);
    const int col = axis < 3 ? ImuPreintegration::kBa + axis : ImuPreintegration::kBg + axis - 3;
    const Vector3d num_p = (moved.delta().p - base.delta().p) / eps;
    const Vector3d num_v = (moved.delta().v - base.delta().v) / eps;
    const Vector3d num_q = so3::log(Quaterniond(base.delta().q.conjugate() * moved.delta().q)) / eps;
    const Vector3d ana_p = base.jacobian().block<3, 1>(ImuPreintegration::kP, col);
    const Vector3d ana_v = base.jacobian().block<3, 1>(ImuPreintegration::kV, col);
    const Vector3d ana_q = base.jacobian().block<3, 1>(ImuPreintegration::kR, col);
    // Forward differences at eps = 1e-6 are accurate to ~1e-6 relative; the Jacobian is exact to
    // first order of the midpoint scheme, so 1e-4 relative (+ 1e-7 absolute) bounds both.
    EXPECT_LT((num_p - ana_p).norm(), 1e-4 * num_p.norm() + 1e-7) << "axis " << axis;
    EXPECT_LT((num_v - ana_v).norm(), 1e-4 * num_v.norm() + 1e-7) << "axis " << axis;
    EXPECT_LT((num_q - ana_q).norm(), 1e-4 * num_q.norm() + 1e-7) << "axis " << axis;
  }
  // The accelerometer bias does not rotate anything.
  const Eigen::Matrix3d dq_dba = base.jacobian().block<3, 3>(ImuPreintegration::kR, ImuPreintegration::kBa);
  EXPECT_LT(dq_dba.norm(), 1e-12);
}

TEST(ImuPreintegration, FirstOrderCorrectionAndRepropagation) {
  const test::SyntheticMotion motion;
  const double t0 = 2.0, T = 1.0;
  const Vector3d ba_true(0.08, 0.02, -0.05), bg_true(0.004, -0.003, 0.006);
  // Linearised at zero bias, corrected to the true bias, versus integrated at the true bias.
  ImuPreintegration pre =
      integrateMotion(motion, t0, T, 200.0, ba_true, bg_true, Vector3d::Zero(), Vector3d::Zero());
  const ImuPreintegration exact = integrateMotion(motion, t0, T, 200.0, ba_true, bg_true, ba_true, bg_true);
  const ImuPreintegration::Delta corr = pre.corrected(ba_true, bg_true);
  const double err_uncorrected = (pre.delta().v - exact.delta().v).norm();
  const double err_corrected = (corr.v - exact.delta().v).norm();
  // The correction is exact in the accelerometer bias and first order in the gyro bias: the
  // remainder is O(|bg|^2 T^2 |a|) ~ 1e-4, far below the uncorrected error (|ba| T ~ 0.1).
  EXPECT_LT(err_corrected, 1e-3);
  EXPECT_GT(err_uncorrected, 50.0 * err_corrected);
  EXPECT_LT((corr.p - exact.delta().p).norm(), 1e-3);
  EXPECT_LT(so3::angleBetween(corr.q, exact.delta().q), 1e-5);
  // Re-propagation reproduces integration at the new linearisation point exactly.
  pre.repropagate(ba_true, bg_true);
  EXPECT_LT((pre.delta().p - exact.delta().p).norm(), 1e-12);
  EXPECT_LT((pre.delta().v - exact.delta().v).norm(), 1e-12);
  EXPECT_LT(so3::angleBetween(pre.delta().q, exact.delta().q), 1e-12);
  EXPECT_LT((pre.covariance() - exact.covariance()).norm(), 1e-12 * exact.covariance().norm());
  EXPECT_LT((pre.jacobian() - exact.jacobian()).norm(), 1e-9);
}

TEST(ImuPreintegration, AppendEqualsOneIntegration) {
  const test::SyntheticMotion motion;
  const Vector3d b(0.01, 0.02, 0.03);
  const ImuPreintegration whole = integrateMotion(motion, 1.0, 0.6, 200.0, b, b, b, b);
  ImuPreintegration first = integrateMotion(motion, 1.0, 0.25, 200.0, b, b, b, b);
  const ImuPreintegration second = integrateMotion(motion, 1.25, 0.35, 200.0, b, b, b, b);
  first.append(second);
  EXPECT_NEAR(first.sumDt(), whole.sumDt(), 1e-12);
  EXPECT_LT((first.delta().p - whole.delta().p).norm(), 1e-12);
  EXPECT_LT(so3::angleBetween(first.delta().q, whole.delta().q), 1e-12);
  EXPECT_LT((first.covariance() - whole.covariance()).norm(), 1e-12 * whole.covariance().norm());
}

// The propagated covariance against the spread of deltas integrated from noisy readings.
TEST(ImuPreintegration, CovarianceMatchesMonteCarlo) {
  const test::SyntheticMotion motion;
  const ImuNoise noise{0.2, 0.02, 0.02, 0.002};  // large, so that the spread is well above rounding
  const double rate = 100.0, t0 = 0.7, T = 1.0;
  const int n = static_cast<int>(rate * T);
  const ImuPreintegration nominal =
      integrateMotion(motion, t0, T, rate, Vector3d::Zero(), Vector3d::Zero(), Vector3d::Zero(), Vector3d::Zero(), noise);
  std::mt19937 rng(42);
  std::normal_distribution<double> normal(0.0, 1.0);
  auto randn = [&]() { return Vector3d(normal(rng), normal(rng), normal(rng)); };
  constexpr int kRuns = 3000;
  std::vector<Eigen::Matrix<double, 9, 1>> errors;
  errors.reserve(kRuns);
  for (int run = 0; run < kRuns; ++run) {
    // Discrete model of ImuNoise: each reading gets white noise of std n; the biases walk with
    // per-step increments w * dt (the convention the propagation assumes).
    Vector3d ba = Vector3d::Zero(), bg = Vector3d::Zero();
    const double dt = 1.0 / rate;
    ImuPreintegration pre(noise, motion.accel(t0) + noise.acc_n * randn(), motion.gyro(t0) + noise.gyr_n * randn(),
                          Vector3d::Zero(), Vector3d::Zero());
    for (int k = 1; k <= n; ++k) {
      ba += noise.acc_w * dt * randn();
      bg += noise.gyr_w * dt * randn();
      const double t = t0 + k * dt;
      pre.integrate(dt, motion.accel(t) + ba + noise.acc_n * randn(), motion.gyro(t) + bg + noise.gyr_n * randn());
    }
    Eigen::Matrix<double, 9, 1> e;
    e.segment<3>(0) = pre.delta().p - nominal.delta().p;
    e.segment<3>(3) = so3::log(Quaterniond(nominal.delta().q.conjugate() * pre.delta().q));
    e.segment<3>(6) = pre.delta().v - nominal.delta().v;
    errors.push_back(e);
  }
  Eigen::Matrix<double, 9, 9> sample = Eigen::Matrix<double, 9, 9>::Zero();
  for (const auto& e : errors) sample += e * e.transpose();
  sample /= kRuns;
  const Eigen::Matrix<double, 9, 9> predicted = nominal.covariance().topLeftCorner<9, 9>();
  // A sample variance from N runs has a relative standard error sqrt(2/N) = 2.6 %; 12 % is
  // ~4.5 sigma per entry (9 entries tested), so the test fails only when the model is wrong
  // (a missing dt, a factor 2 in a noise term or a wrong frame gives >= 40 %).
  for (int i = 0; i < 9; ++i) {
    EXPECT_NEAR(sample(i, i) / predicted(i, i), 1.0, 0.12) << "diagonal entry " << i;
  }
  // Correlations (p-v are strongly coupled) agree too, within the same statistical margin.
  const double corr_sample = sample(0, 6) / std::sqrt(sample(0, 0) * sample(6, 6));
  const double corr_pred = predicted(0, 6) / std::sqrt(predicted(0, 0) * predicted(6, 6));
  EXPECT_NEAR(corr_sample, corr_pred, 0.06);
}

// ---- Real data: EuRoC V1_02 (40 s of IMU) against its ground truth ------------------------

double percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  const double idx = q * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(idx));
  const auto hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (idx - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

std::vector<ImuSample> readEurocImu(const std::filesystem::path& path) {
  std::vector<ImuSample> out;
  TextRowReader rows(path);
  while (rows.next()) {
    rows.expectFields(7);
    out.push_back(ImuSample{rows.integer(0), {rows.number(1), rows.number(2), rows.number(3)},
                            {rows.number(4), rows.number(5), rows.number(6)}});
  }
  return out;
}

ImuSample interpolate(const ImuSample& a, const ImuSample& b, TimestampNs t) {
  const double s = static_cast<double>(t - a.t) / static_cast<double>(b.t - a.t);
  return ImuSample{t, (1 - s) * a.gyro + s * b.gyro, (1 - s) * a.accel + s * b.accel};
}

/// Pre-integrates the readings over [t_i, t_j], interpolating the samples at both ends.
ImuPreintegration integrateReadings(const std::vector<ImuSample>& imu, TimestampNs t_i, TimestampNs t_j,
                                    const ImuNoise& noise, const Vector3d& ba, const Vector3d& bg) {
  auto it = std::lower_bound(imu.begin(), imu.end(), t_i, [](const ImuSample& s, TimestampNs t) { return s.t < t; });
  const ImuSample start = interpolate(*(it - 1), *it, t_i);
  ImuPreintegration pre(noise, start.accel, start.gyro, ba, bg);
  TimestampNs t_prev = t_i;
  for (; it != imu.end() && it->t < t_j; ++it) {
    pre.integrate(toSeconds(it->t - t_prev), it->accel, it->gyro);
    t_prev = it->t;
  }
  const ImuSample end = interpolate(*(it - 1), *it, t_j);
  pre.integrate(toSeconds(t_j - t_prev), end.accel, end.gyro);
  return pre;
}

struct DeltaErrors {
  std::vector<double> rot_deg, vel, pos;      // error norms
  std::vector<double> rot_ratio, vel_ratio;   // error norm / predicted 1-sigma norm
};

struct GroundTruthDelta {
  Quaterniond q;
  Vector3d v, p;
};

void addErrors(const ImuPreintegration& pre, const GroundTruthDelta& gt, DeltaErrors& out) {
  const Vector3d rot = so3::log(Quaterniond(gt.q.conjugate() * pre.delta().q));
  out.rot_deg.push_back(rot.norm() * 180.0 / M_PI);
  out.vel.push_back((pre.delta().v - gt.v).norm());
  out.pos.push_back((pre.delta().p - gt.p).norm());
  out.rot_ratio.push_back(rot.norm() / std::sqrt(pre.covariance().block<3, 3>(3, 3).trace()));
  out.vel_ratio.push_back((pre.delta().v - gt.v).norm() / std::sqrt(pre.covariance().block<3, 3>(6, 6).trace()));
}

void printErrors(const char* name, const DeltaErrors& e) {
  auto max = [](const std::vector<double>& v) { return *std::max_element(v.begin(), v.end()); };
  std::printf("%s (n=%zu windows)\n", name, e.rot_deg.size());
  std::printf("  dR [deg]: median %.4f  p95 %.4f  max %.4f\n", percentile(e.rot_deg, 0.5), percentile(e.rot_deg, 0.95),
              max(e.rot_deg));
  std::printf("  dv [m/s]: median %.4f  p95 %.4f  max %.4f\n", percentile(e.vel, 0.5), percentile(e.vel, 0.95),
              max(e.vel));
  std::printf("  dp [m]:   median %.4f  p95 %.4f  max %.4f\n", percentile(e.pos, 0.5), percentile(e.pos, 0.95),
              max(e.pos));
  std::printf("  error / predicted sigma: dR median %.2f, dv median %.2f\n", percentile(e.rot_ratio, 0.5),
              percentile(e.vel_ratio, 0.5));
}

TEST(ImuPreintegration, RealEurocV102OneSecondWindows) {
  SUPERVINS_REQUIRE_SHARED(root, "data/real/kimera_online_alignment_V1_02_40s/mav0");
  const std::vector<ImuSample> imu = readEurocImu(root / "imu0/data.csv");
  const std::vector<GroundTruthState> gt = readEurocStates(root / "gt0/data.csv");
  ASSERT_GT(imu.size(), 1000u);
  ASSERT_GT(gt.size(), 100u);
  ASSERT_TRUE(gt.front().has_velocity_and_biases);

  // EuRoC datasheet noise (imu0/sensor.yaml of every EuRoC sequence) at 200 Hz, and the
  // inflated values of VINS-Fusion's EuRoC config, which the estimator weighs IMU factors with.
  const ImuNoise datasheet = ImuNoise::fromDensities(2.0e-3, 1.6968e-4, 3.0e-3, 1.9393e-5, 200.0);
  const ImuNoise vins_config{0.1, 0.01, 0.001, 0.0001};
  const Vector3d gravity(0.0, 0.0, -9.81);

  DeltaErrors with_gt_bias, with_vins_noise, without_bias;
  // Windows start at ground-truth rows 1 s apart (GT is 40 Hz) and end 1 s later.
  std::size_t j = 0;
  for (std::size_t i = 0; i < gt.size(); i += 40) {
    const TimestampNs t_i = gt[i].pose.t;
    while (j < gt.size() && gt[j].pose.t < t_i + kNsPerSecond) ++j;
    if (j >= gt.size() || gt[j].pose.t != t_i + kNsPerSecond) break;
    const TimestampNs t_j = gt[j].pose.t;
    if (t_i <= imu.front().t || t_j >= imu.back().t) continue;
    const GroundTruthState& a = gt[i];
    const GroundTruthState& b = gt[j];
    const double T = toSeconds(t_j - t_i);
    const Quaterniond q_i_inv = a.pose.q.conjugate();
    const GroundTruthDelta d{q_i_inv * b.pose.q, q_i_inv * (b.velocity - a.velocity - gravity * T),
                             q_i_inv * (b.pose.p - a.pose.p - a.velocity * T - 0.5 * gravity * T * T)};
    // Ground-truth biases at the window start (they vary by < 2e-3 over the whole clip).
    addErrors(integrateReadings(imu, t_i, t_j, datasheet, a.accel_bias, a.gyro_bias), d, with_gt_bias);
    addErrors(integrateReadings(imu, t_i, t_j, vins_config, a.accel_bias, a.gyro_bias), d, with_vins_noise);
    addErrors(integrateReadings(imu, t_i, t_j, datasheet, Vector3d::Zero(), Vector3d::Zero()), d, without_bias);
  }
  ASSERT_GE(with_gt_bias.rot_deg.size(), 30u) << "expected ~38 one-second windows in the 40 s clip";
  printErrors("V1_02, GT biases, datasheet noise", with_gt_bias);
  printErrors("V1_02, GT biases, VINS-Fusion EuRoC config noise", with_vins_noise);
  printErrors("V1_02, biases ignored (control)", without_bias);

  // Error budget over 1 s. The IMU's white noise alone (datasheet, propagated by the code under
  // test) predicts 1-sigma norms of ~0.017 deg and ~0.005 m/s; the measured median errors are
  // ~4x (dR) and ~9x (dv) that (printed ratios). A constant bias offset fitted to all windows
  // explains none of it (tried while writing this test: the fitted offset is < 0.007 m/s^2 and
  // < 3e-4 rad/s and leaves the errors unchanged), so the floor is the ground truth's own
  // time-varying error plus the IMU's scale/misalignment errors, which white noise does not
  // model. With the VINS-Fusion EuRoC noise the estimator weighs IMU factors with (gyr_n 0.01,
  // acc_n 0.1 per sample) the rotation error is at its predicted 1 sigma (median ratio ~1),
  // while dv is still ~3 sigma: a finding for the estimator's tuning, not a failure here.
  // The bounds on the p95 sit ~1.5x above the measured p95 (0.19 deg, 0.093 m/s, 0.047 m) and
  // far below what a bug gives: ignoring the gyro bias (0.08 rad/s) costs ~4.5 deg (control
  // below), a gravity sign or frame error metres per second.
  EXPECT_LT(percentile(with_gt_bias.rot_deg, 0.95), 0.3);
  EXPECT_LT(percentile(with_gt_bias.vel, 0.95), 0.15);
  EXPECT_LT(percentile(with_gt_bias.pos, 0.95), 0.07);
  // Rotation errors are consistent with the VINS-Fusion noise: median within 2 predicted sigma.
  EXPECT_LT(percentile(with_vins_noise.rot_ratio, 0.5), 2.0);
  // Control: the same check fails when the biases are left out.
  EXPECT_GT(percentile(without_bias.rot_deg, 0.5), 1.0);
}

}  // namespace
}  // namespace supervins
