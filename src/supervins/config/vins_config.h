#pragma once
// VINS-Fusion / SuperVINS config files, read as they are (OpenCV "%YAML:1.0" with
// !!opencv-matrix), into the typed settings of the front end and the estimator.
//
// Keys and where they go:
//   imu, num_of_cam                      EstimatorConfig::use_imu, num_cameras (required)
//   cam0_calib, cam1_calib               camera intrinsics files, relative to the config's folder
//   image_width, image_height            checked against the intrinsics when present
//   body_T_cam0, body_T_cam1             4x4 camera-to-IMU extrinsics
//   acc_n, gyr_n, acc_w, gyr_w           EstimatorConfig::imu_noise (per-sample stds, VINS' meaning)
//   g_norm                               EstimatorConfig::g_norm (required with an IMU)
//   max_cnt, min_dist, F_threshold, flow_back        FrontendConfig (required)
//   keyframe_parallax, max_solver_time, max_num_iterations, estimate_extrinsic,
//   estimate_td, td                      EstimatorConfig (required)
//   freq                                 VinsConfig::freq (optional, 0 = every frame)
//   show_track, multiple_thread          accepted and ignored, with a warning (optional): no viewer
//                                        here (`run --report` draws the tracks), and the run
//                                        command decides the threads (--deterministic: one)
//   imu_topic, image0_topic, image1_topic  ROS topics of a bag or the node (optional, EuRoC's names)
//   equalize                             FrontendConfig::equalize (VINS-Mono's key, optional)
//   matche_score_threshold, ransacReprojThreshold, extractor_weight_path, matcher_weight_path
//                                        SuperVINS' learned front end (optional)
//   ours (optional): window_size, solver_threads, klt_window, klt_levels, flow_back_max_error,
//   shi_tomasi_quality, stereo_epipolar_threshold, acc_max, gyr_max, imu_max_gap_periods,
//   imu_max_bridged_gap, the learned tracker's keys (frontend/learned_tracker_config.h)
//   estimator.*, estimator.init.*, estimator.failure.*   every other estimator tunable
//                                        (estimator/estimator_options.cpp, docs/configuration.md)
//
// Every key but the calibration ones is a row of a declarative table (common/option_table.h:
// estimatorOptionTable, frontendOptionTable, learnedTrackerOptionTable and the few rows here),
// which reads, bounds and lists it (`supervins run --print-config`). A key nothing reads is
// reported with the closest known key (VinsConfig::warnings).
//
// Calibration the file leaves out (no camX_calib, no body_T_camX, no IMU noise keys) comes from
// the dataset's sensor.yaml files when the caller passes them; otherwise the missing key is an
// error. Every error is a ConfigError naming the file and the key.
//
// Plausibility bounds (a value outside is refused with the key and the bound; NaN and inf are
// refused everywhere; the reasons are beside each check):
//   g_norm 9 .. 10.5 m/s^2 (Earth's gravity, 9.78 .. 9.83, with room for an accelerometer's scale
//   error); acc_n (0, 10] m/s^2, gyr_n (0, 1] rad/s, acc_w (0, 1], gyr_w (0, 0.1] per sample;
//   td [-1, 1] s; freq 0 or 1 .. 1000 Hz; max_cnt 1 .. 10000; min_dist 0 .. the cameras' longer
//   image side [px]; F_threshold, stereo_epipolar_threshold [0, 100] px, ransacReprojThreshold,
//   flow_back_max_error, learned_klt_max_px (0, 100] px; klt_window odd 3 .. 101;
//   keyframe_parallax [0, 1000] px; max_solver_time (0, 1000] s; max_num_iterations 1 .. 1000;
//   window_size 4 .. 100; solver_threads 1 .. 256; learned_max_keypoints 8 .. 20000;
//   learned_long_side 0 or 64 .. 16384. Camera calibrations (either file): see
//   io/camera_calibration_check.h (resolution 1 .. 16384 px, focal lengths 1/100 .. 100x the
//   longer side, principal point on the image, |k| <= 10, |p| <= 0.1, and a distortion that can
//   be inverted over the image).

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "supervins/common/option_table.h"
#include "supervins/estimator/estimator_config.h"
#include "supervins/frontend/frontend_config.h"
#include "supervins/io/euroc_sensor_yaml.h"

