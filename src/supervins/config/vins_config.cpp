#include "supervins/config/vins_config.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <set>
#include <vector>

#include <fmt/format.h>

#include "supervins/common/bounds.h"
#include "supervins/common/error.h"
#include "supervins/common/yaml_file.h"
#include "supervins/config/vins_camera_calib.h"
#include "supervins/estimator/estimator_options.h"
#include "supervins/imu/imu_noise.h"
#include "supervins/io/camera_calibration_check.h"
#include "supervins/io/euroc_sensor_yaml.h"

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

// Keys the reader handles itself, beside the tables: they depend on more than the file (the run
// command's --mono / --stereo, a dataset's calibration).
const std::vector<std::string>& calibrationKeys() {
  static const std::vector<std::string> keys = {"imu",         "num_of_cam",   "cam0_calib",  "cam1_calib",
                                                "image_width", "image_height", "body_T_cam0", "body_T_cam1"};
  return keys;
}

// Keys VINS-Fusion gives a meaning this system does not have: read, checked, then ignored with a
// warning saying why.
const std::map<std::string, std::string>& ignoredWithWarning() {
  static const std::map<std::string, std::string> keys = {
      {"show_track", "there is no viewer (`supervins run --report` draws the tracks)"},
      {"multiple_thread", "the run command decides: front end and estimator in two threads, one with --deterministic"}};
  return keys;
}


OptionTable<VinsTopics> makeTopicsTable() {
  OptionTable<VinsTopics> t;
  t.text("imu_topic", SV_FIELD(imu), "IMU topic of a bag / the node");
  t.text("image0_topic", SV_FIELD(image0), "cam0 image topic");
  t.text("image1_topic", SV_FIELD(image1), "cam1 image topic");
  return t;
}

const OptionTable<VinsTopics>& topicsTable() {
  static const OptionTable<VinsTopics> table = makeTopicsTable();
  return table;
}

OptionTable<VinsConfig> makeVinsTable() {
  OptionTable<VinsConfig> t;
  t.include(estimatorOptionTable(), SV_FIELD(estimator));
  t.include(frontendOptionTable(), SV_FIELD(frontend));
  // 0 (every frame) or a rate a camera can have.
  t.number("freq", SV_FIELD(freq), Bounds::closed(kMinCameraRateHz, kMaxCameraRateHz).orZero(), "Hz",
           "frames per second sent to the estimator (0: every frame)");
  t.flag("show_track", SV_FIELD(show_track), "VINS' track viewer: accepted and ignored");
  t.flag("multiple_thread", SV_FIELD(multiple_thread), "VINS' threaded pipeline: accepted and ignored");
  t.include(topicsTable(), SV_FIELD(topics));
  return t;
}


const OptionTable<VinsConfig>& vinsTable() {
  static const OptionTable<VinsConfig> table = makeVinsTable();
  return table;
}

void readCamera(const YamlFile& yaml, int index, const VinsConfigOptions& options, VinsConfig& out) {
  const std::string calib_key = fmt::format("cam{}_calib", index);
  const std::string extrinsics_key = fmt::format("body_T_cam{}", index);
  const std::optional<CameraCalibration>& from_dataset = index == 0 ? options.dataset.cam0 : options.dataset.cam1;
  CameraCalibration camera;
  if (yaml.has(calib_key)) {
    const std::filesystem::path file = resolveConfigPath(yaml, yaml.getString(calib_key));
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
    camera.T_B_S = readRigidTransform(yaml, extrinsics_key);
    out.key_sources[extrinsics_key] = "file";
    out.provenance.push_back(fmt::format("cam{} extrinsics: {} {}", index, yaml.path(), extrinsics_key));
  } else if (from_dataset) {
    // The estimator's body is the IMU; EuRoC's T_BS is relative to the rig's body frame, which
    // the IMU's own T_BS relates to (identity on EuRoC).
    const Eigen::Isometry3d T_body_imu =
        options.dataset.imu ? options.dataset.imu->T_B_S : Eigen::Isometry3d::Identity();
    camera.T_B_S = T_body_imu.inverse() * from_dataset->T_B_S;
    out.key_sources[extrinsics_key] = fmt::format("{} cam{}/sensor.yaml T_BS", options.dataset.source, index);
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
    for (const char* key : keys) out.key_sources[key] = options.dataset.source + " imu0/sensor.yaml";
    return;
  }
  // Either all four from the file or none: a half-specified noise model is a mistake.
  // The values themselves are the table's rows (estimatorOptionTable).
  for (const char* key : keys)
    if (!yaml.has(key)) yaml.fail(key, "missing");
  out.provenance.push_back(fmt::format("IMU noise: {} acc_n gyr_n acc_w gyr_w", yaml.path()));
}

}  // namespace

