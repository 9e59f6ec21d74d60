// `supervins run` end to end: the command line, bad input, and a real run on the 95-frame
// EuRoC V1_01 clip evaluated against its ground truth.

#include <gtest/gtest.h>

#include <fstream>
#include <regex>

#include "supervins/eval/trajectory_evaluation.h"
#include "supervins/io/trajectory_io.h"
#include "support/test_support.h"

namespace supervins {
namespace {

namespace fs = std::filesystem;

constexpr const char* kClip = "data/real/kimera_micro_euroc_V1_01";
constexpr const char* kClipGroundTruth = "data/real/openvins_euroc_groundtruth/V1_01_easy.csv";

std::string supervins() {
  return test::supervinsBinary().string();
}
std::string shippedConfig(const std::string& name) {
  return (test::sourceDir() / "config" / name).string();
}

TEST(RunCommand, HelpListsTheOptions) {
  const auto r = test::runCommand(supervins() + " run --help");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  for (const char* option : {"--dataset", "--config", "--out", "--frontend", "--mono", "--stereo", "--deterministic"})
    EXPECT_NE(r.output.find(option), std::string::npos) << option;
}

TEST(RunCommand, BadArgumentsExitWithTwo) {
  const auto dir = test::scratchDir("args");
  const std::string config = shippedConfig("euroc_stereo_imu.yaml");
  const std::string out = (dir / "t.tum").string();
  const std::string existing = dir.string();  // any existing folder passes the path check
  for (const std::string& args :
       {std::string(" run --config ") + config + " --out " + out,  // no --dataset
        " run --dataset " + existing + " --config " + config,      // no --out
        " run --dataset " + existing + " --config " + config + " --out " + out + " --mono --stereo",
        " run --dataset " + existing + " --config " + config + " --out " + out + " --frontend orb",
        " run --dataset " + existing + "/absent --config " + config + " --out " + out,
        " run --dataset " + existing + " --config " + existing + "/absent.yaml --out " + out,
        " run --dataset " + existing + " --config " + config + " --out " + out + " --max-frames -3"}) {
    SCOPED_TRACE(args);
    const auto r = test::runCommand(supervins() + args);
    EXPECT_EQ(r.exit_code, 2) << r.output;
  }
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST(RunCommand, UnwritableOutputsExitWithTwoBeforeTheRun) {
  // Each used to be found only after the whole run ("cannot move the written file into place:
  // Success" for a folder).
  const auto dir = test::scratchDir("unwritable");
  test::writeText(dir / "a_file", "x");
  const std::string base = supervins() + " run --dataset " + dir.string() + " --config " +
                           shippedConfig("euroc_stereo_imu.yaml");  // the dataset is not even read
  const std::string out = " --out " + (dir / "t.tum").string();
  fs::create_directories(dir / "taken.loops.csv");
  struct Case {
    std::string args;
    std::string names;  // the option and the path
  };
  std::vector<Case> cases = {
      {" --out " + dir.string(), "--out: " + dir.string() + ": is a folder"},
      {" --out " + (dir / "a_file" / "t.tum").string(), "--out: " + (dir / "a_file" / "t.tum").string()},
      {out + " --stats " + (dir / "a_file" / "s.json").string(), "--stats"},
      {out + " --out-loop " + dir.string(), "--out-loop"},
      {out + " --loop-events " + dir.string(), "--loop-events"},
      {out + " --save-map " + (dir / "a_file" / "m.map").string(), "--save-map"},
      // The events file --out-loop implies (its name with .loops.csv) is a folder.
      {out + " --out-loop " + (dir / "taken.tum").string(), "--out-loop: " + (dir / "taken.loops.csv").string()},
  };
  if (fs::is_directory("/sys")) cases.push_back({" --out /sys/t.tum", "cannot create files in folder /sys"});
  for (const Case& c : cases) {
    SCOPED_TRACE(c.args);
    const auto r = test::runCommand(base + c.args);
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_NE(r.output.find(c.names), std::string::npos) << r.output;
  }
  EXPECT_FALSE(fs::exists(dir / "t.tum"));
}

TEST(RunCommand, ABadConfigExitsWithOneNamingTheKey) {
  SUPERVINS_REQUIRE_SHARED(clip, kClip);
  const auto dir = test::scratchDir("bad_config");
  // The shipped stereo config without max_cnt (its calibration files next to it).
  std::string text = test::readText(shippedConfig("euroc_stereo_imu.yaml"));
  text = std::regex_replace(text, std::regex("\\nmax_cnt:[^\\n]*"), "");
  for (const char* f : {"euroc_cam0_pinhole.yaml", "euroc_cam1_pinhole.yaml"})
    std::filesystem::copy_file(test::sourceDir() / "config" / f, dir / f);
  test::writeText(dir / "config.yaml", text);
  const std::string out = (dir / "t.tum").string();
  const auto r = test::runCommand(supervins() + " run --dataset " + clip.string() + " --config " +
                                  (dir / "config.yaml").string() + " --out " + out);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("'max_cnt'"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST(RunCommand, StereoImuRunsTheRealV101ClipToTheEnd) {
  SUPERVINS_REQUIRE_SHARED(clip, kClip);
  SUPERVINS_REQUIRE_SHARED(gt_file, kClipGroundTruth);
  const auto dir = test::scratchDir("v101");
  const auto run = test::runCommand(supervins() + " run --dataset " + clip.string() + " --config " +
                                    shippedConfig("euroc_stereo_imu.yaml") + " --progress 0 --deterministic --out " +
                                    (dir / "a.tum").string() + " --stats " + (dir / "a.json").string());
  ASSERT_EQ(run.exit_code, 0) << run.output;
  // It says what it did: the summary and the per-stage table.
  for (const char* line : {"frames tracked", "initialised", "front end", "optimisation", "marginalisation", "p95 ms"})
    EXPECT_NE(run.output.find(line), std::string::npos) << line << "\n" << run.output;

  const Trajectory estimate = readTum(dir / "a.tum");
  // Stereo + IMU initialises within the first second (10 of 95 frames)...
  ASSERT_GE(estimate.size(), 85U) << run.output;
  // ... and follows the ground truth. The MAV barely moves in these 4.7 s (1.7 cm of path), so
  // any error beyond a few centimetres is drift or a wrong initialisation.
  eval::EvaluationOptions options;
  options.alignment = eval::AlignmentKind::kSe3;
  const auto result = eval::evaluateTrajectory(readEurocTrajectory(gt_file), estimate, options);
  EXPECT_LT(result.ate_translation.rmse, 0.05) << run.output;
  // A hover within 0.4 mm fixes no rotation: the evaluation must say that the rotation ATE after
  // aligning this real estimate is arbitrary, for the 4-DoF alignment too.
  EXPECT_TRUE(result.alignment_rotation_undetermined) << result.alignment_rotation_uncertainty_deg << " deg";
  options.alignment = eval::AlignmentKind::kPositionYaw;
  const auto posyaw = eval::evaluateTrajectory(readEurocTrajectory(gt_file), estimate, options);
  EXPECT_TRUE(posyaw.alignment_rotation_undetermined) << posyaw.alignment_rotation_uncertainty_deg << " deg";
}

TEST(RunCommand, DeterministicRunsGiveTheSameTrajectory) {
  SUPERVINS_REQUIRE_SHARED(clip, kClip);
  const auto dir = test::scratchDir("deterministic");
  const std::string base = supervins() + " run --dataset " + clip.string() + " --config " +
                           shippedConfig("euroc_stereo_imu.yaml") + " --progress 0 --deterministic --max-frames 30";
  const auto a = test::runCommand(base + " --out " + (dir / "a.tum").string());
  ASSERT_EQ(a.exit_code, 0) << a.output;
  const auto b = test::runCommand(base + " --out " + (dir / "b.tum").string());
  ASSERT_EQ(b.exit_code, 0) << b.output;
  ASSERT_GE(readTum(dir / "a.tum").size(), 15U) << a.output;
  // To the last digit. (Compared as a flag: printing two trajectories would bury the message.)
  EXPECT_TRUE(test::readText(dir / "a.tum") == test::readText(dir / "b.tum")) << "a.tum and b.tum differ";
}

TEST(RunCommand, ThreadedModeProcessesEveryFrame) {
  SUPERVINS_REQUIRE_SHARED(clip, kClip);
  const auto dir = test::scratchDir("threaded");
  const auto r = test::runCommand(supervins() + " run --dataset " + clip.string() + " --config " +
                                  shippedConfig("euroc_stereo_imu.yaml") + " --progress 0 --out " +
                                  (dir / "t.tum").string() + " --stats " + (dir / "s.json").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string stats = test::readText(dir / "s.json");
  // All 95 frames went through both threads (the queue drops nothing).
  EXPECT_NE(stats.find("\"frames_tracked\": 95"), std::string::npos) << stats;
  EXPECT_NE(stats.find("\"frames_estimated\": 95"), std::string::npos) << stats;
  EXPECT_GE(readTum(dir / "t.tum").size(), 85U);
}

}  // namespace
}  // namespace supervins
