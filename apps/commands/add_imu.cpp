// `supervins add-imu --dataset SRC --out DST [--seed N] [--no-noise]`: a semi-real sequence. SRC
// is a real EuRoC/ASL folder with cam0 and ground truth but no IMU; DST/mav0 gets SRC's cam0 and
// ground truth plus an imu0/ synthesised from the ground truth by the simulator's IMU model with
// EuRoC noise, so that `supervins run --mono` runs on real images. The IMU is marked synthetic in
// imu0/sensor.yaml, DST/SYNTHETIC_IMU.md and the line printed.

#include <fmt/format.h>

#include "commands/commands.h"
#include "commands/option_checks.h"
#include "supervins/common/time.h"
#include "supervins/sim/semi_real.h"

namespace supervins::app {

void registerAddImuCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "add-imu",
      "Add a SYNTHETIC imu0 (from the ground truth, simulator IMU model, EuRoC noise) to a real EuRoC folder that has "
      "cam0 and ground truth but no IMU");
  struct Options {
    std::string dataset;
    std::string out;
    sim::SemiRealOptions semi;
    bool no_noise = false;
  };
  auto o = std::make_shared<Options>();
  cmd->add_option("--dataset", o->dataset, "Source folder holding mav0/ (cam0 + state_groundtruth_estimate0)")
      ->required()
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--out", o->out, "Output folder (mav0/ and SYNTHETIC_IMU.md are written inside)")
      ->required()
      ->check(writableOutputFolder());
  cmd->add_option("--seed", o->semi.seed, "Seed of the IMU noise and initial biases")->capture_default_str();
  cmd->add_option("--rate", o->semi.rate_hz, "IMU rate [Hz]")->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--knot-spacing", o->semi.knot_spacing_s,
                  "Knot spacing of the splines fitted to the ground truth [s]")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--lead", o->semi.lead_s, "IMU before the first and after the last image [s]")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_flag("--no-noise", o->no_noise, "Exact IMU: no white noise, no biases");
  cmd->add_flag("--overwrite", o->semi.overwrite, "Replace an existing mav0/ in the output folder");
  cmd->callback([o] {
    o->semi.noise.enabled = !o->no_noise;
    const sim::SemiRealSummary s = sim::addSyntheticImu(o->dataset, o->out, o->semi);
    fmt::print(
        "add-imu: wrote {}: {} real cam0 frames ({} hard-linked, {} copied) + SYNTHETIC imu0 ({} samples at {} Hz, {} "
        "to {} s, {}) from the ground truth; the splines it measures are within {:.4f} m / {:.4f} deg RMS of the "
        "ground truth\n",
        o->out, s.frames, s.images_linked, s.images_copied, s.imu_samples, o->semi.rate_hz, formatSeconds(s.imu_start),
        formatSeconds(s.imu_end),
        o->semi.noise.enabled ? fmt::format("EuRoC noise, seed {}", o->semi.seed) : std::string("noise-free"),
        s.fit_rms_position_m, s.fit_rms_rotation_deg);
  });
}

}  // namespace supervins::app
