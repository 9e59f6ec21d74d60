// Each preset's images have the statistics it promises (docs/simulator.md, "Presets"):
//  - mean brightness: normal (and blur, fast) 60-130 DN; dark and dark_blur 0.4x normal +-10 %;
//  - noise: the std of (noisy - noise-free) matches the sensor model's prediction within 8 %,
//    and dark / dark_blur have at most half of normal's signal-to-noise ratio;
//  - blur extent: the edge spread of a step edge seen while moving equals the image motion
//    during the exposure (f v E / Z) within 10 % + 0.3 px.
// Tests use procedural textures and the procedural path, so they do not depend on what is
// installed.

#include <cmath>
#include <map>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "supervins/sim/frame_renderer.h"
#include "supervins/sim/simulator.h"

namespace supervins::sim {
namespace {

SimConfig testConfig(const std::string& preset) {
  SimConfig c = presetConfig(preset);
  c.duration_s = 5.0;
  c.motion.trajectory = "procedural";
  c.scene.textures.source = TextureSource::kProcedural;
  c.scene.textures.procedural_size = 256;
  c.scene.textures.procedural_count = 6;
  return c;
}

struct ImageStats {
  double mean = 0.0;
  double noise_std = 0.0;      ///< measured: std of noisy - noise-free
  double predicted_std = 0.0;  ///< from the sensor model and the noise-free image
};

ImageStats measure(const std::string& preset) {
  const SimConfig config = testConfig(preset);
  const SimWorld world = buildWorld(config, "test");
  ImagingConfig clean_imaging = config.imaging;
  clean_imaging.noise = false;
  FrameRenderer noisy(config.rig.cam0, 0, *world.motion, world.scene, world.textures, config.imaging, 3, 2);
  FrameRenderer clean(config.rig.cam0, 0, *world.motion, world.scene, world.textures, clean_imaging, 3, 2);
  const double gain = config.imaging.gain / config.imaging.sensor.electrons_per_dn;  // DN per electron
  const double read = config.imaging.sensor.read_noise_electrons;
  double sum = 0.0, residual_sq = 0.0, predicted_sq = 0.0;
  std::size_t n = 0, used = 0;
  for (const double t : {1.5, 4.0}) {
    const cv::Mat a = noisy.render(t, 7).clone();
    const cv::Mat b = clean.render(t, 7);
    for (int r = 0; r < a.rows; ++r)
      for (int c = 0; c < a.cols; ++c) {
        const double noisy_dn = a.at<std::uint8_t>(r, c);
        const double clean_dn = b.at<std::uint8_t>(r, c);
        sum += noisy_dn;
        ++n;
        // Pixels near 0 or 255 are clipped: their noise is not the model's.
        if (clean_dn < 20.0 || clean_dn > 235.0) continue;
        residual_sq += (noisy_dn - clean_dn) * (noisy_dn - clean_dn);
        // Var = gain^2 (electrons + read^2) + the two roundings (1/12 each).
        predicted_sq += gain * clean_dn + gain * gain * read * read + 1.0 / 6.0;
        ++used;
      }
  }
  ImageStats s;
  s.mean = sum / static_cast<double>(n);
  s.noise_std = std::sqrt(residual_sq / static_cast<double>(used));
  s.predicted_std = std::sqrt(predicted_sq / static_cast<double>(used));
  return s;
}

TEST(Presets, BrightnessAndNoiseAreWhatEachPresetPromises) {
  std::map<std::string, ImageStats> stats;
  for (const auto& preset : presetNames()) {
    stats[preset] = measure(preset);
    const ImageStats& s = stats[preset];
    std::cout << fmt::format("{:10s} mean {:6.1f} DN  noise {:5.2f} DN (model {:5.2f})  SNR {:5.1f}\n", preset, s.mean,
                             s.noise_std, s.predicted_std, s.mean / s.noise_std);
    // The model's noise std within 8 %: the measured std over ~1e6 pixels has a sampling error
    // < 0.2 %; the rest covers the linearisation of clipping at the full well and 255.
    EXPECT_NEAR(s.noise_std, s.predicted_std, 0.08 * s.predicted_std) << preset;
  }
  const double normal = stats["normal"].mean;
  EXPECT_GT(normal, 60.0);
  EXPECT_LT(normal, 130.0);
  for (const std::string bright : {"blur", "fast"}) {
    EXPECT_GT(stats[bright].mean, 60.0) << bright;
    EXPECT_LT(stats[bright].mean, 130.0) << bright;
  }
  // Same electrons as normal at the same instants: within 5 % (blur averages over a longer
  // window, which changes the mean only through clipping).
  EXPECT_NEAR(stats["blur"].mean, normal, 0.05 * normal);
  for (const std::string dark : {"dark", "dark_blur"}) {
    const double ratio = stats[dark].mean / normal;
    EXPECT_GT(ratio, 0.36) << dark;
    EXPECT_LT(ratio, 0.44) << dark;
    const double snr = stats[dark].mean / stats[dark].noise_std;
    const double normal_snr = normal / stats["normal"].noise_std;
    EXPECT_LT(snr, 0.5 * normal_snr) << dark;
  }
}

/// A camera gliding at `speed` m/s along a wall 2 m away that carries one vertical step edge.
struct EdgeRig {
  std::unique_ptr<BodyMotion> motion;
  Scene scene;
  TextureLibrary textures;
  double depth = 0.0;
};

EdgeRig makeEdgeRig(double speed, const CameraCalibration& camera) {
  EdgeRig rig;
  cv::Mat step(256, 256, CV_32F);
  for (int y = 0; y < 256; ++y)
    for (int x = 0; x < 256; ++x) step.at<float>(y, x) = x < 128 ? 0.1f : 0.5f;  // 40 and 200 DN at normal: no clipping
  rig.textures.add(step, "step", TextureKind::kProcedural);
  SceneBox room;
  room.interior = true;
  room.half_extent = Eigen::Vector3d(10.0, 2.0, 3.0);
  for (auto& f : room.faces) {
    f.texture = 0;
    f.metres_per_repeat = 4.0f;
    f.swap_uv = true;  // on the +y wall, u then runs along x: the edges are vertical, at x = 0 + 4k
  }
  rig.scene.boxes.push_back(room);
  // Camera axes: x right = world +x, y down = world -z, z forward = world +y (towards the wall).
  Eigen::Matrix3d R_wc;
  R_wc.col(0) = Eigen::Vector3d::UnitX();
  R_wc.col(1) = -Eigen::Vector3d::UnitZ();
  R_wc.col(2) = Eigen::Vector3d::UnitY();
  const Eigen::Matrix3d R_wb = R_wc * camera.T_B_S.linear().transpose();
  const Eigen::Vector3d camera_offset = R_wb * camera.T_B_S.translation();
  Trajectory line;
  for (int k = 0; k <= 800; ++k) {
    StampedPose pose;
    pose.t = static_cast<TimestampNs>(k) * 5'000'000;
    // The camera centre passes x = 0 (in front of the edge) at t = 2 s.
    pose.p = Eigen::Vector3d(speed * (k * 0.005 - 2.0), 0.0, 0.0) - camera_offset;
    pose.q = Eigen::Quaterniond(R_wb);
    line.push_back(pose);
  }
  rig.motion = std::make_unique<BodyMotion>(BodyMotion::fitTrajectory(line, 0.0, 4.0, 1.0, 0.1));
  rig.depth = 2.0;
  return rig;
}

/// Mean over central rows of the variance of the edge's line-spread function (px^2).
double edgeSpreadVariance(const cv::Mat& image) {
  double total = 0.0;
  int rows = 0;
  for (int r = image.rows / 2 - 40; r < image.rows / 2 + 40; ++r) {
    const auto* row = image.ptr<std::uint8_t>(r);
    // The edge: the largest rise over 9 px in the central half of the row.
    int edge = 0, best = -1;
    for (int c = image.cols / 4; c < 3 * image.cols / 4; ++c) {
      const int rise = std::abs(int(row[c + 4]) - int(row[c - 4]));
      if (rise > best) {
        best = rise;
        edge = c;
      }
    }
    double sw = 0.0, s1 = 0.0, s2 = 0.0;
    for (int c = edge - 30; c < edge + 30; ++c) {
      const double d = std::abs(double(row[c + 1]) - double(row[c]));
      const double x = c + 0.5;
      sw += d;
      s1 += d * x;
      s2 += d * x * x;
    }
    const double mean = s1 / sw;
    total += s2 / sw - mean * mean;
    ++rows;
  }
  return total / rows;
}

TEST(Presets, MotionBlurExtentIsTheImageMotionDuringTheExposure) {
  const double speed = 2.0;  // m/s, so blur's 20 ms exposure smears the edge over ~9 px
  for (const auto& preset : presetNames()) {
    SimConfig config = presetConfig(preset);
    config.imaging.noise = false;
    const double playback = config.motion.speed;  // fast: the same path at 2x
    // The central 96 rows of the EuRoC camera: blur does not depend on the image height, and
    // the crop makes the test five times faster.
    CameraCalibration camera = config.rig.cam0;
    camera.height = 96;
    camera.intrinsics[3] -= 192.0;
    EdgeRig moving = makeEdgeRig(speed * playback, camera);
    EdgeRig still = makeEdgeRig(0.0, camera);
    FrameRenderer blurred(camera, 0, *moving.motion, moving.scene, moving.textures, config.imaging, 1, 2);
    FrameRenderer sharp(camera, 0, *still.motion, still.scene, still.textures, config.imaging, 1, 2);
    // Variances add under convolution: the motion's box of length L adds L^2/12, or, sampled
    // by N sub-frames, L^2 (1 - 1/N^2) / 12. Averaged over 80 rows x 4 frames, the per-pixel
    // jitter phases decorrelate a pixel's few jitter offsets from its sub-frame times.
    double added = 0.0;
    int subframes = 0;
    constexpr int kFrames = 4;
    for (std::uint64_t frame = 0; frame < kFrames; ++frame) {
      const cv::Mat a = blurred.render(2.0, frame).clone();
      subframes = blurred.lastSubframes();
      added += (edgeSpreadVariance(a) - edgeSpreadVariance(sharp.render(2.0, frame))) / kFrames;
    }
    const double n = subframes;
    const double measured_extent = std::sqrt(std::max(0.0, 12.0 * added / (1.0 - 1.0 / (n * n))));
    const double expected_extent = camera.intrinsics[0] * speed * playback * config.imaging.exposure_s / moving.depth;
    std::cout << fmt::format("{:10s} blur extent {:5.2f} px (expected {:5.2f}, {} sub-frames)\n", preset,
                             measured_extent, expected_extent, subframes);
    EXPECT_NEAR(measured_extent, expected_extent, 0.1 * expected_extent + 0.3) << preset;
    // Enough sub-frames that consecutive ones are at most max_subframe_motion_px apart.
    EXPECT_GE(n * config.imaging.max_subframe_motion_px, std::min(expected_extent, 1.0 * config.imaging.max_subframes));
  }
}

}  // namespace
}  // namespace supervins::sim

