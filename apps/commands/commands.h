#pragma once
// Each subcommand of `supervins` lives in its own file and registers itself here. A command's
// callback throws on failure; main() turns the exception into one line and an exit code.

#include <CLI/CLI.hpp>

namespace supervins::app {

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
