#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <regex>
#include <string>
#include <vector>

#include "supervins/common/error.h"
#include "supervins/config/vins_config.h"
#include "supervins/estimator/estimator_options.h"
#include "support/test_support.h"

namespace supervins {
namespace {

using test::scratchDir;
using test::writeText;

const char* kCam0 = R"(%YAML:1.0
---
model_type: PINHOLE
camera_name: camera
image_width: 752
image_height: 480
distortion_parameters: {k1: -0.28, k2: 0.07, p1: 0.0002, p2: 0.00002}
projection_parameters: {fx: 458.6, fy: 457.3, cx: 367.2, cy: 248.4}
)";
const char* kCam1 = R"(%YAML:1.0
---
model_type: PINHOLE
camera_name: camera
image_width: 752
image_height: 480
distortion_parameters: {k1: -0.29, k2: 0.08, p1: -0.0001, p2: -0.00004}
projection_parameters: {fx: 457.6, fy: 456.1, cx: 380.0, cy: 255.2}
)";

// A complete VINS-Fusion stereo + IMU config, as VINS-Fusion ships them (ROS topics, output
// path and loop-closure keys included).
const char* kStereoConfig = R"(%YAML:1.0

#common parameters
imu: 1
num_of_cam: 2

imu_topic: "/imu0"
image0_topic: "/cam0/image_raw"
image1_topic: "/cam1/image_raw"
output_path: "/home/tony-ws1/output/"

cam0_calib: "cam0_pinhole.yaml"
cam1_calib: "cam1_pinhole.yaml"
image_width: 752
image_height: 480

estimate_extrinsic: 1

body_T_cam0: !!opencv-matrix
   rows: 4
   cols: 4
   dt: d
   data: [0.0148655429818, -0.999880929698, 0.00414029679422, -0.0216401454975,
           0.999557249008, 0.0149672133247, 0.025715529948, -0.064676986768,
           -0.0257744366974, 0.00375618835797, 0.999660727178, 0.00981073058949,
           0, 0, 0, 1]

body_T_cam1: !!opencv-matrix
   rows: 4
   cols: 4
   dt: d
   data: [0.0125552670891, -0.999755099723, 0.0182237714554, -0.0198435579556,
           0.999598781151, 0.0130119051815, 0.0251588363115, 0.0453689425024,
          -0.0253898008918, 0.0179005838253, 0.999517347078, 0.00786212447038,
          0, 0, 0, 1]

multiple_thread: 1

max_cnt: 150
min_dist: 30
freq: 10
F_threshold: 1.0
show_track: 1
flow_back: 1

max_solver_time: 0.04
max_num_iterations: 8
keyframe_parallax: 10.0

acc_n: 0.1
gyr_n: 0.01
acc_w: 0.001
gyr_w: 0.0001
g_norm: 9.81007

estimate_td: 0
td: 0.0

load_previous_pose_graph: 0
pose_graph_save_path: "/home/tony-ws1/output/pose_graph/"
save_image: 1
)";

// The config with one top-level key removed (its line and any indented continuation lines).
std::string without(const std::string& text, const std::string& key) {
  const std::regex line("(^|\\n)" + key + ":[^\\n]*(\\n[ \\t]+[^\\n]*)*");
  std::string out = std::regex_replace(text, line, "");
  EXPECT_NE(out, text) << "key " << key << " not in the config";
  return out;
}

// The config with one scalar key's value replaced.
std::string with(const std::string& text, const std::string& key, const std::string& value) {
  const std::regex line("(^|\\n)" + key + ":[^\\n]*");
  std::string out = std::regex_replace(text, line, "$1" + key + ": " + value);
  if (out == text) out = text + "\n" + key + ": " + value + "\n";
  return out;
}

std::filesystem::path writeConfig(const std::string& name, const std::string& text) {
  const auto dir = scratchDir(name);
  writeText(dir / "cam0_pinhole.yaml", kCam0);
  writeText(dir / "cam1_pinhole.yaml", kCam1);
  writeText(dir / "config.yaml", text);
  return dir / "config.yaml";
}

template <typename F>
std::string configErrorMessage(F&& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected a ConfigError";
  return {};
}

