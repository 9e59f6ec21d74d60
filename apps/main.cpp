// `supervins`: the project's single command. Exit codes: 0 success, 1 bad input or a failed
// run (the message names the file/line/key), 2 a wrong command line, 3 a run that finished and
// wrote its outputs but whose result must not be trusted (ended lost, lost too long, never
// initialised; `run --max-lost-share`).

#include <cstdio>
#include <exception>

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include "commands/commands.h"
#include "supervins/common/build_info.h"
#include "supervins/common/retain_freed_memory.h"

int main(int argc, char** argv) {
  // Per-frame buffers freed by OpenCV and the networks stay mapped for the next frame.
  // (An AddressSanitizer build has ASan's allocator, which ignores mallopt: nothing to warn of.)
  if (!supervins::retainFreedMemory() && supervins::cLibraryAllocator())
    spdlog::warn("mallopt rejected the memory settings; freed memory goes back to the kernel");
  CLI::App app{"SuperVINS in C++: visual-inertial odometry and SLAM for hard imaging conditions"};
  app.name("supervins");
  app.require_subcommand(1);
  app.set_version_flag("--version", fmt::format("supervins 0.1.0 (commit {})", supervins::buildInfo().git_describe));
  std::string log_level = "info";
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error or off")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "off"}));
  app.parse_complete_callback([&] { spdlog::set_level(spdlog::level::from_str(log_level)); });

  supervins::app::registerDatasetInfoCommand(app);
  supervins::app::registerFeaturesCommand(app);
  supervins::app::registerRunCommand(app);
  supervins::app::registerEvalCommand(app);
  supervins::app::registerDemoTrajectoryCommand(app);
  supervins::app::registerVocabCommand(app);
  supervins::app::registerSimCommand(app);
  supervins::app::registerSweepCommand(app);
  supervins::app::registerAddImuCommand(app);
  supervins::app::registerPairRulerCommand(app);
  supervins::app::registerConvertCommand(app);

  spdlog::set_pattern("[%l] %v");
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    fmt::print(stderr, "supervins: {} (see supervins --help)\n", e.what());
    return 2;
  } catch (const supervins::app::UnreliableRun& e) {
    fmt::print(stderr, "supervins: unreliable result: {}\n", e.what());
    return supervins::app::kExitUnreliableRun;
  } catch (const std::exception& e) {
    fmt::print(stderr, "supervins: error: {}\n", e.what());
    return 1;
  }
  return 0;
}
