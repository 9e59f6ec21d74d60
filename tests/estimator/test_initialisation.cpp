// Monocular visual-inertial initialisation on simulated data: 5-point relative pose, window
// SfM, gyroscope bias and velocity / gravity / scale alignment, checked against the
// synthetic ground truth (scale within 5 %, gravity direction within 1 deg).

#include <cmath>
#include <cstdio>
#include <map>
#include <vector>

#include <gtest/gtest.h>

#include "supervins/common/so3.h"
#include "supervins/estimator/visual_inertial_alignment.h"
#include "supervins/estimator/window_sfm.h"
#include "supervins/imu/imu_preintegration.h"
#include "synthetic_vio.h"

namespace supervins {
namespace {

using Eigen::Matrix3d;
using Eigen::Quaterniond;
using Eigen::Vector2d;
using Eigen::Vector3d;

struct InitCase {
  test::SyntheticVio vio;
  std::vector<int> frames;  // indices into vio.frames forming the window
  std::vector<ImuPreintegration> pre;
};

// A window of `n` frames `stride` camera frames apart starting at `first`, with the IMU
// pre-integrated between them at zero bias (the readings carry the true bias).
InitCase makeCase(const test::SyntheticVioOptions& o, int first, int n, int stride) {
  InitCase c{test::SyntheticVio(o), {}, {}};
  for (int k = 0; k < n; ++k) c.frames.push_back(first + k * stride);
  c.pre.resize(n);
  std::size_t s = 0;
  for (int k = 1; k < n; ++k) {
    const TimestampNs ta = c.vio.frames[c.frames[k - 1]].t, tb = c.vio.frames[c.frames[k]].t;
    while (c.vio.imu[s].t < ta) ++s;
    // Frame times fall on IMU samples (both rates divide the same clock).
    EXPECT_EQ(c.vio.imu[s].t, ta);
    ImuPreintegration& p = c.pre[k];
    p.reset(ImuNoise{}, c.vio.imu[s].accel, c.vio.imu[s].gyro, Vector3d::Zero(), Vector3d::Zero());
    for (++s; c.vio.imu[s].t <= tb; ++s) {
      p.integrate(toSeconds(c.vio.imu[s].t - c.vio.imu[s - 1].t), c.vio.imu[s].accel, c.vio.imu[s].gyro);
    }
    --s;
  }
  return c;
}

std::vector<SfmTrack> tracksOf(const InitCase& c) {
  std::map<FeatureId, SfmTrack> by_id;
  for (std::size_t k = 0; k < c.frames.size(); ++k) {
    for (const FeatureObservation& o : c.vio.frames[c.frames[k]].observations) {
      if (o.camera == 0) by_id[o.id].observations.emplace_back(static_cast<int>(k), o.xy);
    }
  }
  std::vector<SfmTrack> out;
  for (auto& [id, t] : by_id) {
    if (t.observations.size() >= 2) out.push_back(t);
  }
  return out;
}

struct InitOutcome {
  bool ok = false;
  double scale_error = 1.0;         // |s_est / s_true - 1|
  double gravity_error_deg = 180.0;
  double max_rotation_error_deg = 180.0;  // SfM relative rotations vs truth
  double velocity_error = 1e9;           // max |v_est - v_true| [m/s]
};

InitOutcome initialise(InitCase& c) {
  InitOutcome out;
  const int n = static_cast<int>(c.frames.size());
  const auto& vio = c.vio;
  const Matrix3d R_bc = vio.T_body_cam[0].linear();
  const Vector3d t_bc = vio.T_body_cam[0].translation();
  std::vector<SfmTrack> tracks = tracksOf(c);
  // Reference frame 0 against the newest, as the estimator would pick with enough parallax.
  std::vector<std::pair<Vector2d, Vector2d>> corr;
  for (const SfmTrack& t : tracks) {
    if (t.observations.front().first == 0 && t.observations.back().first == n - 1) {
      corr.emplace_back(t.observations.front().second, t.observations.back().second);
    }
  }
  SfmOptions options;
  Matrix3d R;
  Vector3d tv;
  if (!relativePoseFivePoint(corr, options, R, tv)) return out;
  const SfmResult sfm = reconstructWindow(n, 0, R, tv, tracks, options);
  if (!sfm.ok) return out;
  // SfM rotations against the truth (relative to frame 0, camera frames).
  const Quaterniond q_c0_true(vio.truth[c.frames[0]].q.toRotationMatrix() * R_bc);
  out.max_rotation_error_deg = 0.0;
  for (int k = 0; k < n; ++k) {
    const Quaterniond q_true(q_c0_true.conjugate() * Quaterniond(vio.truth[c.frames[k]].q.toRotationMatrix() * R_bc));
    out.max_rotation_error_deg =
        std::max(out.max_rotation_error_deg, so3::angleBetween(q_true, Quaterniond(sfm.R_ref_cam[k])) * 180.0 / M_PI);
  }
  std::vector<AlignmentFrame> frames(n);
  for (int k = 0; k < n; ++k) {
    frames[k].R_c0_body = sfm.R_ref_cam[k] * R_bc.transpose();
    frames[k].p_c0_cam = sfm.p_ref_cam[k];
    frames[k].preintegration = &c.pre[k];
  }
  solveGyroscopeBias(frames, Vector3d::Zero());
  const AlignmentResult a = alignVisualInertial(frames, t_bc, AlignmentOptions{vio.motion.g, 0.5, 1000.0});
  if (!a.ok) {
    std::printf("  alignment failed: %s\n", a.failure.c_str());
    return out;
  }
  out.ok = true;
  // True scale: metric distance between the first and last camera over the SfM's unit.
  const Vector3d c_first = vio.truth[c.frames[0]].p + vio.truth[c.frames[0]].q * t_bc;
  const Vector3d c_last = vio.truth[c.frames[n - 1]].p + vio.truth[c.frames[n - 1]].q * t_bc;
  const double s_true = (c_last - c_first).norm() / (sfm.p_ref_cam[n - 1] - sfm.p_ref_cam[0]).norm();
  out.scale_error = std::abs(a.scale / s_true - 1.0);
  // True gravity in the SfM frame (camera of frame 0): R_c0_w * (0, 0, -g).
  const Vector3d g_true = q_c0_true.conjugate() * Vector3d(0.0, 0.0, -vio.motion.g);
  out.gravity_error_deg = std::acos(std::clamp(a.gravity_c0.normalized().dot(g_true.normalized()), -1.0, 1.0)) * 180 / M_PI;
  out.velocity_error = 0.0;
  for (int k = 0; k < n; ++k) {
    const Vector3d v_true_body = vio.truth[c.frames[k]].q.conjugate() * vio.truth_velocity[c.frames[k]];
    out.velocity_error = std::max(out.velocity_error, (a.velocity_body[k] - v_true_body).norm());
  }
  return out;
}

void print(const char* name, const InitOutcome& r) {
  std::printf("%s: ok %d, SfM rotation error max %.3f deg, scale error %.2f %%, gravity error %.3f deg, velocity error "
              "%.3f m/s\n",
              name, r.ok, r.max_rotation_error_deg, 100.0 * r.scale_error, r.gravity_error_deg, r.velocity_error);
}

TEST(MonocularInitialisation, ExactDataRecoversScaleAndGravity) {
  test::SyntheticVioOptions o;
  o.duration = 3.0;
  InitCase c = makeCase(o, 2, 11, 2);  // 11 keyframes 0.1 s apart
  const InitOutcome r = initialise(c);
  print("exact", r);
  ASSERT_TRUE(r.ok);
  // Exact projections and IMU: only the midpoint integration error (~1e-5) and the solver's
  // tolerances remain, so the recovery is essentially exact.
  EXPECT_LT(r.max_rotation_error_deg, 0.01);
  EXPECT_LT(r.scale_error, 0.002);
  EXPECT_LT(r.gravity_error_deg, 0.05);
  EXPECT_LT(r.velocity_error, 0.01);
}

test::SyntheticVioOptions noisyOptions(unsigned seed, bool accel_bias) {
  test::SyntheticVioOptions o;
  o.duration = 3.0;
  o.seed = seed;
  o.pixel_noise = 0.5;
  o.imu_noise = ImuNoise::fromDensities(2.0e-3, 1.7e-4, 3.0e-3, 2.0e-5, o.imu_rate);
  if (accel_bias) o.accel_bias = Vector3d(0.05, -0.08, 0.1);
  o.gyro_bias = Vector3d(0.003, -0.002, 0.004);
  return o;
}

// 0.5 px feature noise, datasheet IMU noise, a 0.005 rad/s gyro bias, 11 keyframes 0.2 s apart
// (the spacing EstimatorInitConfig::min_keyframe_interval enforces): everything the linear
// model contains, so it must meet the targets on its own, on every seed.
TEST(MonocularInitialisation, NoisyDataMeetsScaleAndGravityTargets) {
  for (unsigned seed = 1; seed <= 5; ++seed) {
    InitCase c = makeCase(noisyOptions(seed, false), 2, 11, 4);
    const InitOutcome r = initialise(c);
    print(("noisy, seed " + std::to_string(seed)).c_str(), r);
    ASSERT_TRUE(r.ok) << "seed " << seed;
    EXPECT_LT(r.scale_error, 0.05) << "seed " << seed;
    EXPECT_LT(r.gravity_error_deg, 1.0) << "seed " << seed;
  }
}

// An accelerometer bias (0.14 m/s^2) is not in the linear model (as in VINS-Mono): over 2 s it
// is hardly separable from scale and tilt and pushes the linear scale ~20 % off. The linear step
// only has to land where the window solve converges from; the closed-loop test
// (MonoInertialTwentySecondsWithNoise) checks that the full initialisation meets 5 % / 1 deg.
// 30 % and 3 deg bound the basin the window solve was seen to converge from in the simulator.
TEST(MonocularInitialisation, AccelerometerBiasLeavesAStartForTheWindowSolve) {
  for (unsigned seed = 1; seed <= 5; ++seed) {
    InitCase c = makeCase(noisyOptions(seed, true), 2, 11, 4);
    const InitOutcome r = initialise(c);
    print(("noisy + accel bias, seed " + std::to_string(seed)).c_str(), r);
    ASSERT_TRUE(r.ok) << "seed " << seed;
    EXPECT_LT(r.scale_error, 0.30) << "seed " << seed;
    EXPECT_LT(r.gravity_error_deg, 3.0) << "seed " << seed;
  }
}

}  // namespace
}  // namespace supervins
