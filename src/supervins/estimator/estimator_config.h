#pragma once
// Every setting of the sliding-window back end, with the VINS-Fusion config key it comes from
// (where there is one) and its default. The config-file reader fills this struct; tests build
// it directly. `validate()` rejects values the estimator cannot work with, naming the key.
// Each tunable is one row of estimatorOptionTable() (estimator_options.cpp: key, bounds, unit,
// meaning), under `estimator.`, `estimator.init.` or `estimator.failure.` where VINS-Fusion has
// no name for it; a new field gets a row there to be settable from a config file.

#include <array>
#include <cmath>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "supervins/imu/imu_noise.h"

namespace supervins {

/// cam1 observations after a track's anchor frame (`estimator.stereo_beyond_anchor`):
/// kReprojection: each is a reprojection residual of its own (VINS-Fusion); kNone: cam1 only at
/// the anchor, where it fixes the depth; kDisparity: each is the difference of its cam1 and cam0
/// reprojection residuals in that frame, so that an error the two share (a drifted track that the
/// stereo match followed) cancels and only the stereo geometry is measured.
enum class StereoResiduals { kReprojection, kNone, kDisparity };

/// VINS-Fusion's `estimate_extrinsic`.
enum class ExtrinsicMode {
  kFixed = 0,     ///< 0: body_T_cam is exact; never estimated.
  kRefine = 1,    ///< 1: body_T_cam is a good initial guess; optimised online in the window.
  kCalibrate = 2  ///< 2: no usable guess (refused by validate(): docs/benchmarks.md, "Estimator options").
};

struct EstimatorInitConfig {
  /// Monocular SfM needs a frame in the window that shares at least this many features with the
  /// newest frame (VINS-Mono: 20) and has enough parallax to it (`min_parallax_px`); stereo
  /// initialisation needs this many triangulated landmarks in every frame of the window.
  int min_correspondences = 20;
  /// The monocular reference frame's average parallax to the newest frame, in pixels at
  /// `focal_length` (VINS: 30).
  double min_parallax_px = 30.0;
  /// Minimum inlier count of the 5-point relative pose (VINS: 12).
  int min_relative_pose_inliers = 12;
  /// RANSAC threshold of the 5-point relative pose, in pixels at `focal_length` (VINS: 0.3).
  double relative_pose_threshold_px = 0.3;
  /// Visual-inertial alignment fails when the estimated gravity norm differs from `g_norm` by
  /// more than this [m/s^2] (VINS: 0.5) ...
  double max_gravity_norm_error = 0.5;
  /// ... or when the estimated metric scale is not positive / above this bound.
  double max_scale = 1000.0;
  /// Minimum standard deviation of the accelerometer over the window [m/s^2] before a monocular
  /// initialisation is tried; 0 disables the check (VINS computes it but does not enforce it).
  double min_accel_std = 0.0;
  /// `estimator.init.min_accel_std_stereo`: the same for a stereo-inertial initialisation [m/s^2]; 0 (the
  /// default) initialises while the body hovers, where accelerometer bias and tilt cannot be told
  /// apart (docs/benchmarks.md, "Difficult motion (issue 21)").
  double min_accel_std_stereo = 0.0;
  /// Minimum time between two monocular initialisation tries [s] (VINS: 0.1), so that a
  /// failing SfM does not run on every frame.
  double min_seconds_between_tries = 0.1;
  /// While a monocular window is being collected for initialisation, a frame is kept only if it
  /// is at least this far [s] from the previous kept frame (besides passing the parallax test),
  /// so that the window spans about window_size * this: scale and accelerometer bias separate
  /// only over a couple of seconds of motion (on simulated data a 0.5 s window leaves the scale
  /// 10-20 % off, a 1.5 s one up to 9 %, a 2 s one within 4 %).
  double min_keyframe_interval = 0.2;
  /// ... and monocular initialisation is tried only once the window spans this long [s]. Keep
  /// it a little below window_size * min_keyframe_interval, which frame-time jitter can miss.
  double min_window_span = 1.8;
  /// Iteration cap and time budget [s] of the first window solve after an initialisation,
  /// which starts from the linear alignment (VINS gives it the normal budget; a monocular
  /// scale that is 20-50 % off needs more).
  int max_ba_iterations = 30;
  double max_ba_seconds = 0.3;
  /// Time budget [s] of the monocular SfM's bundle adjustment over the window (VINS: 0.2 s,
  /// with SfmOptions' iteration cap of 50).
  double sfm_ba_seconds = 0.2;
  /// Standard deviations of the prior put on the biases when the window is initialised, until
  /// marginalisation carries real information: without it the accelerometer bias is nearly
  /// unobservable over a short first window and trades off against scale and gravity.
  double accel_bias_prior_sigma = 0.2;  ///< [m/s^2]
  double gyro_bias_prior_sigma = 0.05;  ///< [rad/s]
};

struct EstimatorFailureConfig {
  /// Fewer tracked (triangulated) features than this in the newest frame counts as a failure
  /// (VINS-Fusion logs this case at 2 but does not act on it).
  int min_tracked_features = 4;
  /// With the IMU: how long the feature count may stay below `min_tracked_features` before the
  /// estimator declares a failure [s]. Meanwhile the IMU factors carry the window's states (a
  /// camera blacked out, saturated or covered for a moment), and the features detected when the
  /// images come back are triangulated from those states, so a short outage costs no
  /// re-initialisation. 1 s: with the window's bias estimates a MEMS IMU's position error after
  /// 1 s is a few cm (0.5 * 0.05 m/s^2 * 1 s^2), and a 0.5 s black-out in the fault benchmark
  /// costs nothing (docs/robustness.md); a monocular re-initialisation takes ~2 s.
  double max_seconds_without_tracks = 1.0;
  /// Without the IMU (`imu: 0`): number of consecutive frames the feature count may stay below
  /// `min_tracked_features` before the estimator declares a failure (nothing carries the state).
  int max_frames_without_tracks = 10;
  /// Accelerometer bias norm above which the solution is considered diverged [m/s^2] (VINS: 2.5).
  double max_accel_bias = 2.5;
  /// Gyroscope bias norm above which the solution is considered diverged [rad/s] (VINS: 1.0).
  double max_gyro_bias = 1.0;
  /// Largest plausible change of the newest position between two solves [m] (VINS: 5).
  double max_translation_jump = 5.0;
  /// Largest plausible change of the newest height between two solves [m] (VINS: 1).
  double max_vertical_jump = 1.0;
  /// Largest plausible change of the newest orientation between two solves [deg] (VINS: 50).
  double max_rotation_jump_deg = 50.0;
  /// While re-initialising, the output is the last good state carried by the IMU alone for at
  /// most this long [s] (a MEMS IMU's position error grows with t^2: ~0.2 m after 2 s at a
  /// 0.1 m/s^2 bias); after that the position is held. Either way those poses are flagged lost.
  /// 3 s covers a monocular re-initialisation (a window spanning init.min_window_span, 1.8 s,
  /// after the images are back: 2.25 s after the failure in the tests), so that the new window
  /// is anchored to where the body got to rather than to a held pose it has left.
  double max_dead_reckoning_s = 3.0;
  /// A state faster than this [m/s] is not plausible (a diverged solve or broken IMU data): it
  /// is a failure, and a dead-reckoned state this fast is not used to anchor the next window.
  double max_speed = 50.0;
};

/// What the estimator does with IMU data that a working sensor cannot produce: holes in the
/// stream (dropped samples, a driver hiccup), readings beyond the sensor's range and samples
/// out of time order. Rejected samples are dropped and counted (EstimatorFaultCounts); the hole
/// they leave is treated like any other.
struct EstimatorImuFaultConfig {
  /// A reading beyond these magnitudes is not physical for the sensor and is dropped. Defaults
  /// cover the common MEMS full scales (EuRoC's ADIS16448: 18 g / 1000 deg/s; most drone and
  /// phone IMUs: 16 g / 2000 deg/s), so that only broken data is dropped.
  double accel_range = 20.0 * 9.81;      ///< `acc_max` [m/s^2]
  double gyro_range = 2000.0 * M_PI / 180.0;  ///< `gyr_max` [rad/s]
  /// Two consecutive samples farther apart than this many nominal sample periods (the median of
  /// the first intervals of the stream) leave a gap: the pre-integration across it is not used.
  /// At 200 Hz, 5 periods are 25 ms; a single dropped sample (2 periods) is interpolated over.
  double max_gap_periods = 5.0;
  /// Gaps up to this long [s] are bridged while tracking: the frames across the gap get no IMU
  /// factor between them, their poses come from PnP on the window's landmarks and the window's
  /// other IMU factors carry velocity, gravity and biases. Longer gaps, and any gap while
  /// initialising, restart the estimator (the IMU chain of the window is broken).
  double max_bridged_gap_s = 2.0;
};

struct EstimatorConfig {
  // --- sensors -------------------------------------------------------------------------------
  /// `imu`: fuse the IMU. Without it only stereo is supported (scale comes from the baseline).
  bool use_imu = true;
  /// `num_of_cam`: 1 (monocular) or 2 (stereo).
  int num_cameras = 1;
  /// `body_T_cam0`, `body_T_cam1`: camera-to-IMU extrinsics (p_body = T_body_cam * p_cam).
  std::array<Eigen::Isometry3d, 2> T_body_cam = {Eigen::Isometry3d::Identity(), Eigen::Isometry3d::Identity()};
  /// `acc_n`, `gyr_n`, `acc_w`, `gyr_w`.
  ImuNoise imu_noise;
  /// `g_norm`: local gravity magnitude [m/s^2] (VINS-Fusion EuRoC: 9.81007).
  double g_norm = 9.81007;