namespace supervins::sim {
namespace {

/// Sub-pixel column of the step edge in row r (centroid of the row's gradient around its peak).
double edgeColumn(const cv::Mat& image, int r) {
  const auto* row = image.ptr<std::uint8_t>(r);
  int edge = 0, best = -1;
  for (int c = image.cols / 8; c < 7 * image.cols / 8; ++c) {
    const int rise = std::abs(int(row[c + 3]) - int(row[c - 3]));
    if (rise > best) {
      best = rise;
      edge = c;
    }
  }
  double sw = 0.0, s1 = 0.0;
  for (int c = edge - 20; c < edge + 20; ++c) {
    const double d = std::abs(double(row[c + 1]) - double(row[c]));
    sw += d;
    s1 += d * (c + 0.5);
  }
  return s1 / sw;
}

TEST(Presets, RollingShutterSlantsAnEdgeByTheImageMotionDuringTheReadout) {
  // Gliding at 2 m/s past the wall 2 m away: the image moves f v / Z = 458 px/s; a 20 ms readout
  // puts the bottom rows 9.2 px further along than the top rows. A global shutter keeps the edge
  // vertical.
  const double speed = 2.0, readout = 0.02;
  SimConfig config = presetConfig("normal");
  config.imaging.noise = false;
  const CameraCalibration& camera = config.rig.cam0;
  EdgeRig rig = makeEdgeRig(speed, camera);
  ImagingConfig rolling = config.imaging;
  rolling.rolling_shutter_readout_s = readout;
  FrameRenderer global_shutter(camera, 0, *rig.motion, rig.scene, rig.textures, config.imaging, 1, 2);
  FrameRenderer rolling_shutter(camera, 0, *rig.motion, rig.scene, rig.textures, rolling, 1, 2);
  const cv::Mat g = global_shutter.render(2.0, 0).clone();
  const cv::Mat r = rolling_shutter.render(2.0, 0).clone();
  // Rows 48 and 432 (radtan bends the edge little near the image centre column; compare the
  // slant with the global shutter's, which holds the distortion's bend alone).
  const int top = 48, bottom = 432;
  const double bend = edgeColumn(g, bottom) - edgeColumn(g, top);
  const double slant = edgeColumn(r, bottom) - edgeColumn(r, top) - bend;
  // The camera moves +x, so the scene moves -x in the image: later rows see the edge further left.
  const double expected = -camera.intrinsics[0] * speed / rig.depth * readout * (bottom - top) / camera.height;
  std::cout << fmt::format("rolling shutter: slant {:.2f} px between rows {} and {} (expected {:.2f}), bend {:.2f}\n",
                           slant, top, bottom, expected, bend);
  // Rows are timed per band of 16: +-0.5 band of the 480-row readout is +-0.3 px here.
  EXPECT_NEAR(slant, expected, 0.1 * std::abs(expected) + 0.4);
  // The stamp is mid-readout: the image centre row sees the edge where the global shutter does.
  EXPECT_NEAR(edgeColumn(r, 240), edgeColumn(g, 240), 0.4);
}

}  // namespace
}  // namespace supervins::sim