/// Reading `text` (written as `name`) throws a ConfigError whose message names `key` and the file.
::testing::AssertionResult errorNames(const std::string& text, const std::string& key, const std::string& name) {
  const auto path = writeConfig(name, text);
  try {
    readVinsConfig(path);
  } catch (const ConfigError& e) {
    const std::string message = e.what();
    if (message.find("'" + key + "'") == std::string::npos)
      return ::testing::AssertionFailure() << "the message does not name '" << key << "': " << message;
    if (message.find(path.string()) == std::string::npos)
      return ::testing::AssertionFailure() << "the message does not name " << path << ": " << message;
    return ::testing::AssertionSuccess();
  }
  return ::testing::AssertionFailure() << "expected a ConfigError naming '" << key << "'";
}

TEST(VinsConfig, ReadsAVinsFusionStereoConfigAsItIs) {
  const auto path = writeConfig("vins_stereo", kStereoConfig);
  const VinsConfig c = readVinsConfig(path);
  EXPECT_TRUE(c.estimator.use_imu);
  EXPECT_EQ(c.estimator.num_cameras, 2);
  ASSERT_EQ(c.cameras.size(), 2U);
  EXPECT_EQ(c.cameras[0].intrinsics, Eigen::Vector4d(458.6, 457.3, 367.2, 248.4));
  EXPECT_EQ(c.cameras[1].distortion, (std::vector<double>{-0.29, 0.08, -0.0001, -0.00004}));
  // body_T_cam0 row 1 and translation, as written (the rotation is re-orthonormalised, which
  // moves entries printed with 12 digits by < 1e-9).
  EXPECT_NEAR(c.estimator.T_body_cam[0].linear()(1, 0), 0.999557249008, 1e-9);
  EXPECT_EQ(c.estimator.T_body_cam[0].translation(),
            Eigen::Vector3d(-0.0216401454975, -0.064676986768, 0.00981073058949));
  EXPECT_EQ(c.estimator.T_body_cam[1].translation(),
            Eigen::Vector3d(-0.0198435579556, 0.0453689425024, 0.00786212447038));
  EXPECT_TRUE(c.cameras[1].T_B_S.isApprox(c.estimator.T_body_cam[1]));
  EXPECT_EQ(c.estimator.imu_noise.acc_n, 0.1);
  EXPECT_EQ(c.estimator.imu_noise.gyr_n, 0.01);
  EXPECT_EQ(c.estimator.imu_noise.acc_w, 0.001);
  EXPECT_EQ(c.estimator.imu_noise.gyr_w, 0.0001);
  EXPECT_EQ(c.estimator.g_norm, 9.81007);
  EXPECT_EQ(c.estimator.estimate_extrinsic, ExtrinsicMode::kRefine);
  EXPECT_FALSE(c.estimator.estimate_td);
  EXPECT_EQ(c.estimator.td, 0.0);
  EXPECT_EQ(c.estimator.keyframe_parallax, 10.0);
  EXPECT_EQ(c.estimator.max_solver_time, 0.04);
  EXPECT_EQ(c.estimator.max_num_iterations, 8);
  EXPECT_EQ(c.frontend.max_cnt, 150);
  EXPECT_EQ(c.frontend.min_dist, 30.0);
  EXPECT_EQ(c.frontend.f_threshold, 1.0);
  EXPECT_TRUE(c.frontend.flow_back);
  EXPECT_EQ(c.freq, 10.0);
  EXPECT_TRUE(c.show_track);
  // ROS topics, output and loop-closure keys are known and ignored, not reported.
  EXPECT_TRUE(c.unknown_keys.empty());
}

TEST(VinsConfig, RosTopicsAreReadWithEurocsNamesAsDefaults) {
  // The stereo config names EuRoC's topics; other names are read as written.
  std::string text = with(kStereoConfig, "imu_topic", "\"/mavros/imu/data_raw\"");
  text = with(text, "image0_topic", "\"/camera/infra1/image_rect_raw\"");
  const auto path = writeConfig("topics", text);
  const VinsConfig c = readVinsConfig(path);
  EXPECT_EQ(c.topics.imu, "/mavros/imu/data_raw");
  EXPECT_EQ(c.topics.image0, "/camera/infra1/image_rect_raw");
  EXPECT_EQ(c.topics.image1, "/cam1/image_raw");
  const VinsTopics alone = readVinsTopics(path);  // without the rest of the config
  EXPECT_EQ(alone.imu, c.topics.imu);
  EXPECT_EQ(alone.image0, c.topics.image0);
  // Left out: EuRoC's names (the EuRoC bags', and what `supervins convert` writes).
  const std::regex topic_lines("\\n(imu|image0|image1)_topic:[^\\n]*");
  const auto bare = writeConfig("no_topics", std::regex_replace(kStereoConfig, topic_lines, ""));
  const VinsConfig d = readVinsConfig(bare);
  EXPECT_EQ(d.topics.imu, "/imu0");
  EXPECT_EQ(d.topics.image0, "/cam0/image_raw");
  EXPECT_EQ(d.topics.image1, "/cam1/image_raw");
  EXPECT_TRUE(errorNames(with(kStereoConfig, "image1_topic", "\"\""), "image1_topic", "empty_topic"));
}

