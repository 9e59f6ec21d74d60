#include "supervins/config/vins_config.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <set>

#include <fmt/format.h>

#include "supervins/common/bounds.h"
#include "supervins/common/error.h"
#include "supervins/common/yaml_file.h"
#include "supervins/config/vins_camera_calib.h"
#include "supervins/imu/imu_noise.h"
#include "supervins/io/camera_calibration_check.h"

namespace supervins {

namespace {

// Keys VINS-Fusion and SuperVINS configs carry that this system has no use for (output
// folders, GPU switches, loop-closure files): present in real files, never a typo.
const std::set<std::string>& ignoredVinsKeys() {
  static const std::set<std::string> keys = {"output_path",
                                             "use_gpu",
                                             "use_gpu_acc_flow",
                                             "use_gpu_ceres",
                                             "load_previous_pose_graph",
                                             "pose_graph_save_path",
                                             "save_image",
                                             "voc_relative_path",
                                             "fisheye",
                                             "fisheye_mask",
                                             "pose_graph_path",
                                             "rolling_shutter",
                                             "rolling_shutter_tr",
                                             "model_type",
                                             "camera_name",
                                             "distortion_parameters",
                                             "projection_parameters"};
  return keys;
}

const std::set<std::string>& readKeys() {
  static const std::set<std::string> keys = {"imu",
                                             "num_of_cam",
                                             "cam0_calib",
                                             "cam1_calib",
                                             "image_width",
                                             "image_height",
                                             "body_T_cam0",
                                             "body_T_cam1",
                                             "acc_n",
                                             "gyr_n",
                                             "acc_w",
                                             "gyr_w",
                                             "g_norm",
                                             "max_cnt",
                                             "min_dist",
                                             "F_threshold",
                                             "flow_back",
                                             "keyframe_parallax",
                                             "max_solver_time",
                                             "max_num_iterations",
                                             "estimate_extrinsic",
                                             "estimate_td",
                                             "td",
                                             "freq",
                                             "show_track",
                                             "multiple_thread",
                                             "matche_score_threshold",
                                             "ransacReprojThreshold",
                                             "extractor_weight_path",
                                             "matcher_weight_path",
                                             "window_size",
                                             "solver_threads",
                                             "first_estimate_jacobians",
                                             "init_min_accel_std_stereo",
                                             "klt_window",
                                             "klt_levels",
                                             "flow_back_max_error",
                                             "shi_tomasi_quality",
                                             "stereo_epipolar_threshold",
                                             "equalize",
                                             "acc_max",
                                             "gyr_max",
                                             "imu_max_gap_periods",
                                             "imu_max_bridged_gap",
                                             "imu_topic",
                                             "image0_topic",
                                             "image1_topic"};
  return keys;
}

// VINS writes switches as 0/1; YAML spellings true/false are accepted too.
bool readFlag(const YamlFile& yaml, const std::string& key) {
  const std::string text = yaml.getString(key);
  if (text == "1" || text == "true" || text == "True") return true;
  if (text == "0" || text == "false" || text == "False") return false;
  yaml.fail(key, fmt::format("expected 0 or 1, found '{}'", text));
}

bool readFlag(const YamlFile& yaml, const std::string& key, bool fallback) {
  return yaml.has(key) ? readFlag(yaml, key) : fallback;
}

Eigen::Isometry3d readExtrinsics(const YamlFile& yaml, const std::string& key) {
  const Eigen::Matrix4d m = yaml.getMatrix(key, 4, 4);
  const Eigen::Matrix3d R = m.topLeftCorner<3, 3>();
  // 1e-3 admits rotations printed with 6-7 significant digits, as config files have them.
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-3 || R.determinant() < 0.0)
    yaml.fail(key, "the rotation block is not a rotation matrix");
  if ((m.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-9)
    yaml.fail(key, "the last row must be [0, 0, 0, 1]");
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Quaterniond(R).normalized().toRotationMatrix();
  T.translation() = m.topRightCorner<3, 1>();
  return T;
}

std::filesystem::path resolve(const std::filesystem::path& config_dir, const std::string& value) {
  const std::filesystem::path p(value);
  return p.is_absolute() ? p : config_dir / p;
}

void readCamera(const YamlFile& yaml, int index, const VinsConfigOptions& options, VinsConfig& out) {
  const std::string calib_key = fmt::format("cam{}_calib", index);
  const std::string extrinsics_key = fmt::format("body_T_cam{}", index);
  const std::optional<CameraCalibration>& from_dataset = index == 0 ? options.dataset.cam0 : options.dataset.cam1;
  const std::filesystem::path dir = std::filesystem::path(yaml.path()).parent_path();

  CameraCalibration camera;
  if (yaml.has(calib_key)) {
    const std::filesystem::path file = resolve(dir, yaml.getString(calib_key));
    std::error_code ec;
    if (!std::filesystem::is_regular_file(file, ec))
      yaml.fail(calib_key, fmt::format("calibration file '{}' does not exist", file.string()));
    camera = readVinsCameraCalib(file);
    if (from_dataset) camera.rate_hz = from_dataset->rate_hz;
    out.provenance.push_back(fmt::format("cam{} intrinsics: {}", index, file.string()));
  } else if (from_dataset) {
    camera = *from_dataset;
    out.provenance.push_back(
        fmt::format("cam{} intrinsics: {} cam{}/sensor.yaml", index, options.dataset.source, index));
  } else {
    yaml.fail(calib_key, "missing, and there is no dataset calibration to take it from");
  }

  if (yaml.has(extrinsics_key)) {
    camera.T_B_S = readExtrinsics(yaml, extrinsics_key);
    out.provenance.push_back(fmt::format("cam{} extrinsics: {} {}", index, yaml.path(), extrinsics_key));
  } else if (from_dataset) {
    // The estimator's body is the IMU; EuRoC's T_BS is relative to the rig's body frame, which
    // the IMU's own T_BS relates to (identity on EuRoC).
    const Eigen::Isometry3d T_body_imu =
        options.dataset.imu ? options.dataset.imu->T_B_S : Eigen::Isometry3d::Identity();
    camera.T_B_S = T_body_imu.inverse() * from_dataset->T_B_S;
    out.provenance.push_back(
        fmt::format("cam{} extrinsics: {} cam{}/sensor.yaml T_BS", index, options.dataset.source, index));
  } else {
    yaml.fail(extrinsics_key, "missing, and there is no dataset calibration to take it from");
  }

  if (yaml.has("image_width") && yaml.getInt("image_width") != camera.width)
    yaml.fail("image_width",
              fmt::format("is {}, but the cam{} calibration says {}", yaml.getInt("image_width"), index, camera.width));
  if (yaml.has("image_height") && yaml.getInt("image_height") != camera.height)
    yaml.fail("image_height", fmt::format("is {}, but the cam{} calibration says {}", yaml.getInt("image_height"),
                                          index, camera.height));
  out.cameras.push_back(camera);
  out.estimator.T_body_cam[static_cast<std::size_t>(index)] = camera.T_B_S;
}

void readImuNoise(const YamlFile& yaml, const VinsConfigOptions& options, VinsConfig& out) {
  const std::array<const char*, 4> keys = {"acc_n", "gyr_n", "acc_w", "gyr_w"};
  const auto present = std::count_if(keys.begin(), keys.end(), [&](const char* k) { return yaml.has(k); });
  if (present == 0 && options.dataset.imu) {
    const ImuCalibration& c = *options.dataset.imu;
    if (!(c.rate_hz > 0.0)) yaml.fail("acc_n", "missing, and the dataset IMU calibration has no rate_hz");
    out.estimator.imu_noise = ImuNoise::fromDensities(c.accelerometer_noise_density, c.gyroscope_noise_density,
                                                      c.accelerometer_random_walk, c.gyroscope_random_walk, c.rate_hz);
    out.provenance.push_back(
        fmt::format("IMU noise: {} imu0/sensor.yaml densities at {} Hz", options.dataset.source, c.rate_hz));
    return;
  }
  // Either all four from the file or none: a half-specified noise model is a mistake.
  for (const char* key : keys)
    if (!yaml.has(key)) yaml.fail(key, "missing");
  out.estimator.imu_noise.acc_n = yaml.getDouble("acc_n");
  out.estimator.imu_noise.gyr_n = yaml.getDouble("gyr_n");
  out.estimator.imu_noise.acc_w = yaml.getDouble("acc_w");
  out.estimator.imu_noise.gyr_w = yaml.getDouble("gyr_w");
  out.provenance.push_back(fmt::format("IMU noise: {} acc_n gyr_n acc_w gyr_w", yaml.path()));
}

}  // namespace

VinsTopics readVinsTopics(const YamlFile& yaml) {
  VinsTopics topics;
  topics.imu = yaml.getString("imu_topic", topics.imu);
  topics.image0 = yaml.getString("image0_topic", topics.image0);
  topics.image1 = yaml.getString("image1_topic", topics.image1);
  if (topics.imu.empty()) yaml.fail("imu_topic", "must not be empty");
  if (topics.image0.empty()) yaml.fail("image0_topic", "must not be empty");
  if (topics.image1.empty()) yaml.fail("image1_topic", "must not be empty");
  return topics;
}

VinsTopics readVinsTopics(const std::filesystem::path& path) {
  return readVinsTopics(YamlFile(path));
}

FrontendConfig readFrontendConfig(const YamlFile& yaml) {
  FrontendConfig f;
  f.max_cnt = yaml.getInt("max_cnt");
  f.min_dist = yaml.getDouble("min_dist");
  f.f_threshold = yaml.getDouble("F_threshold");
  f.flow_back = readFlag(yaml, "flow_back");
  f.equalize = readFlag(yaml, "equalize", f.equalize);
  f.klt_window = yaml.getInt("klt_window", f.klt_window);
  f.klt_levels = yaml.getInt("klt_levels", f.klt_levels);
  f.flow_back_max_error_px = yaml.getDouble("flow_back_max_error", f.flow_back_max_error_px);
  f.shi_tomasi_quality = yaml.getDouble("shi_tomasi_quality", f.shi_tomasi_quality);
  f.stereo_epipolar_threshold_px = yaml.getDouble("stereo_epipolar_threshold", f.stereo_epipolar_threshold_px);
  f.match_score_threshold = yaml.getDouble("matche_score_threshold", f.match_score_threshold);
  f.ransac_reproj_threshold = yaml.getDouble("ransacReprojThreshold", f.ransac_reproj_threshold);
  const std::filesystem::path dir = std::filesystem::path(yaml.path()).parent_path();
  if (yaml.has("extractor_weight_path"))
    f.extractor_weight_path = resolve(dir, yaml.getString("extractor_weight_path")).string();
  if (yaml.has("matcher_weight_path"))
    f.matcher_weight_path = resolve(dir, yaml.getString("matcher_weight_path")).string();
  f.learned = readLearnedTrackerConfig(yaml, dir, f.learned);
  return f;
}

VinsConfig readVinsConfig(const std::filesystem::path& path, const VinsConfigOptions& options) {
  const YamlFile yaml(path);
  VinsConfig out;
  out.path = path;
  EstimatorConfig& e = out.estimator;
  FrontendConfig& f = out.frontend;

  const int imu = yaml.getInt("imu");
  if (imu != 0 && imu != 1) yaml.fail("imu", fmt::format("must be 0 or 1, found {}", imu));
  e.use_imu = imu == 1;
  e.num_cameras = yaml.getInt("num_of_cam");
  if (e.num_cameras != 1 && e.num_cameras != 2)
    yaml.fail("num_of_cam", fmt::format("must be 1 or 2, found {}", e.num_cameras));
  if (options.num_cameras) e.num_cameras = *options.num_cameras;
  for (int i = 0; i < e.num_cameras; ++i) readCamera(yaml, i, options, out);

  if (e.use_imu) {
    readImuNoise(yaml, options, out);
    e.g_norm = yaml.getDouble("g_norm");
  } else {
    e.g_norm = yaml.getDouble("g_norm", e.g_norm);
  }

  f = readFrontendConfig(yaml);

  e.keyframe_parallax = yaml.getDouble("keyframe_parallax");
  e.max_solver_time = yaml.getDouble("max_solver_time");
  e.max_num_iterations = yaml.getInt("max_num_iterations");
  const int extrinsic_mode = yaml.getInt("estimate_extrinsic");
  if (extrinsic_mode < 0 || extrinsic_mode > 2)
    yaml.fail("estimate_extrinsic", fmt::format("must be 0, 1 or 2, found {}", extrinsic_mode));
  e.estimate_extrinsic = static_cast<ExtrinsicMode>(extrinsic_mode);
  e.estimate_td = readFlag(yaml, "estimate_td");
  e.td = yaml.getDouble("td");
  e.window_size = yaml.getInt("window_size", e.window_size);
  e.solver_threads = yaml.getInt("solver_threads", e.solver_threads);
  e.first_estimate_jacobians = readFlag(yaml, "first_estimate_jacobians", e.first_estimate_jacobians);
  e.init.min_accel_std_stereo = yaml.getDouble("init_min_accel_std_stereo", e.init.min_accel_std_stereo);
  // IMU fault handling (EstimatorImuFaultConfig): sensor range [m/s^2, rad/s] and gap policy [s].
  e.imu_faults.accel_range = yaml.getDouble("acc_max", e.imu_faults.accel_range);
  e.imu_faults.gyro_range = yaml.getDouble("gyr_max", e.imu_faults.gyro_range);
  e.imu_faults.max_gap_periods = yaml.getDouble("imu_max_gap_periods", e.imu_faults.max_gap_periods);
  e.imu_faults.max_bridged_gap_s = yaml.getDouble("imu_max_bridged_gap", e.imu_faults.max_bridged_gap_s);
  // One virtual focal length for the front end's thresholds and the estimator's pixel units.
  f.virtual_focal_px = e.focal_length;

  out.freq = yaml.getDouble("freq", 0.0);
  // 0 (every frame) or a rate a camera can have.
  if (!(out.freq == 0.0 || within(out.freq, kMinCameraRateHz, kMaxCameraRateHz)))
    yaml.fail("freq", fmt::format("must be 0 (every frame) or within [{}, {}] Hz, found {}", kMinCameraRateHz,
                                  kMaxCameraRateHz, out.freq));
  // A mask radius beyond the image's longer side keeps one feature per image (and a huge one
  // costs seconds a frame): a typing error, or a value meant for another camera.
  for (const CameraCalibration& camera : out.cameras) {
    const int side = std::max(camera.width, camera.height);
    if (!(f.min_dist <= side))
      yaml.fail("min_dist", fmt::format("must be at most the image's longer side, {} px, found {}", side, f.min_dist));
  }
  out.show_track = readFlag(yaml, "show_track", false);
  out.multiple_thread = readFlag(yaml, "multiple_thread", true);
  out.topics = readVinsTopics(yaml);

  for (const auto& entry : yaml.root()) {
    const std::string key = entry.first.as<std::string>();
    if (readKeys().count(key) == 0 && ignoredVinsKeys().count(key) == 0 && learnedTrackerConfigKeys().count(key) == 0)
      out.unknown_keys.push_back(key);
  }

  f.validate(yaml.path());
  e.validate(yaml.path());
  return out;
}

}  // namespace supervins