  // --- window and keyframes ------------------------------------------------------------------
  /// Number of keyframes in the sliding window (VINS: WINDOW_SIZE 10); the window holds this
  /// many keyframes plus the newest frame.
  int window_size = 10;
  /// `keyframe_parallax`: the newest frame becomes a keyframe when the average parallax of the
  /// features it shares with the window is at least this, in pixels at `focal_length`.
  double keyframe_parallax = 10.0;
  /// VINS-Fusion's other keyframe triggers: the newest frame's predecessor is kept as a keyframe
  /// whenever fewer than this many features were tracked into the newest frame ...
  int keyframe_min_tracked = 20;
  /// ... or fewer than this many of them have been tracked for at least 4 frames ...
  int keyframe_min_long_tracks = 40;
  /// ... or more than this fraction of the tracked count is new.
  double keyframe_max_new_ratio = 0.5;
  /// Virtual focal length [px] that converts normalised-plane quantities to pixels for the
  /// parallax test, the reprojection weight and the outlier threshold (VINS: FOCAL_LENGTH 460).
  double focal_length = 460.0;
  /// Standard deviation of a feature measurement in pixels at `focal_length` (VINS: 1.5).
  double feature_sigma_px = 1.5;
  /// How a track's cam1 matches in frames after its anchor enter the problem. The front end
  /// matches cam1 from the tracked cam0 position, so such a match carries the cam0 track's own
  /// error (issue 21 measured a slope of 0.94-1.0 on it).
  StereoResiduals stereo_beyond_anchor = StereoResiduals::kReprojection;
  /// Huber loss scale on the whitened reprojection residual (VINS: HuberLoss(1.0)).
  double huber_scale = 1.0;
  /// Features triangulated closer than this [m] in their first frame are put at `init_depth`
  /// and left to the optimiser (VINS: 0.1).
  double min_depth = 0.1;
  /// Features triangulated farther than this [m] are not used (no usable parallax).
  double max_depth = 100.0;
  /// Initial depth of features that could not be triangulated [m] (VINS: INIT_DEPTH 5).
  double init_depth = 5.0;
  /// Features are used in the optimisation once seen in at least this many frames (VINS: 4);
  /// a feature seen by both cameras of its first frame is usable from its second frame on.
  int min_track_length = 4;
  /// After each solve, features whose mean reprojection error exceeds this [px at focal_length]
  /// are removed (VINS-Fusion outlierRejection: 3).
  double outlier_reprojection_px = 3.0;