TEST(VinsConfig, SuperVinsKeysAndOurOwnAreKept) {
  std::string text = kStereoConfig;
  text = with(text, "matche_score_threshold", "0.55");
  text = with(text, "ransacReprojThreshold", "0.8");
  text = with(text, "extractor_weight_path", "\"weights/superpoint.onnx\"");
  text = with(text, "matcher_weight_path", "\"/abs/lightglue.onnx\"");
  text = with(text, "klt_window", "15");
  text = with(text, "stereo_epipolar_threshold", "0");
  text = with(text, "window_size", "8");
  text = with(text, "typo_max_cnt", "3");
  const auto path = writeConfig("supervins_keys", text);
  const VinsConfig c = readVinsConfig(path);
  EXPECT_EQ(c.frontend.match_score_threshold, 0.55);
  EXPECT_EQ(c.frontend.ransac_reproj_threshold, 0.8);
  EXPECT_EQ(c.frontend.extractor_weight_path, (path.parent_path() / "weights/superpoint.onnx").string());
  EXPECT_EQ(c.frontend.matcher_weight_path, "/abs/lightglue.onnx");
  EXPECT_EQ(c.frontend.klt_window, 15);
  EXPECT_EQ(c.frontend.stereo_epipolar_threshold_px, 0.0);
  EXPECT_EQ(c.estimator.window_size, 8);
  EXPECT_EQ(c.unknown_keys, std::vector<std::string>{"typo_max_cnt"});
}

TEST(VinsConfig, MissingRequiredKeysAreNamed) {
  for (const std::string key :
       {"imu", "num_of_cam", "max_cnt", "min_dist", "F_threshold", "flow_back", "keyframe_parallax", "max_solver_time",
        "max_num_iterations", "estimate_extrinsic", "estimate_td", "td", "g_norm", "acc_n", "gyr_w", "cam0_calib",
        "cam1_calib", "body_T_cam0", "body_T_cam1"}) {
    SCOPED_TRACE(key);
    EXPECT_TRUE(errorNames(without(kStereoConfig, key), key, "missing_" + key));
  }
}

TEST(VinsConfig, WrongMatrixSizeIsNamed) {
  const std::string text =
      std::regex_replace(std::string(kStereoConfig), std::regex("body_T_cam1: !!opencv-matrix\\n   rows: 4"),
                         "body_T_cam1: !!opencv-matrix\n   rows: 3");
  const auto path = writeConfig("matrix_size", text);
  const std::string message = configErrorMessage([&] { readVinsConfig(path); });
  EXPECT_NE(message.find("'body_T_cam1'"), std::string::npos) << message;
  EXPECT_NE(message.find("4x4"), std::string::npos) << message;
}

TEST(VinsConfig, BadValuesAreNamed) {
  // key, bad value, scratch file name
  const std::vector<std::array<std::string, 3>> bad_values = {
      {"num_of_cam", "3", "bad_num_of_cam"},
      {"imu", "2", "bad_imu"},
      {"flow_back", "yes", "bad_flow_back"},
      {"max_cnt", "0", "bad_max_cnt"},
      {"min_dist", "-3", "bad_min_dist"},
      {"F_threshold", "abc", "bad_f"},
      {"estimate_extrinsic", "3", "bad_extrinsic"},
      {"acc_n", "-0.1", "bad_acc_n"},
      {"max_num_iterations", "0", "bad_iterations"},
      {"image_width", "640", "bad_width"},
      {"freq", "-1", "bad_freq"},
      {"cam1_calib", "\"absent.yaml\"", "bad_calib_path"},
  };
  for (const auto& [key, value, name] : bad_values)
    EXPECT_TRUE(errorNames(with(kStereoConfig, key, value), key, name)) << key << ": " << value;
  // A rotation block that is not a rotation.
  const std::string scaled = std::regex_replace(
      std::string(kStereoConfig), std::regex("0.999557249008, 0.0149672133247"), "1.999557249008, 0.0149672133247");
  EXPECT_TRUE(errorNames(scaled, "body_T_cam0", "bad_rotation"));
}

