#include "supervins/sim/simulator.h"

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <stdexcept>

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <opencv2/imgcodecs.hpp>

#include "supervins/common/error.h"
#include "supervins/io/atomic_file.h"
#include "supervins/io/camera_exposure.h"
#include "supervins/io/euroc_sensor_yaml.h"
#include "supervins/io/trajectory_io.h"
#include "supervins/sim/auto_exposure.h"
#include "supervins/sim/frame_renderer.h"
#include "supervins/sim/imu_synthesizer.h"
#include "supervins/sim/lighting.h"
#include "supervins/sim/procedural_path.h"
#include "supervins/sim/scene_builder.h"

#ifndef SUPERVINS_DEFAULT_SHARED_DIR
#define SUPERVINS_DEFAULT_SHARED_DIR ""
#endif

namespace supervins::sim {

namespace fs = std::filesystem;

namespace {

/// Depth [m] as 16-bit millimetres, rounded: 0 where nothing was hit and beyond 65.535 m, so
/// that a reader never sees a clipped depth as a true one.
void encodeDepthMillimetres(const std::vector<float>& depth_m, int width, int height, cv::Mat& out) {
  out.create(height, width, CV_16U);
  for (int v = 0; v < height; ++v) {
    auto* row = out.ptr<std::uint16_t>(v);
    const float* in = depth_m.data() + static_cast<std::size_t>(v) * static_cast<std::size_t>(width);
    for (int u = 0; u < width; ++u) {
      const float mm = std::round(in[u] * 1000.0f);
      row[u] = (mm >= 1.0f && mm <= 65535.0f) ? static_cast<std::uint16_t>(mm) : std::uint16_t{0};
    }
  }
}

constexpr const char* kEurocPrefix = "euroc:";
constexpr const char* kGroundTruthFolder = "data/real/openvins_euroc_groundtruth";
/// Stamp of simulation time 0 for the procedural path (2020-09-13): EuRoC-like magnitudes.
constexpr TimestampNs kProceduralStartStamp = 1'600'000'000'000'000'000;
/// Extra source time generated for the procedural path beyond what the sequence needs.
constexpr double kProceduralMarginS = 2.0;

Eigen::Vector3d cameraCentre(const StampedPose& pose, const CameraCalibration& camera) {
  return pose.p + pose.q * camera.T_B_S.translation();
}

/// Body and camera centres along the whole source flight, thinned to one point per 5 cm of
/// travel: what the scene must keep clear of.
std::vector<Eigen::Vector3d> flightPoints(const Trajectory& trajectory, const SimConfig& config) {
  std::vector<Eigen::Vector3d> points;
  Eigen::Vector3d last = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  for (const auto& pose : trajectory) {
    if ((pose.p - last).norm() < 0.05 && &pose != &trajectory.back()) continue;
    last = pose.p;
    points.push_back(pose.p);
    points.push_back(cameraCentre(pose, config.rig.cam0));
    if (config.rig.stereo) points.push_back(cameraCentre(pose, config.rig.cam1));
  }
  return points;
}

std::string sceneKindLabel(SceneKind kind) {
  return kind == SceneKind::kMachineHall ? "machine hall" : "Vicon room";
}

void writeText(const fs::path& path, const std::string& text) {
  writeFileAtomically(path,
                      [&](std::ostream& out) { out.write(text.data(), static_cast<std::streamsize>(text.size())); });
}

void writeBytes(const fs::path& path, const std::vector<unsigned char>& bytes) {
  writeFileAtomically(path, [&](std::ostream& out) {
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  });
}

/// PNG-encodes `image` into `out` (reused across frames); `what` names it if encoding fails.
void encodePng(const cv::Mat& image, const std::vector<int>& parameters, std::vector<unsigned char>& out,
               const std::string& what) {
  if (!cv::imencode(".png", image, out, parameters))
    throw std::runtime_error(fmt::format("sim: PNG encoding failed for {}", what));
}

}  // namespace

std::optional<fs::path> eurocGroundTruthFolder() {
  std::error_code ec;
  if (const char* env = std::getenv("SUPERVINS_SHARED"); env != nullptr) {
    const fs::path folder = fs::path(env) / kGroundTruthFolder;
    if (fs::is_directory(folder, ec)) return folder;
    return std::nullopt;  // an explicit SUPERVINS_SHARED without the folder means "absent"
  }
  const std::string compiled = SUPERVINS_DEFAULT_SHARED_DIR;
  if (!compiled.empty()) {
    const fs::path folder = fs::path(compiled) / kGroundTruthFolder;
    if (fs::is_directory(folder, ec)) return folder.lexically_normal();
  }
  return std::nullopt;
}

MotionSource resolveMotionSource(const SimConfig& config, const std::string& source) {
  const std::string& spec = config.motion.trajectory;
  const double needed = config.motion.start_offset_s + config.motion.speed * config.duration_s;
  if (spec.rfind(kEurocPrefix, 0) == 0) {
    const std::string name = spec.substr(std::string(kEurocPrefix).size());
    const auto folder = eurocGroundTruthFolder();
    if (folder) {
      const fs::path file = *folder / name;
      std::error_code ec;
      if (!fs::is_regular_file(file, ec))
        throw ConfigError(source, "motion.trajectory", fmt::format("{} does not exist", file.string()));
      return {readTrajectory(file), file.string()};
    }
    spdlog::warn("sim: the EuRoC ground truth folder ({}) is absent; using the procedural path instead of {}",
                 kGroundTruthFolder, name);
  } else if (spec != "procedural") {
    return {readTrajectory(spec), spec};
  }
  return {proceduralTrajectory(needed + kProceduralMarginS, kProceduralStartStamp), "procedural"};
}

SimWorld buildWorld(const SimConfig& config, const std::string& source) {
  validateSimConfig(config, source);
  SimWorld world;
  world.source = resolveMotionSource(config, source);
  const Trajectory& trajectory = world.source.trajectory;
  if (trajectory.size() < 10) throw InputError(world.source.description, 0, "the trajectory has fewer than 10 poses");
  const double available = toSeconds(trajectory.back().t - trajectory.front().t);
  const double needed = config.motion.start_offset_s + config.motion.speed * config.duration_s;
  if (needed > available)
    throw ConfigError(source, "duration_s",
                      fmt::format("{} covers {:.2f} s, but start_offset_s {} + speed {} x duration_s {} needs {:.2f} s",
                                  world.source.description, available, config.motion.start_offset_s,
                                  config.motion.speed, config.duration_s, needed));
  try {
    world.motion = std::make_unique<BodyMotion>(BodyMotion::fitTrajectory(trajectory, config.motion.start_offset_s,
                                                                          config.duration_s, config.motion.speed,
                                                                          config.motion.knot_spacing_s));
  } catch (const std::invalid_argument& e) {
    throw InputError(world.source.description, 0, fmt::format("cannot fit the motion splines: {}", e.what()));
  }
  world.start_stamp = world.source.description == "procedural"
                          ? kProceduralStartStamp
                          : trajectory.front().t + fromSeconds(config.motion.start_offset_s);

  world.textures = TextureLibrary::load(config.scene.textures, config.seed);
  addPaintTextures(config.scene.materials, config.seed, world.textures);
  const std::vector<Eigen::Vector3d> points = flightPoints(trajectory, config);
  world.kind = resolveSceneKind(config.scene.kind, points);
  SceneConfig scene_config = config.scene;
  scene_config.kind = world.kind;
  // Points are up to 2.5 cm from the thinned flight: keep that much more room.
  scene_config.clearance_m += 0.025;
  world.scene = buildScene(scene_config, points, world.textures, config.seed, config.lighting);
  if (static_cast<int>(world.scene.lamps.size()) < config.lighting.lamps)
    spdlog::warn("sim: {} of lighting.lamps = {} lamps found room under the ceiling", world.scene.lamps.size(),
                 config.lighting.lamps);
  for (std::size_t k = 0; k < config.lighting.events.size(); ++k)
    if (config.lighting.events[k].light >= static_cast<int>(world.scene.lamps.size()))
      throw ConfigError(source, fmt::format("lighting.events[{}].light", k),
                        fmt::format("lamp {} was not placed (the scene has {} lamps)", config.lighting.events[k].light,
                                    world.scene.lamps.size()));
  world.lightmaps =
      SceneLightmaps::bake(world.scene, config.lighting.lightmap_texel_m, config.lighting.shadows, config.threads);

  // The splines, not the thinned source, are what is flown: check them at the IMU rate,
  // over every exposure, for the body and both cameras.
  const double dt = 1.0 / config.rig.imu_rate_hz;
  const double margin = config.imaging.exposure_s;
  double min_clearance = std::numeric_limits<double>::infinity();
  double worst_t = 0.0;
  for (double t = -margin; t <= config.duration_s + margin; t += dt) {
    const Eigen::Isometry3d T_wb = world.motion->pose(t);
    for (const Eigen::Vector3d& p :
         {Eigen::Vector3d(T_wb.translation()), Eigen::Vector3d(T_wb * config.rig.cam0.T_B_S.translation()),
          Eigen::Vector3d(T_wb * config.rig.cam1.T_B_S.translation())}) {
      const double c = world.scene.clearance(p);
      if (c < min_clearance) {
        min_clearance = c;
        worst_t = t;
      }
    }
  }
  world.min_clearance_m = min_clearance;
  if (min_clearance < 0.5 * config.scene.clearance_m)
    throw std::runtime_error(
        fmt::format("sim: the flight comes within {:.3f} m of the scene at t = {:.3f} s "
                    "(clearance {} m); the motion spline strays from the trajectory there",
                    min_clearance, worst_t, config.scene.clearance_m));
  return world;
}

SimSummary simulateSequence(const SimConfig& config, const std::string& source, const fs::path& out,
                            const SimOutputOptions& options, const std::function<void(const SimProgress&)>& progress) {
  const auto started = std::chrono::steady_clock::now();
  std::error_code ec;
  const fs::path mav0 = out / "mav0";
  if (fs::exists(mav0, ec)) {
    if (!options.overwrite)
      throw InputError(mav0.string(), 0, "already exists; pass --overwrite to replace it (or choose another --out)");
    fs::remove_all(mav0, ec);
    if (ec) throw InputError(mav0.string(), 0, fmt::format("cannot remove: {}", ec.message()));
  }
  SimWorld world = buildWorld(config, source);
  spdlog::info("sim: {} ({:.1f} s at speed {}), {} with {} boxes, {} textures; clearance >= {:.2f} m",
               world.source.description, config.duration_s, config.motion.speed, sceneKindLabel(world.kind),
               world.scene.boxes.size(), world.textures.size(), world.min_clearance_m);

  // IMU and ground truth at the IMU rate, from simulation time 0.
  const auto imu_period = static_cast<TimestampNs>(std::llround(1e9 / config.rig.imu_rate_hz));
  const auto camera_period = static_cast<TimestampNs>(std::llround(1e9 / config.rig.cam0.rate_hz));
  ImuTiming timing;
  timing.start = world.start_stamp;
  timing.period = imu_period;
  timing.count =
      static_cast<std::size_t>(std::floor(config.duration_s * 1e9 / static_cast<double>(imu_period) + 1e-9)) + 1;
  const SyntheticImu imu = synthesizeImu(*world.motion, timing, config.imu, config.gravity, config.seed);
  writeEurocImu(mav0 / "imu0" / "data.csv", imu.samples);
  ImuCalibration imu_calibration;
  imu_calibration.rate_hz = config.rig.imu_rate_hz;
  imu_calibration.gyroscope_noise_density = config.imu.gyroscope_noise_density;
  imu_calibration.gyroscope_random_walk = config.imu.gyroscope_random_walk;
  imu_calibration.accelerometer_noise_density = config.imu.accelerometer_noise_density;
  imu_calibration.accelerometer_random_walk = config.imu.accelerometer_random_walk;
  writeImuSensorYaml(mav0 / "imu0" / "sensor.yaml", imu_calibration,
                     "supervins sim IMU (noise model of EuRoC's ADIS16448)");
  writeEurocStates(mav0 / "state_groundtruth_estimate0" / "data.csv", imu.ground_truth);
  writeExtrinsicsOnlyYaml(mav0 / "state_groundtruth_estimate0" / "sensor.yaml", Eigen::Isometry3d::Identity(),
                          "visual-inertial", "supervins sim: exact ground truth of the body (IMU) frame");
  writeText(mav0 / "body.yaml", "%YAML:1.0\ncomment: supervins sim body (the IMU frame)\n");

  // Images.
  std::vector<const CameraCalibration*> cameras = {&config.rig.cam0};
  if (config.rig.stereo) cameras.push_back(&config.rig.cam1);
  std::vector<std::unique_ptr<FrameRenderer>> renderers;
  for (std::size_t c = 0; c < cameras.size(); ++c)
    renderers.push_back(std::make_unique<FrameRenderer>(*cameras[c], static_cast<int>(c), *world.motion, world.scene,
                                                        world.textures, config.imaging, config.seed, config.threads,
                                                        &world.lightmaps));
  // Light levels per exposure, and the exposure itself: one auto-exposure controller driven by
  // cam0 sets both cameras (stereo VI sensors expose their cameras together).
  const LightSchedule schedule(config.lighting, world.scene.lamps);
  AutoExposure auto_exposure(config.imaging.auto_exposure,
                             ExposureSetting{config.imaging.exposure_s, config.imaging.gain});
  std::vector<double> lamp_levels(world.scene.lamps.size(), 1.0);
  std::vector<FrameExposure> exposures;
  if (config.imaging.auto_exposure.enabled) {
    // The camera was running before the recording: its AEC starts settled on the first view.
    const double e0 = config.imaging.exposure_s;
    for (std::size_t l = 0; l < lamp_levels.size(); ++l) lamp_levels[l] = schedule.lampLevel(l, -0.5 * e0, 0.5 * e0);
    if (!world.lightmaps.empty()) world.lightmaps.combine(lamp_levels);
    renderers[0]->setLightLevels(config.lighting.ambient_level * schedule.ambientLevel(-0.5 * e0, 0.5 * e0),
                                 lamp_levels);
    const int frames_taken =
        auto_exposure.settle([&](const ExposureSetting& s) { return cv::mean(renderers[0]->render(0.0, 0, s))[0]; });
    spdlog::info("sim: auto-exposure settled on the first view in {} frames: {:.2f} ms, gain {:.2f}", frames_taken,
                 1e3 * auto_exposure.next().exposure_s, auto_exposure.next().gain);
  }
  const auto frames =
      static_cast<std::size_t>(std::floor(config.duration_s * 1e9 / static_cast<double>(camera_period) + 1e-9)) + 1;
  std::vector<std::string> lists(cameras.size(), "#timestamp [ns],filename\n");
  std::vector<std::string> depth_lists(cameras.size(),
                                       "#timestamp [ns],filename,p_WC_x [m],p_WC_y [m],p_WC_z [m],q_WC_w,q_WC_x,q_WC_y,"
                                       "q_WC_z\n");
  std::vector<std::vector<unsigned char>> encoded_depth(cameras.size());
  cv::Mat depth_mm;
  std::vector<std::vector<unsigned char>> encoded(cameras.size());
  const std::vector<int> png_parameters = {cv::IMWRITE_PNG_COMPRESSION, options.png_compression};
  SimSummary summary;
  double subframe_sum = 0.0;
  for (std::size_t f = 0; f < frames; ++f) {
    const TimestampNs offset = static_cast<TimestampNs>(f) * camera_period;
    const TimestampNs stamp = world.start_stamp + offset;
    const std::string name = fmt::format("{}.png", stamp);
    const ExposureSetting setting = auto_exposure.next();
    const double t_mid = toSeconds(offset);
    const double t0 = t_mid - 0.5 * setting.exposure_s, t1 = t_mid + 0.5 * setting.exposure_s;
    for (std::size_t l = 0; l < lamp_levels.size(); ++l) lamp_levels[l] = schedule.lampLevel(l, t0, t1);
    if (!world.lightmaps.empty()) world.lightmaps.combine(lamp_levels);
    const double ambient = config.lighting.ambient_level * schedule.ambientLevel(t0, t1);
    exposures.push_back({stamp, static_cast<TimestampNs>(std::llround(setting.exposure_s * 1e9)), setting.gain});
    for (std::size_t c = 0; c < cameras.size(); ++c) {
      renderers[c]->setLightLevels(ambient, lamp_levels);
      const cv::Mat& image = renderers[c]->render(t_mid, f, setting);
      if (c == 0) auto_exposure.observe(cv::mean(image)[0]);
      subframe_sum += renderers[c]->lastSubframes();
      summary.max_subframes = std::max(summary.max_subframes, renderers[c]->lastSubframes());
      encodePng(image, png_parameters, encoded[c], name);
      if (options.depth) {
        encodeDepthMillimetres(renderers[c]->renderDepth(toSeconds(offset)), image.cols, image.rows, depth_mm);
        encodePng(depth_mm, png_parameters, encoded_depth[c], "depth " + name);
        const Eigen::Isometry3d T_wc = renderers[c]->cameraPose(toSeconds(offset));
        const Eigen::Quaterniond q(T_wc.linear());
        const Eigen::Vector3d p = T_wc.translation();
        fmt::format_to(std::back_inserter(depth_lists[c]), "{},{},{},{},{},{},{},{},{}\n", stamp, name, p.x(), p.y(),
                       p.z(), q.w(), q.x(), q.y(), q.z());
      }
    }
    for (std::size_t c = 0; c < cameras.size(); ++c) {
      const fs::path folder = mav0 / fmt::format("cam{}", c);
      writeBytes(folder / "data" / name, encoded[c]);
      lists[c] += fmt::format("{},{}\n", stamp, name);
      if (options.depth) writeBytes(folder / "depth" / "data" / name, encoded_depth[c]);
    }
    if (progress) {
      SimProgress p;
      p.frames_done = f + 1;
      p.frames_total = frames;
      p.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
      p.mean_subframes = subframe_sum / static_cast<double>((f + 1) * cameras.size());
      progress(p);
    }
  }
  // The lists and calibrations last: an interrupted run leaves no dataset that looks complete.
  for (std::size_t c = 0; c < cameras.size(); ++c) {
    const fs::path folder = mav0 / fmt::format("cam{}", c);
    writeText(folder / "data.csv", lists[c]);
    writeCameraExposures(folder / "exposure.csv", exposures);
    if (options.depth) writeText(folder / "depth" / "data.csv", depth_lists[c]);
    CameraCalibration calibration = *cameras[c];
    calibration.rate_hz = config.rig.cam0.rate_hz;
    writeCameraSensorYaml(folder / "sensor.yaml", calibration,
                          fmt::format("supervins sim cam{} ({} preset)", c, config.preset));
  }
  writeText(out / "sim_config.yaml", simConfigToYaml(config));

  summary.frames = frames;
  summary.imu_samples = imu.samples.size();
  summary.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  summary.mean_subframes = subframe_sum / static_cast<double>(frames * cameras.size());
  summary.motion = world.source.description;
  summary.kind = world.kind;
  summary.boxes = world.scene.boxes.size();
  summary.textures = world.textures.size();
  summary.min_clearance_m = world.min_clearance_m;
  return summary;
}

}  // namespace supervins::sim
