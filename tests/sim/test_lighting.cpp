// Image formation v2: lamps with inverse-square falloff and cast shadows, changing light
// (switches, ramps, mains flicker), auto-exposure, plain and specular materials, the exposure
// side file, and the validation of every new key. Each test would fail without its effect.

#include <cmath>
#include <fstream>
#include <numbers>
#include <set>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "supervins/camera/pinhole_radtan.h"
#include "supervins/common/error.h"
#include "supervins/io/camera_exposure.h"
#include "supervins/sim/auto_exposure.h"
#include "supervins/sim/camera_rays.h"
#include "supervins/sim/lighting.h"
#include "supervins/sim/lightmap.h"
#include "supervins/sim/renderer.h"
#include "supervins/sim/scene_builder.h"
#include "supervins/sim/sim_config.h"
#include "supervins/sim/simulator.h"
#include "support/test_support.h"

namespace supervins::sim {
namespace {

namespace fs = std::filesystem;

/// An undistorted 320 x 240 camera (f = 200 px).
camera::PinholeRadtan testCamera() {
  return camera::PinholeRadtan(320, 240, Eigen::Vector4d(200.0, 200.0, 159.5, 119.5), {0.0, 0.0, 0.0, 0.0});
}

/// A camera at `centre` looking straight down (image x = world x, image y = world -y).
Eigen::Isometry3d lookingDown(const Eigen::Vector3d& centre) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  T.translation() = centre;
  return T;
}

/// A 12 x 12 x 4 m room (floor at z = 0) of one constant texture, shaded by ambient only.
struct LitRoom {
  Scene scene;
  TextureLibrary textures;
};

LitRoom litRoom(float reflectance, float ambient_brightness) {
  LitRoom r;
  r.textures.add(cv::Mat(64, 64, CV_32F, cv::Scalar(1.0f)), "white", TextureKind::kProcedural);
  SceneBox room;
  room.interior = true;
  room.half_extent = Eigen::Vector3d(6.0, 6.0, 2.0);
  room.center = Eigen::Vector3d(0.0, 0.0, 2.0);
  for (auto& f : room.faces) {
    f.metres_per_repeat = 1.0f;
    f.brightness = ambient_brightness;
    f.reflectance = reflectance;
  }
  r.scene.boxes.push_back(room);
  return r;
}

Lamp pointLamp(const Eigen::Vector3d& position, double intensity) {
  Lamp lamp;
  lamp.kind = LampKind::kPoint;
  lamp.position = position;
  lamp.intensity = intensity;
  return lamp;
}

std::vector<float> renderOnce(Renderer& renderer, const CameraRays& rays, const Eigen::Isometry3d& T_wc) {
  std::vector<float> radiance;
  const RenderSample sample{T_wc, Eigen::Vector2f::Zero()};
  renderer.render(rays, std::span<const RenderSample>(&sample, 1), radiance);
  return radiance;
}

TEST(Lighting, ShadowedPixelsAreDarkerByTheLampsShareAndLitOnesFallOffWithDistanceSquared) {
  LitRoom r = litRoom(0.5f, 0.1f);
  // A table-sized block between the lamp and the floor.
  SceneBox block;
  block.half_extent = Eigen::Vector3d(0.4, 0.4, 0.05);
  block.center = Eigen::Vector3d(0.0, 0.0, 1.0);
  for (auto& f : block.faces) {
    f.brightness = 0.1f;
    f.reflectance = 0.5f;
  }
  r.scene.boxes.push_back(block);
  const Eigen::Vector3d lamp_position(0.3, 0.2, 3.0);
  r.scene.lamps.push_back(pointLamp(lamp_position, 8.0));
  const SceneLightmaps maps = SceneLightmaps::bake(r.scene, 0.02, true, 2);
  SceneLightmaps combined = maps;
  const std::vector<double> levels = {1.0};
  combined.combine(levels);

  const camera::PinholeRadtan model = testCamera();
  const CameraRays rays(model);
  Renderer renderer(r.scene, r.textures, RendererOptions{4.0f, 2}, &combined);
  const Eigen::Isometry3d T_wc = lookingDown(Eigen::Vector3d(0.0, 0.0, 3.5));
  const std::vector<float> radiance = renderOnce(renderer, rays, T_wc);

  // Every floor pixel: in shadow (the segment to the lamp meets the block) or lit; skip the
  // penumbra of the texel grid (points whose 4 cm neighbours disagree).
  auto shadowed = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector3d to = lamp_position - p;
    const auto hit = r.scene.intersect(p + 1e-4 * Eigen::Vector3d::UnitZ(), to);
    return hit && hit->box == 1 && hit->distance < to.norm();
  };
  int lit_count = 0, shadow_count = 0;
  double worst_lit = 0.0, worst_shadow = 0.0;
  for (int v = 0; v < model.height(); v += 2) {
    for (int u = 0; u < model.width(); u += 2) {
      const Eigen::Vector3d ray = T_wc.linear() * model.unproject(Eigen::Vector2d(u, v));
      const auto hit = r.scene.intersect(T_wc.translation(), ray);
      if (!hit || hit->box != 0 || hit->face != 4) continue;  // the floor only
      const Eigen::Vector3d p = T_wc.translation() + hit->distance * ray.normalized();
      const bool s = shadowed(p);
      bool edge = false;
      for (const auto& d : {Eigen::Vector3d(0.04, 0, 0), Eigen::Vector3d(-0.04, 0, 0), Eigen::Vector3d(0, 0.04, 0),
                            Eigen::Vector3d(0, -0.04, 0)})
        if (shadowed(p + d) != s) edge = true;
      if (edge) continue;
      const double got = radiance[static_cast<std::size_t>(v * model.width() + u)];
      const Eigen::Vector3d to = lamp_position - p;
      const double lamp_light = 0.5 * 8.0 * to.normalized().z() / to.squaredNorm();
      const double expected = 0.1 + (s ? 0.0 : lamp_light);
      if (s) {
        ++shadow_count;
        worst_shadow = std::max(worst_shadow, std::abs(got - expected) / expected);
      } else {
        ++lit_count;
        worst_lit = std::max(worst_lit, std::abs(got - expected) / expected);
      }
    }
  }
  ASSERT_GT(shadow_count, 200) << "the block casts a shadow into view";
  ASSERT_GT(lit_count, 2000);
  // In shadow only the ambient remains; lit pixels get the lamp's cos / r^2 (bilinear between
  // texels: 2 cm at ~3 m changes the falloff by < 1 %).
  EXPECT_LT(worst_shadow, 0.01) << "shadowed floor is ambient only";
  EXPECT_LT(worst_lit, 0.02) << "lit floor is ambient + intensity x cos / r^2";