VinsTopics readVinsTopics(const YamlFile& yaml) {
  VinsTopics topics;
  topicsTable().read(yaml, topics);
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
  frontendOptionTable().read(yaml, f);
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
  out.key_sources["imu"] = "file";
  e.num_cameras = yaml.getInt("num_of_cam");
  if (e.num_cameras != 1 && e.num_cameras != 2)
    yaml.fail("num_of_cam", fmt::format("must be 1 or 2, found {}", e.num_cameras));
  out.key_sources["num_of_cam"] = "file";
  if (options.num_cameras && *options.num_cameras != e.num_cameras) {
    e.num_cameras = *options.num_cameras;
    out.key_sources["num_of_cam"] = e.num_cameras == 1 ? "--mono" : "--stereo";
  }
  for (int i = 0; i < e.num_cameras; ++i) readCamera(yaml, i, options, out);

  if (e.use_imu) {
    readImuNoise(yaml, options, out);
    if (!yaml.has("g_norm")) yaml.fail("g_norm", "missing");
  }
  // A mask radius beyond the image's longer side keeps one feature per image (and a huge one
  // costs seconds a frame): a typing error, or a value meant for another camera. Checked before
  // the table's own bound (the largest image there is), which would name the looser bound.
  if (yaml.has("min_dist")) {
    const double min_dist = yaml.getDouble("min_dist");
    for (const CameraCalibration& camera : out.cameras) {
      const int side = std::max(camera.width, camera.height);
      if (!(min_dist <= side))
        yaml.fail("min_dist", fmt::format("must be at most the image's longer side, {} px, found {}", side, min_dist));
    }
  }
  // Every other key: the tables (estimator, front end, learned tracker, the rows above).
  for (const auto& [key, source] : vinsTable().read(yaml, out)) out.key_sources[key] = source;
  // One virtual focal length for the front end's thresholds and the estimator's pixel units.
  f.virtual_focal_px = e.focal_length;
  if (out.topics.imu.empty()) yaml.fail("imu_topic", "must not be empty");
  if (out.topics.image0.empty()) yaml.fail("image0_topic", "must not be empty");
  if (out.topics.image1.empty()) yaml.fail("image1_topic", "must not be empty");

  const std::vector<std::string> known = knownVinsKeys();
  for (const auto& entry : yaml.root()) {
    const std::string key = entry.first.as<std::string>();
    if (const auto ignored = ignoredWithWarning().find(key); ignored != ignoredWithWarning().end()) {
      out.warnings.push_back(fmt::format("{}: '{}' is accepted and ignored: {}", yaml.path(), key, ignored->second));
      continue;
    }
    if (std::find(known.begin(), known.end(), key) != known.end()) continue;
    out.unknown_keys.push_back(key);
    const std::string closest = closestKey(key, known);
    out.warnings.push_back(closest.empty()
                               ? fmt::format("{}: key '{}' is not used (a typo?)", yaml.path(), key)
                               : fmt::format("{}: key '{}' is not used; did you mean '{}'?", yaml.path(), key, closest));
  }

  f.validate(yaml.path());
  e.validate(yaml.path());
  return out;
}

std::vector<std::string> knownVinsKeys() {
  std::vector<std::string> keys = calibrationKeys();
  for (const std::string& key : vinsTable().keys()) keys.push_back(key);
  for (const std::string& key : ignoredVinsKeys()) keys.push_back(key);
  return keys;
}

std::vector<OptionValue> effectiveVinsOptions(const VinsConfig& config) {
  const EstimatorConfig& e = config.estimator;
  const auto source = [&config](const std::string& key) {
    const auto it = config.key_sources.find(key);
    return it == config.key_sources.end() ? std::string("default") : it->second;
  };
  std::vector<OptionValue> out;
  out.push_back({"imu", e.use_imu ? "1" : "0", source("imu"), "", "0|1", "fuse the IMU"});
  out.push_back({"num_of_cam", std::to_string(e.num_cameras), source("num_of_cam"), "", "1|2", "cameras in use"});
  for (std::size_t i = 0; i < config.cameras.size(); ++i) {
    const Eigen::Matrix4d m = e.T_body_cam[i].matrix();
    std::string data;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) data += fmt::format("{}{}", r + c == 0 ? "" : ", ", m(r, c));
    out.push_back({fmt::format("body_T_cam{}", i), "!!opencv-matrix {rows: 4, cols: 4, dt: d, data: [" + data + "]}",
                   source(fmt::format("body_T_cam{}", i)), "", "", "camera-to-IMU extrinsics"});
  }
  for (OptionValue& v : vinsTable().values(config, config.key_sources)) out.push_back(std::move(v));
  return out;
}

}  // namespace supervins
