#pragma once
// Each subcommand of `supervins` lives in its own file and registers itself here. A command's
// callback throws on failure; main() turns the exception into one line and an exit code.

#include <stdexcept>
#include <string>

#include <CLI/CLI.hpp>

namespace supervins::app {

/// Exit code of a run that finished and wrote its outputs, but whose result must not be
/// trusted (it ended lost, was lost too long, or never initialised).
constexpr int kExitUnreliableRun = 3;

/// Thrown by a command after its outputs are written, when they must not be trusted; main()
/// prints the reason and exits with kExitUnreliableRun.
class UnreliableRun : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

void registerDatasetInfoCommand(CLI::App& app);
void registerFeaturesCommand(CLI::App& app);
void registerRunCommand(CLI::App& app);
void registerEvalCommand(CLI::App& app);
void registerDemoTrajectoryCommand(CLI::App& app);
void registerVocabCommand(CLI::App& app);
void registerSimCommand(CLI::App& app);
void registerSweepCommand(CLI::App& app);
void registerAddImuCommand(CLI::App& app);
void registerPairRulerCommand(CLI::App& app);

}  // namespace supervins::app
