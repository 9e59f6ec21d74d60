#pragma once
// A simulated sequence end to end: resolve the motion source, fit the splines, load textures,
// build the scene around the whole flight, check that the flight stays in free space, then
// write an EuRoC/ASL folder (mav0/cam0, cam1, imu0, state_groundtruth_estimate0 and every
// sensor.yaml) that the EuRoC source reads like real data.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>

#include "supervins/common/pose.h"
#include "supervins/sim/body_motion.h"
#include "supervins/sim/lightmap.h"
#include "supervins/sim/scene.h"
#include "supervins/sim/sim_config.h"
#include "supervins/sim/texture_library.h"

namespace supervins::sim {

/// The trajectory a sequence is driven by, as read (or generated).
struct MotionSource {
  Trajectory trajectory;
  std::string description;  ///< the file, or "procedural"
};

/// Resolves config.motion.trajectory (see MotionConfig). `source` names the config for errors.
MotionSource resolveMotionSource(const SimConfig& config, const std::string& source);

/// Everything but the images: motion, textures, scene.
struct SimWorld {
  MotionSource source;
  std::unique_ptr<BodyMotion> motion;
  TextureLibrary textures;
  Scene scene;
  /// Lamp light on the scene's surfaces (empty without lamps).
  SceneLightmaps lightmaps;
  SceneKind kind = SceneKind::kViconRoom;
  TimestampNs start_stamp = 0;  ///< stamp of simulation time 0
  /// Smallest distance from the body or a camera centre to the scene along the sequence.
  double min_clearance_m = 0.0;
};

/// Throws ConfigError / InputError for bad configurations or inputs, std::runtime_error when
/// the flight would pass through the scene.
SimWorld buildWorld(const SimConfig& config, const std::string& source);

struct SimProgress {
  std::size_t frames_done = 0;
  std::size_t frames_total = 0;
  double elapsed_s = 0.0;
  double mean_subframes = 0.0;
};

struct SimSummary {
  std::size_t frames = 0;
  std::size_t imu_samples = 0;
  double elapsed_s = 0.0;
  double mean_subframes = 0.0;
  int max_subframes = 0;
  std::string motion;
  SceneKind kind = SceneKind::kViconRoom;
  std::size_t boxes = 0;
  std::size_t textures = 0;
  double min_clearance_m = 0.0;
};

struct SimOutputOptions {
  /// Replace an existing mav0/ in the output folder (otherwise that is an error).
  bool overwrite = false;
  /// PNG zlib level: 1 is fastest; noisy images barely compress at any level.
  int png_compression = 1;
  /// Also write, per camera, camN/depth/data/<timestamp>.png (16-bit depth along the optical
  /// axis in millimetres at each pixel centre, 0 = no surface) and camN/depth/data.csv (the
  /// camera's pose T_world_camera at each image timestamp, where the depth was rendered): the
  /// ground truth for correspondences between frames (docs/simulator.md).
  bool depth = false;
};

/// Writes the sequence into `out` (created if missing). `progress` is called after every
/// frame. `source` names the config for error messages.
SimSummary simulateSequence(const SimConfig& config, const std::string& source, const std::filesystem::path& out,
                            const SimOutputOptions& options = {},
                            const std::function<void(const SimProgress&)>& progress = {});

/// Folder of the EuRoC ground-truth trajectories in ../shared, when present
/// ($SUPERVINS_SHARED/data/real/openvins_euroc_groundtruth, else the checkout's ../shared).
std::optional<std::filesystem::path> eurocGroundTruthFolder();

}  // namespace supervins::sim