  // --- solver --------------------------------------------------------------------------------
  /// `max_solver_time`: wall-clock budget of one window solve [s].
  double max_solver_time = 0.04;
  /// `max_num_iterations`: iteration cap of one window solve.
  int max_num_iterations = 8;
  /// A window frame's pre-integration is re-propagated when the bias estimate moved farther than
  /// this from its linearisation point (first-order correction is accurate below it).
  double repropagate_accel_bias = 0.1;  ///< [m/s^2]
  double repropagate_gyro_bias = 0.01;  ///< [rad/s]
  /// Threads Ceres may use for Jacobian evaluation and the linear solver.
  int solver_threads = 1;
  /// `estimator.first_estimate_jacobians`: 1 linearises the factors of a marginalisation at the prior's
  /// linearisation point for every state the prior already holds (FEJ), so that global yaw stays
  /// exactly unobservable; 0 (the default, VINS-Fusion's way) relinearises at the current
  /// estimates, which gives the prior spurious yaw information. On MH_04 flights FEJ changed the
  /// ATE by -15 % to +12 % (docs/benchmarks.md, "Difficult motion (issue 21)"); off until the
  /// suite's regression runs say otherwise.
  bool first_estimate_jacobians = false;

  // --- online calibration --------------------------------------------------------------------
  /// `estimate_extrinsic`.
  ExtrinsicMode estimate_extrinsic = ExtrinsicMode::kFixed;
  /// `estimate_td`: estimate the camera-IMU time offset online.
  bool estimate_td = false;
  /// `td` [s]: initial time offset, t_imu = t_cam + td.
  double td = 0.0;

  // --- initialisation and failure ------------------------------------------------------------
  EstimatorInitConfig init;
  EstimatorFailureConfig failure;
  EstimatorImuFaultConfig imu_faults;

  /// Fill EstimatorUpdate::window every frame (poses and landmarks of the window keyframes, for
  /// loop closure). Costs a copy of the window per frame.
  bool report_window = true;

  /// Throws ConfigError(source, key, what) for the first unusable value.
  void validate(const std::string& source = "estimator config") const;

  /// This configuration with every wall-clock budget (window solve, first solve after an
  /// initialisation, monocular SfM) lifted and one solver thread: runs bounded by iteration
  /// caps only give the same estimate whatever the machine's load (`run --deterministic`).
  EstimatorConfig withoutTimeBudgets() const;
};

}  // namespace supervins