/// Reading `text` throws a ConfigError naming `key` and containing `bound` (the range it broke).
::testing::AssertionResult errorNamesBound(const std::string& text, const std::string& key, const std::string& bound,
                                           const std::string& name) {
  const auto path = writeConfig(name, text);
  try {
    readVinsConfig(path);
  } catch (const ConfigError& e) {
    const std::string message = e.what();
    if (message.find("'" + key + "'") == std::string::npos || message.find(bound) == std::string::npos)
      return ::testing::AssertionFailure()
             << "the message does not name '" << key << "' and " << bound << ": " << message;
    return ::testing::AssertionSuccess();
  }
  return ::testing::AssertionFailure() << "expected a ConfigError naming '" << key << "'";
}

TEST(VinsConfig, ImplausibleValuesNameTheKeyAndTheBound) {
  // key, value, the bound the message must give. Each was accepted before: g_norm 98.1 gave an
  // 868 m trajectory, 1e300 infinite positions; min_dist 1e9 ~10 s a frame.
  const std::vector<std::array<std::string, 3>> cases = {
      {"g_norm", "98.1", "[9, 10.5]"},
      {"g_norm", "1e300", "[9, 10.5]"},
      {"g_norm", ".nan", "not finite"},
      {"g_norm", "-.inf", "not finite"},
      {"min_dist", "1e9", "752 px"},
      {"min_dist", "800", "752 px"},  // beyond the cameras' longer side
      {"max_cnt", "100000", "[1, 10000]"},
      {"F_threshold", "1e6", "[0, 100]"},
      {"freq", "1e6", "[1, 1000] Hz"},
      {"freq", "0.5", "[1, 1000] Hz"},
      {"acc_n", "1e3", "(0, 10]"},
      {"gyr_n", "0", "(0, 1]"},
      {"acc_w", "1e3", "(0, 1]"},
      {"gyr_w", "5", "(0, 0.1]"},
      {"max_num_iterations", "1000000", "[1, 1000]"},
      {"max_solver_time", "1e9", "(0, 1000]"},
      {"keyframe_parallax", "1e9", "[0, 1000]"},
      {"solver_threads", "100000", "[1, 256]"},
      {"window_size", "1000", "[4, 100]"},
      {"klt_window", "1001", "[3, 101]"},
      {"flow_back_max_error", "1e9", "(0, 100]"},
      {"stereo_epipolar_threshold", "1e9", "[0, 100]"},
      {"ransacReprojThreshold", "1e9", "(0, 100]"},
      {"learned_max_keypoints", "1000000", "[8, 20000]"},
      {"learned_long_side", "100000", "[64, 16384]"},
      {"learned_klt_max_px", "1e9", "(0, 100]"},
      {"td", "1e9", "[-1, 1]"},
      {"estimator.init.min_accel_std_stereo", "5", "[0, 2]"},
      {"estimator.first_estimate_jacobians", "2", "0 or 1"},
  };
  for (const auto& [key, value, bound] : cases)
    EXPECT_TRUE(errorNamesBound(with(kStereoConfig, key, value), key, bound, "bound_" + key)) << key << ": " << value;
  // Without a camera (the features tool, a sweep's override) min_dist is bounded by the
  // largest image there is.
  FrontendConfig frontend;
  frontend.min_dist = 1e9;
  const std::string message = configErrorMessage([&] { frontend.validate("sweep"); });
  EXPECT_NE(message.find("'min_dist': must be within [0, 16384] px"), std::string::npos) << message;
}

