#include "supervins/estimator/estimator_options.h"

namespace supervins {

namespace {


OptionTable<EstimatorInitConfig> initTable() {
  OptionTable<EstimatorInitConfig> t;
  const std::string p = "estimator.init.";
  t.number(p + "min_correspondences", SV_FIELD(min_correspondences), Bounds::atLeast(8), "",
           "features the monocular SfM reference frame shares with the newest frame; stereo: triangulated landmarks "
           "per window frame (VINS: 20)");
  t.number(p + "min_parallax_px", SV_FIELD(min_parallax_px), Bounds::nonNegative(), "px",
           "average parallax of the monocular reference frame to the newest, at focal_length (VINS: 30)");
  t.number(p + "min_relative_pose_inliers", SV_FIELD(min_relative_pose_inliers), Bounds::atLeast(5), "",
           "inliers of the 5-point relative pose (VINS: 12)");
  t.number(p + "relative_pose_threshold_px", SV_FIELD(relative_pose_threshold_px), Bounds::positive(), "px",
           "RANSAC threshold of the 5-point relative pose at focal_length (VINS: 0.3)");
  t.number(p + "max_gravity_norm_error", SV_FIELD(max_gravity_norm_error), Bounds::positive(), "m/s^2",
           "visual-inertial alignment fails beyond this gravity norm error (VINS: 0.5)");
  t.number(p + "max_scale", SV_FIELD(max_scale), Bounds::positive(), "",
           "visual-inertial alignment fails for a metric scale above this");
  t.number(p + "min_accel_std", SV_FIELD(min_accel_std), Bounds::nonNegative(), "m/s^2",
           "accelerometer excitation before a monocular initialisation is tried (0: no check)");
  // Above ~2 m/s^2 of variation a window is a violent manoeuvre: no ordinary flight would start.
  t.number(p + "min_accel_std_stereo", SV_FIELD(min_accel_std_stereo), Bounds::closed(0.0, 2.0), "m/s^2",
           "accelerometer excitation before a stereo initialisation is tried (0: no check; issue 21)");
  t.number(p + "min_seconds_between_tries", SV_FIELD(min_seconds_between_tries), Bounds::nonNegative(), "s",
           "time between two monocular initialisation tries (VINS: 0.1)");
  t.number(p + "min_keyframe_interval", SV_FIELD(min_keyframe_interval), Bounds::nonNegative(), "s",
           "least time between kept frames while a monocular window is collected");
  t.number(p + "min_window_span", SV_FIELD(min_window_span), Bounds::nonNegative(), "s",
           "monocular initialisation is tried once the window spans this long");
  t.number(p + "max_ba_iterations", SV_FIELD(max_ba_iterations), Bounds::atLeast(1), "",
           "iteration cap of the first window solve after an initialisation");
  t.number(p + "max_ba_seconds", SV_FIELD(max_ba_seconds), Bounds::positive(), "s",
           "time budget of the first window solve after an initialisation (lifted by --deterministic)");
  t.number(p + "sfm_ba_seconds", SV_FIELD(sfm_ba_seconds), Bounds::positive(), "s",
           "time budget of the monocular SfM's bundle adjustment (VINS: 0.2; lifted by --deterministic)");
  t.number(p + "accel_bias_prior_sigma", SV_FIELD(accel_bias_prior_sigma), Bounds::positive(), "m/s^2",
           "prior on the accelerometer bias of a newly initialised window");
  t.number(p + "gyro_bias_prior_sigma", SV_FIELD(gyro_bias_prior_sigma), Bounds::positive(), "rad/s",
           "prior on the gyroscope bias of a newly initialised window");
  return t;
}

OptionTable<EstimatorFailureConfig> failureTable() {
  OptionTable<EstimatorFailureConfig> t;
  const std::string p = "estimator.failure.";
  t.number(p + "min_tracked_features", SV_FIELD(min_tracked_features), Bounds::nonNegative(), "",
           "fewer triangulated features in the newest frame count as having no tracks");
  t.number(p + "max_seconds_without_tracks", SV_FIELD(max_seconds_without_tracks), Bounds::nonNegative(), "s",
           "with the IMU: how long the window may have no tracks before a failure");
  t.number(p + "max_frames_without_tracks", SV_FIELD(max_frames_without_tracks), Bounds::nonNegative(), "",
           "without the IMU: frames without tracks before a failure");
  t.number(p + "max_accel_bias", SV_FIELD(max_accel_bias), Bounds::positive(), "m/s^2",
           "accelerometer bias norm beyond which the solution diverged (VINS: 2.5)");
  t.number(p + "max_gyro_bias", SV_FIELD(max_gyro_bias), Bounds::positive(), "rad/s",
           "gyroscope bias norm beyond which the solution diverged (VINS: 1.0)");
  t.number(p + "max_translation_jump", SV_FIELD(max_translation_jump), Bounds::positive(), "m",
           "largest change of the newest position between two solves (VINS: 5)");
  t.number(p + "max_vertical_jump", SV_FIELD(max_vertical_jump), Bounds::positive(), "m",
           "largest change of the newest height between two solves (VINS: 1)");
  t.number(p + "max_rotation_jump_deg", SV_FIELD(max_rotation_jump_deg), Bounds::positive(), "deg",
           "largest change of the newest orientation between two solves (VINS: 50)");
  t.number(p + "max_dead_reckoning_s", SV_FIELD(max_dead_reckoning_s), Bounds::positive(), "s",
           "while re-initialising, the IMU alone carries the output at most this long");
  t.number(p + "max_speed", SV_FIELD(max_speed), Bounds::positive(), "m/s", "a faster state is a failure");
  return t;
}

OptionTable<EstimatorConfig> makeTable() {
  OptionTable<EstimatorConfig> t;
  // VINS-Fusion's keys.
  t.number("acc_n", SV_FIELD(imu_noise.acc_n), Bounds::positiveAtMost(10.0), "m/s^2",
           "accelerometer noise per sample (1 g of noise per sample is the bound)");
  t.number("gyr_n", SV_FIELD(imu_noise.gyr_n), Bounds::positiveAtMost(1.0), "rad/s",
           "gyroscope noise per sample (57 deg/s per sample is the bound)");
  t.number("acc_w", SV_FIELD(imu_noise.acc_w), Bounds::positiveAtMost(1.0), "m/s^3", "accelerometer bias random walk");
  t.number("gyr_w", SV_FIELD(imu_noise.gyr_w), Bounds::positiveAtMost(0.1), "rad/s^2", "gyroscope bias random walk");
  t.number("g_norm", SV_FIELD(g_norm), Bounds::closed(9.0, 10.5), "m/s^2",
           "local gravity (the range of Earth's gravity with room for a scale error)");
  t.number("keyframe_parallax", SV_FIELD(keyframe_parallax), Bounds::closed(0.0, 1000.0), "px",
           "keyframe when the average parallax to the window is at least this, at focal_length")
      .required();
  t.number("max_solver_time", SV_FIELD(max_solver_time), Bounds::positiveAtMost(1000.0), "s",
           "wall-clock budget of one window solve (lifted by --deterministic)")
      .required();
  t.number("max_num_iterations", SV_FIELD(max_num_iterations), Bounds::closed(1, 1000), "",
           "iteration cap of one window solve")
      .required();
  t.choice("estimate_extrinsic", SV_FIELD(estimate_extrinsic),
           std::vector<std::pair<std::string, ExtrinsicMode>>{
               {"0", ExtrinsicMode::kFixed}, {"1", ExtrinsicMode::kRefine}, {"2", ExtrinsicMode::kCalibrate}},
           "0: body_T_cam is exact; 1: refined online; 2: calibrated from scratch (refused)")
      .required();
  t.flag("estimate_td", SV_FIELD(estimate_td), "estimate the camera-IMU time offset online").required();
  t.number("td", SV_FIELD(td), Bounds::closed(-1.0, 1.0), "s", "initial time offset, t_imu = t_cam + td").required();
  // Ours, as they were.
  t.number("window_size", SV_FIELD(window_size), Bounds::closed(4, 100), "", "keyframes in the sliding window");
  t.number("solver_threads", SV_FIELD(solver_threads), Bounds::closed(1, 256), "",
           "Ceres threads (1 with --deterministic)");
  t.number("acc_max", SV_FIELD(imu_faults.accel_range), Bounds::positive(), "m/s^2",
           "accelerometer readings beyond this are dropped");
  t.number("gyr_max", SV_FIELD(imu_faults.gyro_range), Bounds::positive(), "rad/s",
           "gyroscope readings beyond this are dropped");
  t.number("imu_max_gap_periods", SV_FIELD(imu_faults.max_gap_periods), Bounds::closed(2.0, 1000.0),
           "sample periods", "IMU samples farther apart leave a gap");
  t.number("imu_max_bridged_gap", SV_FIELD(imu_faults.max_bridged_gap_s), Bounds::nonNegative(), "s",
           "IMU gaps up to this long are bridged while tracking");
  // The estimator's tunables, under estimator.
  const std::string p = "estimator.";
  t.flag(p + "first_estimate_jacobians", SV_FIELD(first_estimate_jacobians),
         "linearise a marginalisation's factors at the prior's linearisation point (FEJ; off: issue 21 measured it)");
  t.number(p + "focal_length", SV_FIELD(focal_length), Bounds::positive(), "px",
           "virtual focal length of the pixel thresholds (VINS: FOCAL_LENGTH 460)");
  t.number(p + "feature_sigma_px", SV_FIELD(feature_sigma_px), Bounds::positive(), "px",
           "feature measurement standard deviation at focal_length (VINS: 1.5)");
  t.choice(p + "stereo_beyond_anchor", SV_FIELD(stereo_beyond_anchor),
           std::vector<std::pair<std::string, StereoResiduals>>{{"reprojection", StereoResiduals::kReprojection},
                                                                 {"none", StereoResiduals::kNone},
                                                                 {"disparity", StereoResiduals::kDisparity}},
           "cam1 matches after a track's anchor frame: reprojection residuals (VINS-Fusion), none, or disparity "
           "residuals against the same frame's cam0 (issue 21)");
  t.number(p + "huber_scale", SV_FIELD(huber_scale), Bounds::positive(), "",
           "Huber loss scale on the whitened reprojection residual (VINS: 1)");
  t.number(p + "min_depth", SV_FIELD(min_depth), Bounds::positive(), "m",
           "features triangulated closer start at init_depth (VINS: 0.1)");
  t.number(p + "max_depth", SV_FIELD(max_depth), Bounds::positive(), "m", "features triangulated farther are not used");
  t.number(p + "init_depth", SV_FIELD(init_depth), Bounds::positive(), "m",
           "initial depth of features that could not be triangulated (VINS: 5)");
  t.number(p + "min_track_length", SV_FIELD(min_track_length), Bounds::atLeast(2), "",
           "frames a feature needs before it is optimised (VINS: 4)");
  t.number(p + "outlier_reprojection_px", SV_FIELD(outlier_reprojection_px), Bounds::positive(), "px",
           "features with a larger mean reprojection error after a solve are removed (VINS: 3)");
  t.number(p + "keyframe_min_tracked", SV_FIELD(keyframe_min_tracked), Bounds::nonNegative(), "",
           "keyframe when fewer features were tracked into the newest frame (VINS: 20)");
  t.number(p + "keyframe_min_long_tracks", SV_FIELD(keyframe_min_long_tracks), Bounds::nonNegative(), "",
           "keyframe when fewer tracked features are at least 4 frames long (VINS: 40)");
  t.number(p + "keyframe_max_new_ratio", SV_FIELD(keyframe_max_new_ratio), Bounds::nonNegative(), "",
           "keyframe when more than this share of the tracked count is new (VINS: 0.5)");
  t.number(p + "repropagate_accel_bias", SV_FIELD(repropagate_accel_bias), Bounds::positive(), "m/s^2",
           "re-integrate a pre-integration when the accelerometer bias moved farther");
  t.number(p + "repropagate_gyro_bias", SV_FIELD(repropagate_gyro_bias), Bounds::positive(), "rad/s",
           "re-integrate a pre-integration when the gyroscope bias moved farther");
  t.include(initTable(), SV_FIELD(init));
  t.include(failureTable(), SV_FIELD(failure));
  return t;
}


}  // namespace

const OptionTable<EstimatorConfig>& estimatorOptionTable() {
  static const OptionTable<EstimatorConfig> table = makeTable();
  return table;
}

}  // namespace supervins
