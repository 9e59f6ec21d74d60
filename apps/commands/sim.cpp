// `supervins sim (--preset NAME | --config FILE) --out DIR [--trajectory FILE] [--seed N]
// [--duration S]`: simulates a stereo camera + IMU sequence with exact ground truth and writes
// it as an EuRoC/ASL folder. `--suite FILE` generates every sequence of a suite into
// OUT/<name>/ (skipping those already generated with the same configuration). See
// docs/simulator.md.

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <spdlog/spdlog.h>

#include "commands/commands.h"
#include "commands/option_checks.h"
#include "supervins/common/error.h"
#include "supervins/sim/simulator.h"

namespace supervins::app {

namespace {

std::string clock(double seconds) {
  const auto s = static_cast<long>(std::max(0.0, seconds) + 0.5);
  return fmt::format("{}:{:02}", s / 60, s % 60);
}

}  // namespace

void registerSimCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("sim",
                                 "Simulate a stereo camera + IMU sequence (EuRoC/ASL format) with exact ground "
                                 "truth under chosen light, blur and speed");
  struct Options {
    std::string preset;
    std::string config;
    std::string out;
    std::string trajectory;
    std::uint64_t seed = 0;
    double duration = 0.0;
    std::string suite;
    std::vector<std::string> only;
    int threads = 0;
    bool overwrite = false;
    bool depth = false;
  };
  auto o = std::make_shared<Options>();
  auto* preset = cmd->add_option("--preset", o->preset,
                                 fmt::format("Start from a preset: {}", fmt::join(sim::allPresetNames(), ", ")));
  auto* config = cmd->add_option("--config", o->config, "YAML configuration (it may name a preset and override keys)");
  auto* suite = cmd->add_option("--suite", o->suite,
                                "Generate every sequence of a suite (bench/suites/sim.yaml) into OUT/<name>/");
  cmd->add_option("--only", o->only, "With --suite: only these sequences (repeatable)");
  preset->excludes(config);
  suite->excludes(preset);
  suite->excludes(config);
  cmd->add_option("--out", o->out, "Output folder (mav0/ is written inside)")
      ->required()
      ->check(writableOutputFolder());
  auto* trajectory = cmd->add_option("--trajectory", o->trajectory,
                                     "Trajectory to fly (TUM, EuRoC CSV or KITTI) instead of the config's");
  auto* seed = cmd->add_option("--seed", o->seed, "Seed of the scene layout and the noise");
  auto* duration = cmd->add_option("--duration", o->duration, "Seconds to simulate")->check(CLI::PositiveNumber);
  auto* threads = cmd->add_option("--threads", o->threads, "Worker threads (default 2)")->check(CLI::Range(1, 256));
  cmd->add_flag("--overwrite", o->overwrite, "Replace an existing mav0/ in the output folder");
  cmd->add_flag("--depth", o->depth,
                "Also write ground-truth depth and camera poses per image (camN/depth/, docs/simulator.md)");
  trajectory->excludes(suite);
  cmd->callback([o, preset, config, suite, trajectory, seed, duration, threads] {
    if (preset->count() == 0 && config->count() == 0 && suite->count() == 0)
      throw CLI::RequiredError("--preset, --config or --suite");
    auto apply_overrides = [&](sim::SimConfig& c) {
      if (seed->count() > 0) c.seed = o->seed;
      if (duration->count() > 0) c.duration_s = o->duration;
      if (threads->count() > 0) c.threads = o->threads;
    };

    auto last_report = std::chrono::steady_clock::now();
    const auto progress = [&last_report](const sim::SimProgress& p) {
      const auto now = std::chrono::steady_clock::now();
      if (p.frames_done != p.frames_total && now - last_report < std::chrono::seconds(2)) return;
      last_report = now;
      const double rate = static_cast<double>(p.frames_done) / std::max(p.elapsed_s, 1e-9);
      const double left = static_cast<double>(p.frames_total - p.frames_done) / std::max(rate, 1e-9);
      spdlog::info("sim: frame {}/{} ({:.0f} %), {:.2f} frames/s, {} left, {:.1f} sub-frames per image", p.frames_done,
                   p.frames_total, 100.0 * static_cast<double>(p.frames_done) / static_cast<double>(p.frames_total),
                   rate, clock(left), p.mean_subframes);
    };
    auto run = [&](const sim::SimConfig& c, const std::string& source, const std::filesystem::path& out,
                   bool overwrite) {
      sim::SimOutputOptions options;
      options.overwrite = overwrite;
      options.depth = o->depth;
      const sim::SimSummary s = sim::simulateSequence(c, source, out, options, progress);
      spdlog::info("sim: wrote {} {} frames and {} IMU samples to {} in {} ({:.1f} s, {:.2f} sub-frames per image)",
                   s.frames, c.rig.stereo ? "stereo" : "mono", s.imu_samples, out.string(), clock(s.elapsed_s),
                   s.elapsed_s, s.mean_subframes);
    };

    if (suite->count() > 0) {
      const auto sequences = sim::loadSimSuite(o->suite);
      for (const auto& name : o->only) {
        const bool known =
            std::any_of(sequences.begin(), sequences.end(), [&](const auto& q) { return q.name == name; });
        if (!known) throw ConfigError(o->suite, "--only", fmt::format("the suite has no sequence '{}'", name));
      }
      for (const auto& sequence : sequences) {
        if (!o->only.empty() && std::find(o->only.begin(), o->only.end(), sequence.name) == o->only.end()) continue;
        sim::SimConfig c = sequence.config;
        apply_overrides(c);
        const std::filesystem::path out = std::filesystem::path(o->out) / sequence.name;
        // Up to date when a finished run (its lists are written last) saved the same config.
        std::ifstream saved(out / "sim_config.yaml");
        std::stringstream text;
        text << saved.rdbuf();
        std::error_code ec;
        if (!o->overwrite && text.str() == sim::simConfigToYaml(c) &&
            std::filesystem::is_regular_file(out / "mav0" / "cam0" / "data.csv", ec) &&
            (!o->depth || std::filesystem::is_regular_file(out / "mav0" / "cam0" / "depth" / "data.csv", ec))) {
          spdlog::info("sim: {} is up to date", sequence.name);
          continue;
        }
        spdlog::info("sim: generating {} ({} preset, {} s)", sequence.name, c.preset, c.duration_s);
        run(c, fmt::format("{} ({})", o->suite, sequence.name), out, true);
      }
      return;
    }
    sim::SimConfig c = config->count() > 0 ? sim::loadSimConfig(o->config) : sim::presetConfig(o->preset);
    const std::string source = config->count() > 0 ? o->config : fmt::format("preset {}", o->preset);
    if (trajectory->count() > 0) c.motion.trajectory = std::filesystem::absolute(o->trajectory).string();
    apply_overrides(c);
    run(c, source, o->out, o->overwrite);
  });
}

}  // namespace supervins::app