namespace supervins {

class YamlFile;

/// Calibration a dataset ships (EuRoC: mav0/{cam0,cam1,imu0}/sensor.yaml).
struct DatasetCalibration {
  std::optional<CameraCalibration> cam0;
  std::optional<CameraCalibration> cam1;
  std::optional<ImuCalibration> imu;
  std::string source = "dataset";  ///< for messages, e.g. the dataset folder
};

struct VinsConfigOptions {
  /// Overrides `num_of_cam` (the run command's --mono / --stereo).
  std::optional<int> num_cameras;
  /// Fallback for calibration keys the config leaves out.
  DatasetCalibration dataset;
};

/// The ROS topics a VINS-Fusion config names: what a bag source (`run --bag`) and the ROS node
/// read. A key the file leaves out takes EuRoC's own name (the EuRoC bags' and `convert`'s).
struct VinsTopics {
  std::string imu = "/imu0";
  std::string image0 = "/cam0/image_raw";
  std::string image1 = "/cam1/image_raw";
};

struct VinsConfig {
  std::filesystem::path path;
  EstimatorConfig estimator;
  FrontendConfig frontend;
  /// One per camera in use: intrinsics, resolution, and T_B_S = body_T_cam (p_body = T p_cam),
  /// where body is the IMU frame. estimator.T_body_cam holds the same extrinsics.
  std::vector<CameraCalibration> cameras;
  /// `freq` [Hz]: at most this many frames per second go to the estimator (the front end
  /// tracks every image); 0 sends every frame.
  double freq = 0.0;
  /// `show_track`: VINS draws the tracks; accepted and ignored (a warning): no viewer here.
  bool show_track = false;
  /// `multiple_thread`: VINS' switch for its threaded pipeline; accepted and ignored (a
  /// warning): the run command decides (two threads, one with --deterministic).
  bool multiple_thread = true;
  /// `imu_topic`, `image0_topic`, `image1_topic`.
  VinsTopics topics;
  /// One line per calibration item saying where it came from, for the run's log.
  std::vector<std::string> provenance;
  /// Keys in the file that nothing reads (possibly typos), for a warning.
  std::vector<std::string> unknown_keys;
  /// What the reader has to say about the file: each unknown key with the closest known key,
  /// keys accepted and ignored. For the run's log (spdlog::warn).
  std::vector<std::string> warnings;
  /// Where each key's value came from when not from its default: "file", "dataset ...",
  /// "--mono" / "--stereo".
  std::map<std::string, std::string> key_sources;
};

/// Every key in effect, in the tables' order, with its value and source (file, default or
/// dataset): `supervins run --print-config`. Calibration (cameras, extrinsics) is listed by
/// key with its provenance.
std::vector<OptionValue> effectiveVinsOptions(const VinsConfig& config);

/// Every key a VINS config file may have that this reader knows (read or deliberately ignored).
std::vector<std::string> knownVinsKeys();

/// The front-end keys of a config file alone (max_cnt, min_dist, F_threshold, flow_back required;
/// the rest optional, weight paths resolved against the file's folder), for tools that run the
/// front end without the estimator (`supervins features`). Each value is bounds-checked as it
/// is read; call validate() after changing any.
FrontendConfig readFrontendConfig(const YamlFile& yaml);

/// The topic keys alone (a bag is opened before the rest of the config is read, since a
/// converted bag carries the calibration the config may leave out). Throws ConfigError.
VinsTopics readVinsTopics(const YamlFile& yaml);
VinsTopics readVinsTopics(const std::filesystem::path& path);

/// Throws ConfigError (file + key) for a missing required key, a wrong matrix size, an unknown
/// camera model, an out-of-range value, or a calibration file that cannot be read.
VinsConfig readVinsConfig(const std::filesystem::path& path, const VinsConfigOptions& options = {});

}  // namespace supervins
