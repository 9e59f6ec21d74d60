#pragma once
// A semi-real sequence: a real EuRoC/ASL folder that has camera images and ground truth but no
// IMU (../shared/data/real/euroc_MH05_clip_10s) gets an imu0/ synthesised from its ground truth
// by the simulator's IMU model (BodyMotion::fitTrajectory + synthesizeImu, EuRoC noise), so that
// `supervins run` can run monocular + IMU on real images. The output says everywhere that the IMU
// is synthetic: imu0/sensor.yaml's comment, SYNTHETIC_IMU.md in the output folder, and the
// summary the command prints.

#include <cstdint>
#include <filesystem>
#include <string>

#include "supervins/common/time.h"
#include "supervins/sim/imu_synthesizer.h"

namespace supervins::sim {

struct SemiRealOptions {
  ImuNoiseConfig noise;         ///< EuRoC's ADIS16448 densities; enabled = false: exact IMU
  double rate_hz = 200.0;       ///< EuRoC's imu0 rate
  double gravity = 9.81007;     ///< m/s^2 (the g_norm of config/euroc_*.yaml)
  std::uint64_t seed = 1;       ///< noise and initial biases
  double knot_spacing_s = 0.1;  ///< of the motion splines fitted to the ground truth (as `sim`)
  double lead_s = 0.5;          ///< IMU before the first and after the last image
  bool overwrite = false;       ///< replace an existing DST/mav0
};

struct SemiRealSummary {
  std::size_t frames = 0;
  std::size_t imu_samples = 0;
  TimestampNs imu_start = 0;
  TimestampNs imu_end = 0;
  std::size_t images_linked = 0;  ///< hard links to the source images
  std::size_t images_copied = 0;  ///< copies (where a hard link is not possible)
  /// How far the fitted splines (what the synthetic IMU measures) are from the ground truth, at
  /// the ground-truth stamps inside the IMU span.
  double fit_rms_position_m = 0.0;
  double fit_max_position_m = 0.0;
  double fit_rms_rotation_deg = 0.0;
  double fit_max_rotation_deg = 0.0;
};

/// Writes `out`/mav0 with `source`'s cam0 (images hard-linked, else copied; data.csv;
/// sensor.yaml), its ground truth (copied as is), a synthetic imu0/ (data.csv + sensor.yaml) at
/// rate_hz from lead_s before the first image to lead_s after the last, and `out`/SYNTHETIC_IMU.md.
/// Throws InputError naming the file when the source has no ground truth or ground truth that
/// does not cover the IMU span, or when `out` would overwrite the source.
SemiRealSummary addSyntheticImu(const std::filesystem::path& source, const std::filesystem::path& out,
                                const SemiRealOptions& options);

}  // namespace supervins::sim