TEST(VinsConfig, ImplausibleCalibrationFilesNameTheKey) {
  // cam0's calibration file broken in one value; the message names the file's key.
  const std::vector<std::array<std::string, 3>> cases = {
      {"image_width: 752", "image_width: 100000", "image_width"},
      {"fx: 458.6", "fx: 1e9", "projection_parameters.fx"},
      {"cx: 367.2", "cx: -5", "projection_parameters.cx"},
      {"k1: -0.28", "k1: 1e6", "distortion_parameters.k1"},
      {"p2: 0.00002", "p2: 0.5", "distortion_parameters.p2"},
      // r (1 - 0.9 r^2) stops growing at distorted radius 0.41, before EuRoC's corners (0.98).
      {"k1: -0.28, k2: 0.07", "k1: -0.9, k2: 0.0", "distortion_parameters"},
  };
  for (const auto& [from, to, key] : cases) {
    SCOPED_TRACE(to);
    const auto path = writeConfig("calib_" + key, kStereoConfig);
    const std::string broken = std::regex_replace(std::string(kCam0), std::regex(from), to);
    ASSERT_NE(broken, std::string(kCam0));
    writeText(path.parent_path() / "cam0_pinhole.yaml", broken);
    const std::string message = configErrorMessage([&] { readVinsConfig(path); });
    EXPECT_NE(message.find("cam0_pinhole.yaml: key '" + key + "'"), std::string::npos) << message;
  }
}

TEST(VinsConfig, UnknownCameraModelInTheCalibrationFileIsNamed) {
  const auto path = writeConfig("mei", kStereoConfig);
  writeText(path.parent_path() / "cam0_pinhole.yaml",
            "%YAML:1.0\nmodel_type: MEI\nimage_width: 752\nimage_height: 480\nmirror_parameters: {xi: 1.2}\n");
  const std::string message = configErrorMessage([&] { readVinsConfig(path); });
  EXPECT_NE(message.find("'model_type'"), std::string::npos) << message;
  EXPECT_NE(message.find("MEI"), std::string::npos) << message;
}

// The dataset's calibration, with an IMU whose T_BS is not the identity, so that the
// camera-to-IMU composition is exercised.
DatasetCalibration syntheticDataset() {
  DatasetCalibration d;
  d.source = "dataset";
  CameraCalibration cam0;
  cam0.width = 752;
  cam0.height = 480;
  cam0.rate_hz = 20.0;
  cam0.intrinsics = Eigen::Vector4d(450.0, 451.0, 370.0, 240.0);
  cam0.distortion = {0.0, 0.0, 0.0, 0.0};
  cam0.T_B_S.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  cam0.T_B_S.translation() = Eigen::Vector3d(0.1, 0.2, 0.3);
  CameraCalibration cam1 = cam0;
  cam1.T_B_S.translation() = Eigen::Vector3d(0.2, 0.2, 0.3);
  ImuCalibration imu;
  imu.rate_hz = 200.0;
  imu.T_B_S.translation() = Eigen::Vector3d(0.0, 0.0, 0.05);
  imu.accelerometer_noise_density = 2.0e-3;
  imu.gyroscope_noise_density = 1.6968e-04;
  imu.accelerometer_random_walk = 3.0e-3;
  imu.gyroscope_random_walk = 1.9393e-05;
  d.cam0 = cam0;
  d.cam1 = cam1;
  d.imu = imu;
  return d;
}