  // Without shadow rays the same floor is lit everywhere: the shadow is the occlusion.
  SceneLightmaps unshadowed = SceneLightmaps::bake(r.scene, 0.02, false, 2);
  unshadowed.combine(levels);
  Renderer bare(r.scene, r.textures, RendererOptions{4.0f, 2}, &unshadowed);
  const std::vector<float> no_shadow = renderOnce(bare, rays, T_wc);
  int darker = 0, compared = 0;
  for (std::size_t i = 0; i < radiance.size(); ++i) {
    if (no_shadow[i] <= 0.0f) continue;
    ++compared;
    if (radiance[i] < 0.5f * no_shadow[i]) ++darker;
  }
  EXPECT_GT(compared, 0);
  EXPECT_GT(darker, 200) << "shadowed pixels are darker than the same scene without shadow rays";
}

TEST(Lighting, SpecularHighlightSitsAtTheMirrorPointAndMovesWithTheViewpoint) {
  LitRoom r = litRoom(0.2f, 0.05f);
  for (auto& f : r.scene.boxes[0].faces) {
    f.specular = 1.0f;
    f.shininess = 200.0f;
  }
  const Eigen::Vector3d lamp_position(0.0, 0.0, 3.0);
  r.scene.lamps.push_back(pointLamp(lamp_position, 4.0));
  SceneLightmaps maps = SceneLightmaps::bake(r.scene, 0.05, true, 2);
  const std::vector<double> levels = {1.0};
  maps.combine(levels);
  const camera::PinholeRadtan model = testCamera();
  const CameraRays rays(model);
  Renderer renderer(r.scene, r.textures, RendererOptions{4.0f, 2}, &maps);
  std::vector<Eigen::Vector3d> peaks;
  for (const double x : {0.6, 1.2}) {
    // Looking down from (x, 0, 2): the lamp's mirror image in the floor is seen where the line
    // from the camera to (0, 0, -3) crosses z = 0, at x (1 - 2 / 5).
    const Eigen::Isometry3d T_wc = lookingDown(Eigen::Vector3d(x, 0.0, 2.0));
    const std::vector<float> radiance = renderOnce(renderer, rays, T_wc);
    const auto brightest = std::max_element(radiance.begin(), radiance.end()) - radiance.begin();
    const Eigen::Vector2d uv(static_cast<double>(brightest % model.width()),
                             static_cast<double>(brightest / model.width()));
    const Eigen::Vector3d ray = T_wc.linear() * model.unproject(uv);
    const auto hit = r.scene.intersect(T_wc.translation(), ray);
    ASSERT_TRUE(hit);
    const Eigen::Vector3d p = T_wc.translation() + hit->distance * ray.normalized();
    const Eigen::Vector3d mirror(x * (1.0 - 2.0 / 5.0), 0.0, 0.0);
    EXPECT_LT((p - mirror).norm(), 0.03) << "camera x " << x << ": highlight at " << p.transpose();
    // A highlight, not the diffuse maximum below the lamp: well above its surroundings.
    EXPECT_GT(radiance[static_cast<std::size_t>(brightest)], 2.0 * radiance[static_cast<std::size_t>(120 * 320 + 5)]);
    peaks.push_back(p);
  }
  EXPECT_GT((peaks[1] - peaks[0]).norm(), 0.3) << "the highlight moves with the viewpoint";
}

