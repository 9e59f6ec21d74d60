// `supervins demo-trajectories`: writes a ground-truth path and a drifting, noisy estimate of
// it (TUM files), so that `supervins eval` can be shown end to end without a dataset.

#include <filesystem>

#include <fmt/format.h>

#include "commands/commands.h"
#include "commands/option_checks.h"
#include "supervins/eval/synthetic_drift.h"
#include "supervins/io/trajectory_io.h"

namespace supervins::app {

void registerDemoTrajectoryCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("demo-trajectories", "Write a ground-truth path and a drifting estimate of it (TUM)");
  auto out = std::make_shared<std::string>();
  auto options = std::make_shared<eval::SyntheticDriftOptions>();
  cmd->add_option("--out", *out, "Output folder (gets groundtruth.tum and estimate.tum)")
      ->required()
      ->check(writableOutputFolder());
  cmd->add_option("--duration", options->duration_s, "Length [s]")
      ->check(CLI::Range(1.0, 36000.0))
      ->capture_default_str();
  cmd->add_option("--seed", options->seed, "Random seed")->capture_default_str();
  cmd->callback([out, options] {
    const auto trajectories = eval::makeSyntheticDrift(*options);
    const std::filesystem::path folder(*out);
    writeTum(folder / "groundtruth.tum", trajectories.ground_truth);
    writeTum(folder / "estimate.tum", trajectories.estimate);
    fmt::print("wrote {} poses to {} and {}\n", trajectories.ground_truth.size(), (folder / "groundtruth.tum").string(),
               (folder / "estimate.tum").string());
  });
}

}  // namespace supervins::app