TEST(VinsConfig, CalibrationTheConfigLeavesOutComesFromTheDataset) {
  std::string text = kStereoConfig;
  for (const char* key : {"cam0_calib", "cam1_calib", "body_T_cam0", "body_T_cam1", "acc_n", "gyr_n", "acc_w", "gyr_w"})
    text = without(text, key);
  const auto path = writeConfig("from_dataset", text);
  VinsConfigOptions options;
  options.dataset = syntheticDataset();
  const VinsConfig c = readVinsConfig(path, options);
  ASSERT_EQ(c.cameras.size(), 2U);
  EXPECT_EQ(c.cameras[0].intrinsics, options.dataset.cam0->intrinsics);
  EXPECT_EQ(c.cameras[0].rate_hz, 20.0);
  // T_imu_cam = T_B_imu^-1 * T_B_cam: the IMU sits 5 cm above the body origin.
  const Eigen::Vector3d expected_t0(0.1, 0.2, 0.25);
  EXPECT_TRUE(c.estimator.T_body_cam[0].translation().isApprox(expected_t0, 1e-12));
  EXPECT_TRUE(c.estimator.T_body_cam[0].linear().isApprox(options.dataset.cam0->T_B_S.linear(), 1e-12));
  EXPECT_TRUE(c.estimator.T_body_cam[1].translation().isApprox(Eigen::Vector3d(0.2, 0.2, 0.25), 1e-12));
  // Continuous densities at 200 Hz become per-sample standard deviations: sigma * sqrt(200).
  EXPECT_NEAR(c.estimator.imu_noise.acc_n, 2.0e-3 * std::sqrt(200.0), 1e-15);
  EXPECT_NEAR(c.estimator.imu_noise.gyr_n, 1.6968e-04 * std::sqrt(200.0), 1e-15);
  EXPECT_NEAR(c.estimator.imu_noise.acc_w, 3.0e-3 * std::sqrt(200.0), 1e-15);
  EXPECT_NEAR(c.estimator.imu_noise.gyr_w, 1.9393e-05 * std::sqrt(200.0), 1e-15);
  EXPECT_FALSE(c.provenance.empty());

  // What the config does give wins over the dataset.
  const VinsConfig own = readVinsConfig(writeConfig("config_wins", kStereoConfig), options);
  EXPECT_EQ(own.cameras[0].intrinsics, Eigen::Vector4d(458.6, 457.3, 367.2, 248.4));
  EXPECT_EQ(own.estimator.imu_noise.acc_n, 0.1);
  EXPECT_EQ(own.cameras[0].rate_hz, 20.0);  // the rate only the dataset knows
}

TEST(VinsConfig, HalfSpecifiedImuNoiseIsAnErrorEvenWithADataset) {
  const auto path = writeConfig("half_noise", without(kStereoConfig, "acc_w"));
  VinsConfigOptions options;
  options.dataset = syntheticDataset();
  const std::string message = configErrorMessage([&] { readVinsConfig(path, options); });
  EXPECT_NE(message.find("'acc_w'"), std::string::npos) << message;
}

TEST(VinsConfig, NumberOfCamerasCanBeOverridden) {
  const auto stereo = writeConfig("override_mono", kStereoConfig);
  VinsConfigOptions mono;
  mono.num_cameras = 1;
  const VinsConfig m = readVinsConfig(stereo, mono);
  EXPECT_EQ(m.estimator.num_cameras, 1);
  EXPECT_EQ(m.cameras.size(), 1U);

  // A mono config run as stereo takes cam1 from the dataset when the config has none.
  std::string mono_text = with(kStereoConfig, "num_of_cam", "1");
  mono_text = without(without(mono_text, "cam1_calib"), "body_T_cam1");
  const auto mono_path = writeConfig("override_stereo", mono_text);
  VinsConfigOptions as_stereo;
  as_stereo.num_cameras = 2;
  const std::string message = configErrorMessage([&] { readVinsConfig(mono_path, as_stereo); });
  EXPECT_NE(message.find("'cam1_calib'"), std::string::npos) << message;
  as_stereo.dataset = syntheticDataset();
  const VinsConfig s = readVinsConfig(mono_path, as_stereo);
  EXPECT_EQ(s.cameras.size(), 2U);
  EXPECT_EQ(s.cameras[1].intrinsics, as_stereo.dataset.cam1->intrinsics);
}

TEST(VinsConfig, EveryShippedConfigPassesTheBounds) {
  // Every VINS config in config/ (models.yaml is the weights' list, the *_pinhole.yaml files
  // are calibrations the configs name). The sim_* configs take their calibration from the
  // sequence, here a synthetic one.
  VinsConfigOptions options;
  options.dataset = syntheticDataset();
  std::size_t read = 0;
  for (const auto& entry : std::filesystem::directory_iterator(test::sourceDir() / "config")) {
    const std::string name = entry.path().filename().string();
    if (entry.path().extension() != ".yaml" || name == "models.yaml" || name.find("_pinhole") != std::string::npos)
      continue;
    SCOPED_TRACE(name);
    EXPECT_NO_THROW(readVinsConfig(entry.path(), options));
    ++read;
  }
  EXPECT_GE(read, 12u);
}