TEST(Lighting, FlickerHasTheMainsPeriodAndIntegratesOverTheExposure) {
  LightingConfig config;
  config.flicker.depth = 0.5;
  config.flicker.frequency_hz = 120.0;
  std::vector<Lamp> lamps(3);
  for (int i = 0; i < 3; ++i) lamps[static_cast<std::size_t>(i)].phase = i;
  const LightSchedule schedule(config, lamps);
  const double period = 1.0 / 120.0;
  const double short_exposure = 1e-5;
  auto instant = [&](std::size_t lamp, double t) { return schedule.lampLevel(lamp, t, t + short_exposure); };
  double lo = 10.0, hi = 0.0;
  for (int k = 0; k < 200; ++k) {
    const double t = 0.3 + period * k / 200.0;
    lo = std::min(lo, instant(0, t));
    hi = std::max(hi, instant(0, t));
    EXPECT_NEAR(instant(0, t), instant(0, t + period), 1e-6) << "periodic at 1/f";
    EXPECT_NEAR(instant(0, t), instant(0, t + 7.0 * period), 1e-6);
  }
  EXPECT_NEAR(hi, 1.5, 0.01);
  EXPECT_NEAR(lo, 0.5, 0.01);
  // An exposure of whole periods averages the flicker out, whatever its phase.
  for (const double t : {0.1, 0.1013, 0.2377}) EXPECT_NEAR(schedule.lampLevel(0, t, t + 2.0 * period), 1.0, 1e-3);
  // The three supply phases are apart: at any instant the three lamps differ.
  EXPECT_GT(std::abs(instant(0, 0.5) - instant(1, 0.5)) + std::abs(instant(1, 0.5) - instant(2, 0.5)), 0.3);
  // A 25 Hz camera with 3 ms exposures: each frame catches another phase, repeating every 5
  // frames (120 / 25 = 4.8 periods per frame).
  std::vector<double> frames;
  for (int f = 0; f < 10; ++f) frames.push_back(schedule.lampLevel(0, f / 25.0 - 0.0015, f / 25.0 + 0.0015));
  double step = 0.0;
  for (int f = 1; f < 10; ++f) step = std::max(step, std::abs(frames[f] - frames[f - 1]));
  EXPECT_GT(step, 0.3) << "frame-to-frame brightness steps";
  for (int f = 0; f < 5; ++f) EXPECT_NEAR(frames[f], frames[f + 5], 1e-6);
  // Without flicker nothing changes.
  const LightSchedule steady(LightingConfig{}, lamps);
  EXPECT_TRUE(steady.isConstant());
  EXPECT_EQ(steady.lampLevel(0, 0.1, 0.103), 1.0);
}

