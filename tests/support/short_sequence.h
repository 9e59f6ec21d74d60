#pragma once
// A short simulated stereo + IMU flight for command-line tests (header-only: a test that includes
// it links supervins::sim).

#include <filesystem>
#include <string>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "supervins/sim/sim_config.h"
#include "support/test_support.h"

namespace supervins::test {

/// The `rig:` block of a sim config for EuRoC's cameras at half resolution (376 x 240, EuRoC's
/// intrinsics halved).
inline std::string halfResolutionRig() {
  auto camera = [](const CameraCalibration& c) {
    return fmt::format("{{resolution: [376, 240], intrinsics: [{}, {}, {}, {}]}}", c.intrinsics[0] / 2,
                       c.intrinsics[1] / 2, (c.intrinsics[2] + 0.5) / 2 - 0.5, (c.intrinsics[3] + 0.5) / 2 - 0.5);
  };
  return fmt::format("rig:\n  cam0: {}\n  cam1: {}\n", camera(sim::RigConfig::eurocCam0()),
                     camera(sim::RigConfig::eurocCam1()));
}

/// `supervins sim` of the default motion at half EuRoC resolution (376 x 240, EuRoC's intrinsics
/// halved), `seconds` long, with `extra_options` (e.g. "--depth"), into scratchDir(name)/seq;
/// returns that folder. Stereo + IMU initialises in its first half second and a run of it takes
/// seconds. A failing generation is a test failure (the output is shown).
inline std::filesystem::path halfResolutionSequence(const std::string& name, double seconds,
                                                    const std::string& extra_options = "") {
  const std::filesystem::path dir = scratchDir(name);
  writeText(dir / "sim.yaml", "preset: normal\n" + halfResolutionRig());
  const auto r = runCommand(fmt::format("{} sim --config {} --duration {} {} --out {}", supervinsBinary().string(),
                                        (dir / "sim.yaml").string(), seconds, extra_options, (dir / "seq").string()));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  return dir / "seq";
}

}  // namespace supervins::test