TEST(VinsConfig, TheShippedConfigsParse) {
  const auto dir = test::sourceDir() / "config";
  for (const char* name : {"euroc_mono_imu.yaml", "euroc_stereo_imu.yaml"}) {
    SCOPED_TRACE(name);
    const VinsConfig c = readVinsConfig(dir / name);
    EXPECT_TRUE(c.estimator.use_imu);
    EXPECT_TRUE(c.unknown_keys.empty());
    ASSERT_GE(c.cameras.size(), 1U);
    // EuRoC cam0 as in mav0/cam0/sensor.yaml.
    EXPECT_EQ(c.cameras[0].intrinsics, Eigen::Vector4d(458.654, 457.296, 367.215, 248.375));
    EXPECT_EQ(c.cameras[0].distortion, (std::vector<double>{-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05}));
  }
  EXPECT_EQ(readVinsConfig(dir / "euroc_mono_imu.yaml").cameras.size(), 1U);
  const VinsConfig stereo = readVinsConfig(dir / "euroc_stereo_imu.yaml");
  ASSERT_EQ(stereo.cameras.size(), 2U);
  EXPECT_EQ(stereo.cameras[1].intrinsics, Eigen::Vector4d(457.587, 456.134, 379.999, 255.238));
}

TEST(VinsConfig, TheShippedExtrinsicsMatchTheEurocSensorFiles) {
  SUPERVINS_REQUIRE_SHARED(euroc, "data/real/kimera_micro_euroc_V1_01/mav0");
  const VinsConfig c = readVinsConfig(test::sourceDir() / "config/euroc_stereo_imu.yaml");
  for (int i = 0; i < 2; ++i) {
    const CameraCalibration sensor = readCameraSensorYaml(euroc / ("cam" + std::to_string(i)) / "sensor.yaml");
    EXPECT_TRUE(c.estimator.T_body_cam[static_cast<std::size_t>(i)].matrix().isApprox(sensor.T_B_S.matrix(), 1e-9));
    EXPECT_EQ(c.cameras[static_cast<std::size_t>(i)].intrinsics, sensor.intrinsics);
    EXPECT_EQ(c.cameras[static_cast<std::size_t>(i)].distortion, sensor.distortion);
  }
}

TEST(VinsConfig, EstimatorTunablesAreReachableUnderTheirNamespace) {
  std::string text = kStereoConfig;
  text = with(text, "estimator.init.min_parallax_px", "25");
  text = with(text, "estimator.init.sfm_ba_seconds", "0.5");
  text = with(text, "estimator.failure.max_seconds_without_tracks", "0.5");
  text = with(text, "estimator.failure.max_dead_reckoning_s", "2");
  text = with(text, "estimator.huber_scale", "2");
  text = with(text, "estimator.feature_sigma_px", "1");
  text = with(text, "estimator.focal_length", "500");
  const VinsConfig c = readVinsConfig(writeConfig("estimator_keys", text));
  EXPECT_EQ(c.estimator.init.min_parallax_px, 25.0);
  EXPECT_EQ(c.estimator.init.sfm_ba_seconds, 0.5);
  EXPECT_EQ(c.estimator.failure.max_seconds_without_tracks, 0.5);
  EXPECT_EQ(c.estimator.failure.max_dead_reckoning_s, 2.0);
  EXPECT_EQ(c.estimator.huber_scale, 2.0);
  EXPECT_EQ(c.estimator.feature_sigma_px, 1.0);
  EXPECT_EQ(c.estimator.focal_length, 500.0);
  EXPECT_EQ(c.frontend.virtual_focal_px, 500.0);  // one virtual camera for both
  EXPECT_TRUE(c.unknown_keys.empty());
  // --deterministic still lifts the budgets the file set.
  EXPECT_GE(c.estimator.withoutTimeBudgets().init.sfm_ba_seconds, 100.0);
}

// A value for `v` (a row's default as printed) that its bounds admit and that differs from it.
std::string anotherValue(const OptionValue& v, const std::string& type, const Bounds& bounds) {
  if (type == "flag") return v.value == "1" ? "0" : "1";
  if (type.find('|') != std::string::npos) {
    std::string rest = type + "|";
    for (std::size_t at = rest.find('|'); at != std::string::npos; rest = rest.substr(at + 1), at = rest.find('|'))
      if (rest.substr(0, at) != v.value && rest.substr(0, at) != "2") return rest.substr(0, at);  // 2: refused mode
    return {};
  }
  if (type != "int" && type != "double") return {};
  const double d = std::stod(v.value);
  for (const double candidate : {d * 1.5, d * 0.5, d + 1.0, d - 1.0, d + 0.1, d - 0.1}) {
    const double x = type == "int" ? std::round(candidate) : candidate;
    if (x != d && bounds.contains(x)) return formatOptionNumber(x);
  }
  return {};
}