TEST(Lighting, SwitchesAndRampsChangeTheLevelOfTheLightsTheyName) {
  LightingConfig config;
  config.events = {{2.0, LightEvent::kAllLamps, 0.0, 0.0}, {3.0, 1, 1.0, 0.0}, {4.0, LightEvent::kAmbient, 0.2, 1.0}};
  const std::vector<Lamp> lamps(2);
  const LightSchedule s(config, lamps);
  EXPECT_EQ(s.lampLevel(0, 1.0, 1.003), 1.0);
  EXPECT_NEAR(s.lampLevel(0, 2.1, 2.103), 0.0, 1e-12);
  EXPECT_NEAR(s.lampLevel(1, 2.1, 2.103), 0.0, 1e-12);
  EXPECT_NEAR(s.lampLevel(1, 3.5, 3.503), 1.0, 1e-12);
  EXPECT_NEAR(s.lampLevel(0, 3.5, 3.503), 0.0, 1e-12);
  // An exposure across the switch integrates it: half on, half off.
  EXPECT_NEAR(s.lampLevel(0, 1.999, 2.001), 0.5, 0.01);
  // The ambient ramps linearly from 1 to 0.2 over 4..5 s; lamps are unaffected by it.
  EXPECT_NEAR(s.ambientLevel(4.5, 4.5001), 0.6, 1e-3);
  EXPECT_NEAR(s.ambientLevel(5.5, 5.5001), 0.2, 1e-9);
  EXPECT_NEAR(s.ambientLevel(3.0, 3.0001), 1.0, 1e-9);
  EXPECT_FALSE(s.isConstant());
}

