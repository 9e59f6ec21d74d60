#include "supervins/estimator/estimator_config.h"

#include <cmath>

#include <fmt/format.h>

#include "supervins/common/bounds.h"
#include "supervins/common/error.h"

namespace supervins {

namespace {

void requirePositive(const std::string& source, const char* key, double value) {
  if (!std::isfinite(value) || value <= 0.0) {
    throw ConfigError(source, key, fmt::format("must be a positive number, got {}", value));
  }
}

void requireNonNegative(const std::string& source, const char* key, double value) {
  if (!std::isfinite(value) || value < 0.0) {
    throw ConfigError(source, key, fmt::format("must be zero or positive, got {}", value));
  }
}

void requireRigid(const std::string& source, const char* key, const Eigen::Isometry3d& T) {
  if (!T.matrix().allFinite()) throw ConfigError(source, key, "has non-finite entries");
  const Eigen::Matrix3d R = T.linear();
  const double orthogonality = (R.transpose() * R - Eigen::Matrix3d::Identity()).norm();
  // 1e-3 admits the 6-7 significant digits config files print rotations with; anything worse is
  // not a rotation and would silently skew every reprojection.
  if (orthogonality > 1e-3 || R.determinant() < 0.0) {
    throw ConfigError(source, key, fmt::format("rotation part is not a rotation (|R^T R - I| = {:.2g})", orthogonality));
  }
}

}  // namespace

void EstimatorConfig::validate(const std::string& source) const {
  if (num_cameras != 1 && num_cameras != 2) {
    throw ConfigError(source, "num_of_cam", fmt::format("must be 1 or 2, got {}", num_cameras));
  }
  if (!use_imu && num_cameras != 2) {
    throw ConfigError(source, "imu", "running without an IMU needs a stereo camera (num_of_cam: 2)");
  }
  requireRigid(source, "body_T_cam0", T_body_cam[0]);
  if (num_cameras == 2) requireRigid(source, "body_T_cam1", T_body_cam[1]);
  // Per-sample noise (VINS' meaning, imu_noise.h): positive, and below what would leave the IMU
  // without information. An accelerometer whose every sample is off by ~1 g, a gyroscope off by
  // 1 rad/s (57 deg/s), or biases that walk that far per sample measure nothing; VINS-Fusion's
  // (inflated) EuRoC values are 0.1, 0.01, 0.001, 0.0001.
  requirePositiveAtMost(source, "acc_n", imu_noise.acc_n, 10.0, "m/s^2", "1 g of noise per sample");
  requirePositiveAtMost(source, "gyr_n", imu_noise.gyr_n, 1.0, "rad/s", "57 deg/s of noise per sample");
  requirePositiveAtMost(source, "acc_w", imu_noise.acc_w, 1.0, "m/s^3");
  requirePositiveAtMost(source, "gyr_w", imu_noise.gyr_w, 0.1, "rad/s^2");
  // Gravity on Earth's surface is 9.780 (equator) to 9.832 m/s^2 (poles), 0.003 m/s^2 less per
  // km of height; 9.0 .. 10.5 leaves room for an accelerometer's scale error and refuses typing
  // errors (98.1 gave an 868 m trajectory, 1e300 infinite positions).
  requireWithin(source, "g_norm", g_norm, 9.0, 10.5, "m/s^2", "the range of Earth's gravity");
  if (window_size < 4 || window_size > 100) {
    throw ConfigError(source, "window_size", fmt::format("must be between 4 and 100, got {}", window_size));
  }
  // In pixels of the 460 px virtual focal length: 460 px is 45 deg of parallax, already far
  // beyond what consecutive keyframes see.
  requireWithin(source, "keyframe_parallax", keyframe_parallax, 0.0, 1000.0, "px");
  requirePositive(source, "focal_length", focal_length);
  requirePositive(source, "feature_sigma_px", feature_sigma_px);
  requirePositive(source, "huber_scale", huber_scale);
  requirePositive(source, "min_depth", min_depth);
  requirePositive(source, "max_depth", max_depth);
  if (max_depth <= min_depth) throw ConfigError(source, "max_depth", "must be larger than min_depth");
  requirePositive(source, "init_depth", init_depth);
  if (min_track_length < 2) {
    throw ConfigError(source, "min_track_length", fmt::format("must be at least 2, got {}", min_track_length));
  }
  requirePositive(source, "outlier_reprojection_px", outlier_reprojection_px);
  // A budget per window solve; 1000 s is the pipeline's "no limit" of deterministic runs (the
  // iteration cap bounds them), anything above is a typing error.
  requirePositiveAtMost(source, "max_solver_time", max_solver_time, 1000.0, "s");
  // VINS runs 8; Gauss-Newton on a window converges in tens, so 1000 is only ever a typing error.
  requireWithin(source, "max_num_iterations", max_num_iterations, 1, 1000);
  requireWithin(source, "solver_threads", solver_threads, 1, 256);
  const int mode = static_cast<int>(estimate_extrinsic);
  if (mode < 0 || mode > 2) {
    throw ConfigError(source, "estimate_extrinsic", fmt::format("must be 0, 1 or 2, got {}", mode));
  }
  if (estimate_extrinsic == ExtrinsicMode::kCalibrate) {
    throw ConfigError(source, "estimate_extrinsic",
                      "2 (calibrate the camera-IMU rotation from scratch) is not supported (docs/benchmarks.md, "
                      "'Estimator options'); give body_T_cam as an initial guess and use 1 to refine it online");
  }
  if (keyframe_min_tracked < 0) throw ConfigError(source, "keyframe_min_tracked", "must be >= 0");
  if (keyframe_min_long_tracks < 0) throw ConfigError(source, "keyframe_min_long_tracks", "must be >= 0");
  requireNonNegative(source, "keyframe_max_new_ratio", keyframe_max_new_ratio);
  requirePositive(source, "repropagate_accel_bias", repropagate_accel_bias);
  requirePositive(source, "repropagate_gyro_bias", repropagate_gyro_bias);
  if (!std::isfinite(td) || std::abs(td) > 1.0) {
    throw ConfigError(source, "td", fmt::format("must be a time offset in seconds within [-1, 1], got {}", td));
  }
  if (init.min_correspondences < 8) throw ConfigError(source, "init.min_correspondences", "must be at least 8");
  requireNonNegative(source, "init.min_parallax_px", init.min_parallax_px);
  if (init.min_relative_pose_inliers < 5) {
    throw ConfigError(source, "init.min_relative_pose_inliers", "must be at least 5");
  }
  requirePositive(source, "init.relative_pose_threshold_px", init.relative_pose_threshold_px);
  requirePositive(source, "init.max_gravity_norm_error", init.max_gravity_norm_error);
  requirePositive(source, "init.max_scale", init.max_scale);
  requireNonNegative(source, "init.min_accel_std", init.min_accel_std);
  // Above ~2 m/s^2 of variation a window is a violent manoeuvre: no ordinary flight would start.
  requireWithin(source, "init_min_accel_std_stereo", init.min_accel_std_stereo, 0.0, 2.0, "m/s^2");
  requireNonNegative(source, "init.min_seconds_between_tries", init.min_seconds_between_tries);
  if (init.max_ba_iterations < 1) throw ConfigError(source, "init.max_ba_iterations", "must be at least 1");
  requirePositive(source, "init.max_ba_seconds", init.max_ba_seconds);
  requirePositive(source, "init.sfm_ba_seconds", init.sfm_ba_seconds);
  requireNonNegative(source, "init.min_keyframe_interval", init.min_keyframe_interval);
  requireNonNegative(source, "init.min_window_span", init.min_window_span);
  requirePositive(source, "init.accel_bias_prior_sigma", init.accel_bias_prior_sigma);
  requirePositive(source, "init.gyro_bias_prior_sigma", init.gyro_bias_prior_sigma);
  if (failure.min_tracked_features < 0) throw ConfigError(source, "failure.min_tracked_features", "must be >= 0");
  requireNonNegative(source, "failure.max_seconds_without_tracks", failure.max_seconds_without_tracks);
  if (failure.max_frames_without_tracks < 0) {
    throw ConfigError(source, "failure.max_frames_without_tracks", "must be >= 0");
  }
  requirePositive(source, "failure.max_accel_bias", failure.max_accel_bias);
  requirePositive(source, "failure.max_gyro_bias", failure.max_gyro_bias);
  requirePositive(source, "failure.max_translation_jump", failure.max_translation_jump);
  requirePositive(source, "failure.max_vertical_jump", failure.max_vertical_jump);
  requirePositive(source, "failure.max_rotation_jump_deg", failure.max_rotation_jump_deg);
  requirePositive(source, "failure.max_dead_reckoning_s", failure.max_dead_reckoning_s);
  requirePositive(source, "failure.max_speed", failure.max_speed);
  requirePositive(source, "acc_max", imu_faults.accel_range);
  requirePositive(source, "gyr_max", imu_faults.gyro_range);
  if (!(imu_faults.max_gap_periods >= 2.0 && imu_faults.max_gap_periods <= 1000.0))
    throw ConfigError(source, "imu_max_gap_periods",
                      fmt::format("must be between 2 and 1000 sample periods, got {}", imu_faults.max_gap_periods));
  requireNonNegative(source, "imu_max_bridged_gap", imu_faults.max_bridged_gap_s);
}

EstimatorConfig EstimatorConfig::withoutTimeBudgets() const {
  EstimatorConfig c = *this;
  constexpr double kNoTimeLimit = 1e3;  // [s] far beyond any iteration cap's run time
  c.max_solver_time = kNoTimeLimit;
  c.init.max_ba_seconds = kNoTimeLimit;
  c.init.sfm_ba_seconds = kNoTimeLimit;
  c.solver_threads = 1;
  return c;
}

}  // namespace supervins
