#pragma once
// A synthetic visual-inertial sequence for estimator tests: the analytic trajectory of
// SyntheticMotion inside a room whose walls, floor and ceiling carry random landmarks, ideal
// pinhole projections (plus optional pixel noise) through the normalised plane, a front end
// emulated as a tracker that keeps features while visible and tops up to `max_features`, and
// IMU readings from the analytic derivatives (plus optional bias and white noise).

#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "../imu/synthetic_motion.h"
#include "supervins/common/pose.h"
#include "supervins/types/feature_frame.h"
#include "supervins/imu/imu_noise.h"
#include "supervins/io/sensor_data.h"

namespace supervins::test {

struct SyntheticVioOptions {
  double duration = 20.0;     ///< [s]
  double camera_rate = 20.0;  ///< [Hz]
  double imu_rate = 200.0;    ///< [Hz]
  bool stereo = false;
  int num_landmarks = 3000;
  int max_features = 150;
  double pixel_noise = 0.0;                ///< std of the measured pixel [px]
  ImuNoise imu_noise{0.0, 0.0, 0.0, 0.0};  ///< per-sample white noise of the readings (walks unused)
  Eigen::Vector3d accel_bias = Eigen::Vector3d::Zero();
  Eigen::Vector3d gyro_bias = Eigen::Vector3d::Zero();
  /// Landmarks on the room's walls, floor and ceiling, or spread through its volume (outside a
  /// 3 m x 2.5 m box around the trajectory) for more depth variation.
  bool volume_landmarks = false;
  /// Camera-IMU time offset (VINS convention t_imu = t_cam + td): an image taken at IMU time t
  /// is stamped t - td.
  double td = 0.0;
  /// Frames in [blackout_begin, blackout_end) [s after the start] carry no features (a covered
  /// lens, a dark room): the front end loses everything and restarts with new tracks.
  double blackout_begin = -1.0, blackout_end = -1.0;
  /// Speeds the motion up by this factor (frequencies x rate, position amplitudes / rate, so
  /// the path stays in the room while velocities keep their size and accelerations and angular
  /// rates grow by rate): a camera-IMU time offset is observable only through how fast the
  /// motion changes.
  double motion_rate = 1.0;
  unsigned seed = 1;
  TimestampNs t0 = 1'000'000'000;
};

/// Pinhole camera of the synthetic images (EuRoC-like size and focal length).
struct SyntheticCamera {
  double f = 460.0, cx = 376.0, cy = 240.0;
  int width = 752, height = 480;
};

/// cam0 looks along the body x axis (image x = -body y, image y = -body z); cam1 sits 11 cm to
/// its right, as on EuRoC.
inline std::array<Eigen::Isometry3d, 2> syntheticExtrinsics() {
  Eigen::Matrix3d R;
  R.col(0) = Eigen::Vector3d(0, -1, 0);
  R.col(1) = Eigen::Vector3d(0, 0, -1);
  R.col(2) = Eigen::Vector3d(1, 0, 0);
  Eigen::Isometry3d T0 = Eigen::Isometry3d::Identity();
  T0.linear() = R;
  T0.translation() = Eigen::Vector3d(0.05, 0.02, -0.01);
  Eigen::Isometry3d T1 = T0;
  T1.translation() += R * Eigen::Vector3d(0.11, 0.0, 0.0);
  return {T0, T1};
}

struct SyntheticVio {
  SyntheticMotion motion;
  SyntheticCamera camera;
  std::array<Eigen::Isometry3d, 2> T_body_cam = syntheticExtrinsics();
  std::vector<Eigen::Vector3d> landmarks;
  std::vector<ImuSample> imu;
  std::vector<FeatureFrame> frames;
  Trajectory truth;  ///< body poses at the frames' capture times (IMU clock)
  std::vector<Eigen::Vector3d> truth_velocity;