TEST(AutoExposure, BrightnessStepsWhenTheViewMovesFromBrightToDarkThenRecovers) {
  AutoExposureConfig config;
  config.enabled = true;
  config.target_mean_dn = 100.0;
  config.max_exposure_s = 0.012;
  config.max_gain = 4.0;
  config.lag_frames = 2;
  config.max_step = 1.25;
  AutoExposure aec(config, ExposureSetting{0.003, 1.0});
  // The camera sees a scene giving 100 DN at 3 ms, gain 1, then one 8x darker from frame 10.
  auto brightness = [](int frame, const ExposureSetting& s) {
    const double scene = frame < 10 ? 1.0 : 0.125;
    return std::min(255.0, 100.0 * scene * s.exposure_s / 0.003 * s.gain);
  };
  std::vector<double> means;
  std::vector<ExposureSetting> settings;
  for (int f = 0; f < 60; ++f) {
    const ExposureSetting s = aec.next();
    settings.push_back(s);
    means.push_back(brightness(f, s));
    aec.observe(means.back());
  }
  // Steady before the step: nothing changes.
  for (int f = 0; f < 10; ++f) EXPECT_DOUBLE_EQ(settings[f].exposure_s, 0.003);
  // The image darkens 8x at the step; the controller reacts only lag_frames later.
  EXPECT_LT(means[10], 0.2 * means[9]);
  EXPECT_DOUBLE_EQ(settings[11].exposure_s, 0.003);
  EXPECT_GT(settings[12].exposure_s, 0.003);
  // At most max_step per frame, exposure first, then gain.
  for (int f = 1; f < 60; ++f) {
    const double ratio =
        (settings[f].exposure_s * settings[f].gain) / (settings[f - 1].exposure_s * settings[f - 1].gain);
    EXPECT_LE(ratio, config.max_step + 1e-9) << f;
    EXPECT_GE(ratio, 1.0 / config.max_step - 1e-9) << f;
    if (settings[f].gain > 1.0) {
      EXPECT_DOUBLE_EQ(settings[f].exposure_s, config.max_exposure_s) << f;
    }
  }
  // Consecutive frames differ in brightness while it catches up (what breaks brightness
  // constancy), and it ends within its tolerance of the target at 12 ms x gain 2.
  int stepping = 0;
  for (int f = 12; f < 25; ++f)
    if (means[f] > 1.1 * means[f - 1]) ++stepping;
  EXPECT_GE(stepping, 5);
  EXPECT_NEAR(means.back(), 100.0, 100.0 * config.tolerance + 1e-9);
  EXPECT_NEAR(settings.back().exposure_s, 0.012, 1e-12);
  EXPECT_NEAR(settings.back().gain, 2.0, 2.0 * config.tolerance);
  // Settling on a first view (the camera ran before the recording) starts it at the target.
  AutoExposure settled(config, ExposureSetting{0.001, 1.0});
  const int taken = settled.settle([&](const ExposureSetting& s) { return brightness(20, s); });
  EXPECT_GT(taken, 5);
  EXPECT_LT(taken, 60);
  EXPECT_NEAR(brightness(20, settled.next()), 100.0, 100.0 * config.tolerance + 1e-9);
  // Disabled, it never moves.
  AutoExposure fixed(AutoExposureConfig{}, ExposureSetting{0.003, 1.0});
  for (int f = 0; f < 20; ++f) fixed.observe(f < 10 ? 100.0 : 12.5);
  EXPECT_EQ(fixed.next().exposure_s, 0.003);
  EXPECT_EQ(fixed.next().gain, 1.0);
}

TEST(Materials, PaintIsNearlyUniformAndPlainShareRepaintsTheScene) {
  const cv::Mat paint = makePaintTexture(256, 3, 0, 0.5, 0.015);
  cv::Scalar mean, stddev;
  cv::meanStdDev(paint, mean, stddev);
  EXPECT_NEAR(mean[0], 0.5, 0.005);
  EXPECT_NEAR(stddev[0], 0.5 * 0.015, 0.5 * 0.015 * 0.15);

  SceneConfig config;
  config.kind = SceneKind::kViconRoom;
  config.textures.source = TextureSource::kProcedural;
  TextureLibrary textures = TextureLibrary::procedural(4, 64, 1);
  const std::vector<Eigen::Vector3d> path = {{0, 0, 1}, {1, 0, 1}, {1, 1, 1.2}};
  const Scene before = buildScene(config, path, textures, 5);
  config.materials.plain_share = 1.0;
  config.materials.specular_share = 0.5;
  addPaintTextures(config.materials, 5, textures);
  const Scene after = buildScene(config, path, textures, 5);
  ASSERT_EQ(before.boxes.size(), after.boxes.size()) << "materials do not move the geometry";
  const auto paints = textures.paintTextures();
  ASSERT_FALSE(paints.empty());
  int painted = 0, specular = 0, faces = 0;
  for (std::size_t b = 0; b < after.boxes.size(); ++b) {
    EXPECT_EQ(before.boxes[b].center, after.boxes[b].center);
    if (after.boxes[b].label == "poster") continue;
    for (const auto& f : after.boxes[b].faces) {
      ++faces;
      if (std::find(paints.begin(), paints.end(), f.texture) != paints.end()) ++painted;
      if (f.specular > 0.0f) ++specular;
    }
  }
  EXPECT_EQ(painted, faces) << "plain_share 1 paints every surface but the posters";
  EXPECT_GT(specular, faces / 4);
  EXPECT_LT(specular, 3 * faces / 4);
}