TEST(VinsConfig, EveryKeyOfTheTablesIsReadFromTheFile) {
  // Each row of the estimator's, the front end's and the learned tracker's tables, set in the
  // file to another admissible value: the effective configuration shows that value, from `file`.
  struct Row {
    std::string key, type;
    Bounds bounds;
  };
  std::vector<Row> rows;
  for (const auto& r : estimatorOptionTable().rows()) rows.push_back({r.key, r.type, r.bounds});
  for (const auto& r : frontendOptionTable().rows()) rows.push_back({r.key, r.type, r.bounds});
  const std::vector<OptionValue> defaults = effectiveVinsOptions(readVinsConfig(writeConfig("rows", kStereoConfig)));
  const auto find = [](const std::vector<OptionValue>& values, const std::string& key) {
    return std::find_if(values.begin(), values.end(), [&](const OptionValue& v) { return v.key == key; });
  };
  std::size_t tried = 0;
  for (const Row& row : rows) {
    SCOPED_TRACE(row.key);
    const auto current = find(defaults, row.key);
    ASSERT_NE(current, defaults.end()) << "not in the effective configuration";
    const std::string value = anotherValue(*current, row.type, row.bounds);
    if (value.empty()) continue;  // strings and paths
    const VinsConfig c = readVinsConfig(writeConfig("rows", with(kStereoConfig, row.key, value)));
    const std::vector<OptionValue> values = effectiveVinsOptions(c);
    const auto set = find(values, row.key);
    ASSERT_NE(set, values.end());
    EXPECT_EQ(set->value, value);
    EXPECT_EQ(set->source, "file");
    ++tried;
  }
  EXPECT_GE(tried, 70u);
}

TEST(VinsConfig, AnUnknownKeyIsReportedWithTheClosestKnownKey) {
  std::string text = kStereoConfig;
  text = with(text, "max_cnnt", "100");
  text = with(text, "estimator.init.min_paralax_px", "25");
  text = with(text, "something_else_entirely", "1");
  const VinsConfig c = readVinsConfig(writeConfig("unknown_keys", text));
  EXPECT_EQ(c.unknown_keys,
            (std::vector<std::string>{"max_cnnt", "estimator.init.min_paralax_px", "something_else_entirely"}));
  const auto warned = [&c](const std::string& what) {
    return std::any_of(c.warnings.begin(), c.warnings.end(),
                       [&](const std::string& w) { return w.find(what) != std::string::npos; });
  };
  EXPECT_TRUE(warned("key 'max_cnnt' is not used; did you mean 'max_cnt'?"));
  EXPECT_TRUE(warned("did you mean 'estimator.init.min_parallax_px'?"));
  EXPECT_TRUE(warned("key 'something_else_entirely' is not used (a typo?)"));
  // The VINS-Fusion switches that mean nothing here say so.
  EXPECT_TRUE(warned("'show_track' is accepted and ignored"));
  EXPECT_TRUE(warned("'multiple_thread' is accepted and ignored"));
}

TEST(VinsConfig, ABadEstimatorValueNamesTheKeyAndTheBound) {
  const std::vector<std::array<std::string, 3>> cases = {
      {"estimator.failure.max_speed", "-1", "must be positive"},
      {"estimator.init.min_correspondences", "3", "at least 8"},
      {"estimator.min_track_length", "1", "at least 2"},
      {"estimator.init.max_ba_seconds", ".inf", "not finite"},
      {"estimator.keyframe_max_new_ratio", "-0.5", "at least 0"},
  };
  for (const auto& [key, value, bound] : cases)
    EXPECT_TRUE(errorNamesBound(with(kStereoConfig, key, value), key, bound, "bad_estimator")) << key;
  // Two keys together: min_depth must stay below max_depth.
  EXPECT_TRUE(errorNames(with(with(kStereoConfig, "estimator.min_depth", "20"), "estimator.max_depth", "10"),
                         "estimator.max_depth", "depth_order"));
}

}  // namespace
}  // namespace supervins
