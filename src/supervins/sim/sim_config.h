#pragma once
// Everything a simulated sequence is made from, as typed structs with documented defaults,
// the named presets, and reading/writing the YAML form:
//
//   preset: dark_blur        # start from a preset (default: normal) ...
//   duration_s: 30           # ... and override any key
//   imaging: {exposure_s: 0.03, gain: 6}
//   motion: {trajectory: euroc:V1_02_medium.csv, speed: 1.5}
//
// Unknown keys are errors (a typo must not silently fall back to a default).

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "supervins/io/euroc_sensor_yaml.h"
#include "supervins/sim/image_formation.h"
#include "supervins/sim/imu_synthesizer.h"
#include "supervins/sim/lighting.h"
#include "supervins/sim/scene_builder.h"

namespace supervins::sim {

struct RigConfig {
  /// EuRoC's VI-Sensor cam0 / cam1 (MT9V034, 752x480, pinhole radial-tangential) with their
  /// T_BS, from mav0/cam{0,1}/sensor.yaml of the EuRoC sequences.
  CameraCalibration cam0 = eurocCam0();
  CameraCalibration cam1 = eurocCam1();
  bool stereo = true;
  double imu_rate_hz = 200.0;  ///< must divide into whole nanoseconds and be a multiple of the camera rate

  static CameraCalibration eurocCam0();
  static CameraCalibration eurocCam1();
};

struct MotionConfig {
  /// Where the motion comes from:
  ///  - "euroc:NAME": NAME in the EuRoC ground truth folder of ../shared
  ///    (data/real/openvins_euroc_groundtruth); when that folder is absent, the procedural path;
  ///  - "procedural": the procedural path (procedural_path.h);
  ///  - any other value: a trajectory file (TUM, EuRoC CSV or KITTI), which must exist.
  std::string trajectory = "euroc:V1_01_easy_original.txt";
  double start_offset_s = 0.0;  ///< where in the source trajectory the sequence starts
  double speed = 1.0;           ///< playback speed of the source trajectory
  double knot_spacing_s = 0.1;  ///< spline knot spacing; smaller follows the source more closely
};

struct SimConfig {
  std::string preset = "normal";
  double duration_s = 60.0;
  std::uint64_t seed = 1;  ///< scene layout, texture placement, IMU and image noise
  int threads = 2;
  double gravity = 9.81;  ///< m/s^2, along -z of the world
  RigConfig rig;
  MotionConfig motion;
  SceneConfig scene;
  ImagingConfig imaging;
  LightingConfig lighting;
  ImuNoiseConfig imu;
};

/// The uniform-imaging presets of the first suite: normal, dark, blur, dark_blur, fast.
const std::vector<std::string>& presetNames();
/// The hard suite's presets (lamps, auto-exposure, changing light, materials; docs/simulator.md).
const std::vector<std::string>& hardPresetNames();
/// Both lists.
std::vector<std::string> allPresetNames();
/// Throws ConfigError (key "preset") for an unknown name.
SimConfig presetConfig(const std::string& name);

/// Reads a YAML config: the preset it names (default normal), then every key it sets.
/// Throws ConfigError naming the file and the key for unknown keys and bad values.
SimConfig loadSimConfig(const std::filesystem::path& path);

/// One sequence of a suite (bench/suites/sim.yaml): a folder name and its configuration.
struct SuiteSequence {
  std::string name;
  SimConfig config;
};
/// Reads a suite: `sequences:` is a list of maps, each a config (as in loadSimConfig) plus a
/// `name`. Throws ConfigError naming the file and e.g. "sequences[2].seed".
std::vector<SuiteSequence> loadSimSuite(const std::filesystem::path& path);

/// Checks ranges and consistency. `source` names the file (or "preset NAME") for the error.
void validateSimConfig(const SimConfig& config, const std::string& source);

/// The full effective configuration as YAML, readable by loadSimConfig (reproduces the run).
std::string simConfigToYaml(const SimConfig& config);

}  // namespace supervins::sim