TEST(Lighting, ScenesPlaceLampsUnderTheCeilingClearOfTheFlight) {
  SceneConfig config;
  config.kind = SceneKind::kMachineHall;
  config.textures.source = TextureSource::kProcedural;
  const TextureLibrary textures = TextureLibrary::procedural(4, 64, 1);
  std::vector<Eigen::Vector3d> path;
  for (int i = 0; i < 100; ++i) path.emplace_back(0.1 * i, 0.05 * i, 1.5 + 0.01 * i);
  LightingConfig lighting;
  lighting.lamps = 9;
  const Scene scene = buildScene(config, path, textures, 2, lighting);
  ASSERT_EQ(scene.lamps.size(), 9u);
  const SceneBox& room = scene.boxes.front();
  const double ceiling = room.center.z() + room.half_extent.z();
  int housings = 0;
  for (const SceneBox& box : scene.boxes)
    if (box.label == "lamp") {
      ++housings;
      EXPECT_GT(box.faces[4].emission, 0.0f);
      EXPECT_GE(box.faces[4].lamp, 0);
    }
  EXPECT_EQ(housings, 9);
  for (const Lamp& lamp : scene.lamps) {
    EXPECT_NEAR(lamp.position.z(), ceiling - lighting.lamp_below_ceiling_m, 1e-9);
    for (const auto& p : path) EXPECT_GT((lamp.position - p).norm(), config.clearance_m);
  }
  // Without lamps, the scene is the one it always was.
  const Scene plain = buildScene(config, path, textures, 2);
  EXPECT_TRUE(plain.lamps.empty());
  EXPECT_EQ(plain.boxes.size() + 9, scene.boxes.size());
}

/// `supervins sim`-equivalent in process on tiny images: procedural path and textures.
SimConfig tinyConfig(const std::string& preset, double duration) {
  SimConfig c = presetConfig(preset);
  c.duration_s = duration;
  c.motion.trajectory = "procedural";
  c.scene.textures.source = TextureSource::kProcedural;
  c.scene.textures.procedural_size = 64;
  c.scene.textures.procedural_count = 4;
  c.rig.stereo = false;
  CameraCalibration& cam = c.rig.cam0;
  cam.width = 188;
  cam.height = 120;
  cam.intrinsics = Eigen::Vector4d(cam.intrinsics[0] / 4, cam.intrinsics[1] / 4, (cam.intrinsics[2] + 0.5) / 4 - 0.5,
                                   (cam.intrinsics[3] + 0.5) / 4 - 0.5);
  c.lighting.lightmap_texel_m = 0.2;
  return c;
}