  explicit SyntheticVio(const SyntheticVioOptions& o) {
    std::mt19937 rng(o.seed);
    std::uniform_real_distribution<double> u01(0.0, 1.0);
    std::normal_distribution<double> normal(0.0, 1.0);
    motion.g = 9.81;
    motion.pos_offset = Eigen::Vector3d(0.0, 0.0, 1.5);
    motion.pos_freq *= o.motion_rate;
    motion.pos_amp /= o.motion_rate;
    motion.rpy_freq *= o.motion_rate;
    // Landmarks on the walls (x, y = +-7 m), floor (z = 0) and ceiling (z = 4).
    for (int i = 0; i < o.num_landmarks; ++i) {
      const double a = u01(rng) * 14.0 - 7.0, b = u01(rng) * 4.0;
      const double c = u01(rng) * 14.0 - 7.0;
      const int face = static_cast<int>(u01(rng) * 6.0);
      Eigen::Vector3d p;
      switch (face) {
        case 0:
          p = {7.0, a, b};
          break;
        case 1:
          p = {-7.0, a, b};
          break;
        case 2:
          p = {a, 7.0, b};
          break;
        case 3:
          p = {a, -7.0, b};
          break;
        case 4:
          p = {a, c, 0.0};
          break;
        default:
          p = {a, c, 4.0};
          break;
      }
      if (o.volume_landmarks) {
        do {
          p = Eigen::Vector3d(u01(rng) * 14.0 - 7.0, u01(rng) * 14.0 - 7.0, u01(rng) * 4.0);
        } while (std::abs(p.x()) < 3.0 && std::abs(p.y()) < 2.5);
      }
      landmarks.push_back(p);
    }
    // IMU.
    const auto imu_step = static_cast<TimestampNs>(std::llround(1e9 / o.imu_rate));
    const auto duration_ns = static_cast<TimestampNs>(std::llround(o.duration * 1e9));
    for (TimestampNs dt = 0; dt <= duration_ns + kNsPerSecond / 2; dt += imu_step) {
      ImuSample s = motion.imu(dt);
      s.t = o.t0 + dt;
      for (int k = 0; k < 3; ++k) {
        s.accel[k] += o.accel_bias[k] + o.imu_noise.acc_n * normal(rng);
        s.gyro[k] += o.gyro_bias[k] + o.imu_noise.gyr_n * normal(rng);
      }
      imu.push_back(s);
    }
    // Frames, with a tracker that keeps features while they stay visible.
    const auto cam_step = static_cast<TimestampNs>(std::llround(1e9 / o.camera_rate));
    std::vector<int> active;  // landmark indices currently tracked
    std::unordered_map<int, FeatureId> id_of;
    std::array<std::unordered_map<int, Eigen::Vector2d>, 2> previous_xy;  // per camera
    FeatureId next_id = 1;
    std::vector<int> order(landmarks.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
    for (TimestampNs dt = 0; dt <= duration_ns; dt += cam_step) {
      const double ts = toSeconds(dt);
      const Eigen::Quaterniond q = motion.orientation(ts);
      const Eigen::Vector3d p = motion.position(ts);
      truth.push_back(StampedPose{o.t0 + dt, p, q});
      truth_velocity.push_back(motion.velocity(ts));
      auto project = [&](int lm, int cam, Eigen::Vector2d& xy) {
        const Eigen::Vector3d p_b = q.conjugate() * (landmarks[lm] - p);
        const Eigen::Vector3d p_c = T_body_cam[cam].inverse() * p_b;
        if (p_c.z() < 0.3) return false;
        xy = p_c.head<2>() / p_c.z();
        const double u = camera.f * xy.x() + camera.cx, v = camera.f * xy.y() + camera.cy;
        return u >= 0 && u < camera.width && v >= 0 && v < camera.height;
      };
      std::vector<int> kept;
      Eigen::Vector2d xy;
      const bool dark = ts >= o.blackout_begin && ts < o.blackout_end;
      for (int lm : active) {
        if (!dark && project(lm, 0, xy)) kept.push_back(lm);
      }
      std::shuffle(order.begin(), order.end(), rng);
      for (int lm : order) {
        if (dark || static_cast<int>(kept.size()) >= o.max_features) break;
        if (std::find(kept.begin(), kept.end(), lm) != kept.end()) continue;
        if (!project(lm, 0, xy)) continue;
        kept.push_back(lm);
        id_of[lm] = next_id++;  // a re-acquired landmark is a new track, as in a real front end
        for (auto& previous : previous_xy) previous.erase(lm);
      }
      active = kept;
      FeatureFrame frame;
      frame.t = o.t0 + dt - fromSeconds(o.td);
      for (int lm : active) {
        for (int cam = 0; cam < (o.stereo ? 2 : 1); ++cam) {
          if (!project(lm, cam, xy)) continue;
          FeatureObservation ob;
          ob.id = id_of[lm];
          ob.camera = cam;
          ob.xy = xy + Eigen::Vector2d(normal(rng), normal(rng)) * (o.pixel_noise / camera.f);
          ob.uv = Eigen::Vector2d(camera.f * ob.xy.x() + camera.cx, camera.f * ob.xy.y() + camera.cy);
          // Image velocity from the previous frame, in both cameras (as the front ends report
          // it; the time-offset correction moves each measurement along its own velocity).
          auto it = previous_xy[cam].find(lm);
          if (it != previous_xy[cam].end()) ob.velocity = (ob.xy - it->second) * o.camera_rate;
          previous_xy[cam][lm] = ob.xy;
          frame.observations.push_back(ob);
        }
      }
      std::sort(frame.observations.begin(), frame.observations.end(),
                [](const auto& a, const auto& b) { return a.id != b.id ? a.id < b.id : a.camera < b.camera; });
      frames.push_back(std::move(frame));
    }
  }
};

}  // namespace supervins::test