TEST(SimOutput, ExposureOfEveryFrameIsWrittenAndReadBackAndFollowsTheLight) {
  SimConfig config = tinyConfig("lights_off", 1.2);
  config.lighting.events = {{0.5, LightEvent::kAllLamps, 0.0, 0.0}};
  config.lighting.ambient_level = 0.05;
  const fs::path out = test::scratchDir("sim_exposure");
  simulateSequence(config, "test", out, SimOutputOptions{}, {});
  const auto rows = readCameraExposures(out / "mav0" / "cam0" / "exposure.csv");
  ASSERT_EQ(rows.size(), 25u);
  // The stamps are the images'.
  std::ifstream list(out / "mav0" / "cam0" / "data.csv");
  std::string line;
  std::getline(list, line);
  std::vector<double> means;
  for (const auto& row : rows) {
    ASSERT_TRUE(std::getline(list, line));
    EXPECT_EQ(line.substr(0, line.find(',')), fmt::format("{}", row.t));
    const cv::Mat image =
        cv::imread((out / "mav0" / "cam0" / "data" / fmt::format("{}.png", row.t)).string(), cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(image.empty());
    means.push_back(cv::mean(image)[0]);
  }
  // The lamps go off at 0.5 s (frame 10 is exposed across the switch, frame 11 is the first
  // dark one): the image darkens at once, then the exposure rises.
  ASSERT_EQ(means.size(), rows.size());
  const double before_off = means.at(9), after_off = means.at(11), last = means.at(24);
  EXPECT_LT(after_off, 0.6 * before_off);
  auto total = [&](std::size_t f) { return static_cast<double>(rows[f].exposure) * rows[f].gain; };
  EXPECT_GE(total(11), total(9)) << "the darkening is the light's, not the exposure's";
  EXPECT_GT(total(24), 1.5 * total(11)) << "the controller raises exposure x gain after the lights go off";
  EXPECT_GT(last, after_off);
}

TEST(SimOutput, ExposureFileErrorsNameTheFileAndLine) {
  const fs::path file = test::scratchDir("sim_exposure_file") / "exposure.csv";
  {
    std::ofstream out(file);
    out << "#timestamp [ns],exposure [ns],gain\n100,3000000,1\n200,-5,1\n";
  }
  try {
    readCameraExposures(file);
    FAIL() << "a negative exposure must be rejected";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("exposure.csv:3"), std::string::npos) << e.what();
  }
}

/// The config in `yaml` is rejected with a ConfigError whose message names `key`.
::testing::AssertionResult rejectedNaming(const std::string& yaml, const std::string& key) {
  const fs::path file = test::scratchDir("sim_bad_config") / "bad.yaml";
  {
    std::ofstream out(file);
    out << yaml;
  }
  try {
    loadSimConfig(file);
    return ::testing::AssertionFailure() << "accepted: " << yaml;
  } catch (const ConfigError& e) {
    if (std::string(e.what()).find(key) == std::string::npos)
      return ::testing::AssertionFailure() << "message '" << e.what() << "' does not name " << key;
    return ::testing::AssertionSuccess();
  } catch (const InputError& e) {
    return ::testing::AssertionFailure() << "InputError instead of ConfigError for " << key << ": " << e.what();
  }
}

TEST(SimConfigV2, EveryNewKeyIsValidatedWithTheKeyNamed) {
  EXPECT_TRUE(rejectedNaming("lighting: {lamps: 2, lamp_floor_level: -1}\n", "lighting.lamp_floor_level"));
  EXPECT_TRUE(rejectedNaming("lighting: {lamps: 70}\n", "lighting.lamps"));
  EXPECT_TRUE(rejectedNaming("duration_s: 10\nlighting: {lamps: 2, events: [{time_s: 12, light: all, level: 0}]}\n",
                             "lighting.events[0].time_s"));
  EXPECT_TRUE(
      rejectedNaming("lighting: {lamps: 2, events: [{time_s: 1, light: 5, level: 0}]}\n", "lighting.events[0].light"));
  EXPECT_TRUE(rejectedNaming("lighting: {lamps: 2, events: [{time_s: 1, light: sun, level: 0}]}\n",
                             "lighting.events[0].light"));
  EXPECT_TRUE(rejectedNaming("lighting: {events: [{time_s: 1, level: -2}]}\n", "lighting.events[0].level"));
  EXPECT_TRUE(rejectedNaming("lighting: {events: [{time_s: 1}]}\n", "lighting.events[0].level"));
  EXPECT_TRUE(
      rejectedNaming("lighting: {events: [{time_s: 1, level: 0, colour: red}]}\n", "lighting.events[0].colour"));
  EXPECT_TRUE(rejectedNaming("lighting: {flicker: {depth: 1.5}}\n", "lighting.flicker.depth"));
  EXPECT_TRUE(rejectedNaming("lighting: {flicker: {frequency_hz: 0}}\n", "lighting.flicker.frequency_hz"));
  EXPECT_TRUE(rejectedNaming("lighting: {lamp_kind: laser}\n", "lighting.lamp_kind"));
  EXPECT_TRUE(rejectedNaming("lighting: {spot_half_angle_deg: 120}\n", "lighting.spot_half_angle_deg"));
  EXPECT_TRUE(rejectedNaming("lighting: {lightmap_texel_m: 0}\n", "lighting.lightmap_texel_m"));
  EXPECT_TRUE(rejectedNaming("lighting: {ambient_level: -0.1}\n", "lighting.ambient_level"));
  EXPECT_TRUE(rejectedNaming("imaging: {auto_exposure: {enabled: true, target_mean_dn: 300}}\n",
                             "imaging.auto_exposure.target_mean_dn"));
  EXPECT_TRUE(
      rejectedNaming("imaging: {auto_exposure: {max_exposure_s: 0.06}}\n", "imaging.auto_exposure.max_exposure_s"));
  EXPECT_TRUE(rejectedNaming("imaging: {auto_exposure: {max_gain: 0.5}}\n", "imaging.auto_exposure.max_gain"));
  EXPECT_TRUE(rejectedNaming("imaging: {auto_exposure: {lag_frames: 0}}\n", "imaging.auto_exposure.lag_frames"));
  EXPECT_TRUE(rejectedNaming("imaging: {auto_exposure: {max_step: 1}}\n", "imaging.auto_exposure.max_step"));
  EXPECT_TRUE(rejectedNaming("scene: {materials: {plain_share: 1.2}}\n", "scene.materials.plain_share"));
  EXPECT_TRUE(rejectedNaming("scene: {materials: {specular_share: -0.2}}\n", "scene.materials.specular_share"));
  EXPECT_TRUE(rejectedNaming("scene: {materials: {shininess: 0}}\n", "scene.materials.shininess"));
  EXPECT_TRUE(rejectedNaming("scene: {materials: {glossiness: 3}}\n", "scene.materials.glossiness"));
}

TEST(SimConfigV2, EveryHardPresetRoundTripsThroughItsYaml) {
  for (const auto& name : hardPresetNames()) {
    const SimConfig preset = presetConfig(name);
    const fs::path file = test::scratchDir("sim_hard_preset_" + name) / (name + ".yaml");
    {
      std::ofstream out(file);
      out << simConfigToYaml(preset);
    }
    const SimConfig again = loadSimConfig(file);
    EXPECT_EQ(simConfigToYaml(again), simConfigToYaml(preset)) << name;
    EXPECT_EQ(again.lighting.events.size(), preset.lighting.events.size()) << name;
  }
}

}  // namespace
}  // namespace supervins::sim

namespace supervins::sim {
namespace {

TEST(SimConfigV2, TheHardSuiteCoversEveryHardPresetOnTheFourMotionsWithANormalReference) {
  const auto suite = loadSimSuite(test::sourceDir() / "bench" / "suites" / "sim_hard.yaml");
  ASSERT_GE(suite.size(), 10u);
  std::set<std::string> presets, motions, motions_with_normal;
  for (const auto& s : suite) {
    EXPECT_EQ(s.config.duration_s, 60.0) << s.name;
    EXPECT_TRUE(s.config.rig.stereo) << s.name;
    const std::string& m = s.config.motion.trajectory;
    EXPECT_TRUE(m == "euroc:V1_02_medium.csv" || m == "euroc:V2_01_easy.csv" || m == "euroc:MH_02_easy.txt" ||
                m == "euroc:MH_04_difficult.csv")
        << s.name << ": " << m;
    motions.insert(m);
    presets.insert(s.config.preset);
    if (s.config.preset == "normal") motions_with_normal.insert(m);
  }
  EXPECT_EQ(motions.size(), 4u);
  EXPECT_EQ(motions_with_normal, motions) << "every motion has its normal reference";
  for (const auto& preset : hardPresetNames()) EXPECT_TRUE(presets.count(preset)) << preset;
}

}  // namespace
}  // namespace supervins::sim
