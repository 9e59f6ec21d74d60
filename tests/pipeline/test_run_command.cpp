// `supervins run` end to end: the command line, bad input, and a real run on the 95-frame
// EuRoC V1_01 clip evaluated against its ground truth.

#include <gtest/gtest.h>

#include <array>
#include <fstream>
#include <sstream>
#include <regex>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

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

// The shipped stereo config in `dir` (with its calibration files), with `extra` lines appended.
std::string stereoConfigWith(const fs::path& dir, const std::string& extra) {
  for (const char* f : {"euroc_cam0_pinhole.yaml", "euroc_cam1_pinhole.yaml"})
    fs::copy_file(test::sourceDir() / "config" / f, dir / f, fs::copy_options::overwrite_existing);
  test::writeText(dir / "config.yaml", test::readText(shippedConfig("euroc_stereo_imu.yaml")) + "\n" + extra);
  return (dir / "config.yaml").string();
}

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

// What --print-config printed for `key` ("key: value   # source; unit; bounds -- meaning") as
// "value # source; unit; bounds", the padding and the meaning dropped; empty when not printed.
std::string printedLine(const std::string& output, const std::string& key) {
  for (const std::string& line : lines(output)) {
    if (line.rfind(key + ": ", 0) != 0) continue;
    const std::string rest = line.substr(key.size() + 2);
    const auto hash = rest.find("  # ");
    if (hash == std::string::npos) return rest;
    const std::string note = rest.substr(hash + 4);
    return rest.substr(0, rest.find_last_not_of(' ', hash) + 1) + " # " + note.substr(0, note.find(" -- "));
  }
  return {};
}

TEST(RunCommand, PrintConfigListsEveryKeyWithItsSourceAndExits) {
  SUPERVINS_REQUIRE_SHARED(clip, kClip);
  const auto dir = test::scratchDir("print_config");
  const std::string config =
      stereoConfigWith(dir, "estimator.init.min_parallax_px: 25\nestimator.failure.max_speed: 20\nmax_cnnt: 100\n");
  const auto r = test::runCommand(supervins() + " run --dataset " + clip.string() + " --config " + config +
                                  " --print-config");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // Set in the file: the file's value, source `file`; left out: the default, source `default`.
  EXPECT_EQ(printedLine(r.output, "estimator.init.min_parallax_px"), "25 # file; px; >= 0") << r.output;
  EXPECT_EQ(printedLine(r.output, "estimator.failure.max_speed"), "20 # file; m/s; > 0") << r.output;
  EXPECT_EQ(printedLine(r.output, "max_cnt"), "150 # file; [1, 10000]") << r.output;
  EXPECT_EQ(printedLine(r.output, "estimator.huber_scale"), "1 # default; > 0") << r.output;
  EXPECT_EQ(printedLine(r.output, "learned_max_keypoints"), "400 # default; [8, 20000]") << r.output;
  EXPECT_EQ(printedLine(r.output, "num_of_cam"), "2 # file; 1|2") << r.output;
  // The IMU noise the file sets, the camera the dataset gives.
  EXPECT_EQ(printedLine(r.output, "acc_n"), "0.1 # file; m/s^2; (0, 10]") << r.output;
  // Every estimator tunable is there (one of each group).
  for (const char* key : {"estimator.init.min_correspondences", "estimator.failure.max_seconds_without_tracks",
                          "estimator.init.sfm_ba_seconds", "estimator.failure.max_dead_reckoning_s",
                          "estimator.feature_sigma_px", "window_size", "acc_max", "freq", "imu_topic", "body_T_cam1"})
    EXPECT_FALSE(printedLine(r.output, key).empty()) << key << "\n" << r.output;
  // The typing error is named with the key it was meant to be.
  EXPECT_NE(r.output.find("key 'max_cnnt' is not used; did you mean 'max_cnt'?"), std::string::npos) << r.output;
  // show_track is accepted and ignored, and says so.
  EXPECT_NE(r.output.find("'show_track' is accepted and ignored"), std::string::npos) << r.output;
  // Nothing ran.
  EXPECT_EQ(r.output.find("frames tracked"), std::string::npos) << r.output;

  // The printed configuration is a config file: read back, it gives the same values.
  std::string printed;
  for (const std::string& line : lines(r.output))
    if (line.rfind("[", 0) != 0) printed += line + "\n";
  test::writeText(dir / "printed.yaml", printed);
  const auto again = test::runCommand(supervins() + " run --dataset " + clip.string() + " --config " +
                                      (dir / "printed.yaml").string() + " --print-config");
  ASSERT_EQ(again.exit_code, 0) << again.output;
  // Every value to the letter, but the extrinsics: their rotation is re-orthonormalised as it is
  // read, which moves the last digit; those are compared as numbers.
  const auto values = [](const std::string& output) {
    std::string out;
    for (const std::string& line : lines(output))
      if (!line.empty() && line[0] != '#' && line[0] != '[' && line[0] != '%' && line.rfind("body_T_cam", 0) != 0)
        out += line.substr(0, line.find("  #")) + "\n";
    return out;
  };
  EXPECT_EQ(values(again.output), values(r.output));
  const auto extrinsics = [](const std::string& output, const std::string& key) {
    const std::string line = printedLine(output, key);
    std::vector<double> numbers;
    std::istringstream in(line.substr(line.find("data: [") + 7));
    for (double x; in >> x; in.ignore(1)) numbers.push_back(x);
    return numbers;
  };
  for (const char* key : {"body_T_cam0", "body_T_cam1"}) {
    const std::vector<double> first = extrinsics(r.output, key);
    const std::vector<double> second = extrinsics(again.output, key);
    ASSERT_EQ(first.size(), 16u) << key;
    ASSERT_EQ(second.size(), 16u) << key;
    for (std::size_t i = 0; i < 16; ++i) EXPECT_NEAR(first[i], second[i], 1e-14) << key << "[" << i << "]";
  }
}

TEST(RunCommand, PrintConfigRefusesABadValueNamingTheKeyAndTheBound) {
  SUPERVINS_REQUIRE_SHARED(clip, kClip);
  const auto dir = test::scratchDir("print_config_bad");
  for (const auto& [line, key, bound] :
       std::vector<std::array<std::string, 3>>{{"estimator.failure.max_speed: -1", "estimator.failure.max_speed", "must be positive"},
                                               {"estimator.init.min_correspondences: 3",
                                                "estimator.init.min_correspondences", "at least 8"},
                                               {"estimator.huber_scale: 0", "estimator.huber_scale", "must be positive"},
                                               {"window_size: 2", "window_size", "[4, 100]"}}) {
    SCOPED_TRACE(line);
    const auto r = test::runCommand(supervins() + " run --dataset " + clip.string() + " --config " +
                                    stereoConfigWith(dir, line + "\n") + " --print-config");
    EXPECT_EQ(r.exit_code, 1) << r.output;
    EXPECT_NE(r.output.find("'" + key + "'"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(bound), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(dir.string()), std::string::npos) << r.output;  // the file
  }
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


// ---- faults in the input (issue 17) ---------------------------------------------------------

/// A copy of the clip whose files are symbolic links into it, so that a test can replace the
/// files it breaks without touching the shared data.
std::filesystem::path linkedCopy(const std::filesystem::path& clip, const std::filesystem::path& dir) {
  namespace fs = std::filesystem;
  const fs::path root = dir / "clip";
  fs::remove_all(root);
  for (const auto& entry : fs::recursive_directory_iterator(clip)) {
    const fs::path target = root / fs::relative(entry.path(), clip);
    if (entry.is_directory()) {
      fs::create_directories(target);
    } else if (entry.path().extension() == ".csv" || entry.path().extension() == ".yaml") {
      fs::copy_file(entry.path(), target);
    } else {
      fs::create_symlink(fs::absolute(entry.path()), target);
    }
  }
  return root;
}

/// The image file of cam `cam`'s frame number `index` (data.csv order).
std::filesystem::path imageOfFrame(const std::filesystem::path& root, const char* cam, std::size_t index) {
  std::ifstream csv(root / "mav0" / cam / "data.csv");
  std::string line;
  std::size_t n = 0;
  while (std::getline(csv, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (n++ == index) {
      std::string name = line.substr(line.find(',') + 1);
      while (!name.empty() && (name.back() == '\r' || name.back() == ' ')) name.pop_back();
      return root / "mav0" / cam / "data" / name;
    }
  }
  return {};
}

void replaceFile(const std::filesystem::path& path, const std::string& content) {
  std::filesystem::remove(path);
  test::writeText(path, content);
}

// An undecodable image and one of the wrong size are skipped and counted like a missing one;
// the run goes on and keeps everything (before: the whole run aborted, nothing written).
TEST(RunCommand, BadImagesAreSkippedAndCounted) {
  SUPERVINS_REQUIRE_SHARED(clip, kClip);
  const auto dir = test::scratchDir("bad_images");
  const auto root = linkedCopy(clip, dir);
  const auto corrupt = imageOfFrame(root, "cam0", 40);
  replaceFile(corrupt, "\x89PNG\r\n\x1a\n not an image any more");
  const auto small = imageOfFrame(root, "cam1", 60);
  std::filesystem::remove(small);
  ASSERT_TRUE(cv::imwrite(small.string(), cv::Mat(240, 376, CV_8UC1, cv::Scalar(128))));
  const auto r = test::runCommand(supervins() + " run --dataset " + root.string() + " --config " +
                                  shippedConfig("euroc_stereo_imu.yaml") + " --progress 0 --deterministic --out " +
                                  (dir / "t.tum").string() + " --stats " + (dir / "s.json").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find(corrupt.filename().string()), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("cannot decode image"), std::string::npos) << r.output;
  const auto stats = nlohmann::json::parse(test::readText(dir / "s.json"));
  EXPECT_EQ(stats["skipped"]["images"]["undecodable"], 1) << stats.dump(1);
  EXPECT_EQ(stats["skipped"]["images"]["wrong_size"], 1) << stats.dump(1);
  EXPECT_EQ(stats["frames_tracked"], 93) << stats.dump(1);
  EXPECT_GE(readTum(dir / "t.tum").size(), 80U);
}

// Too short to initialise: exit 3 (not 0, not a crash), the reason printed, the stats kept.
TEST(RunCommand, ARunThatNeverInitialisesExitsWithThree) {
  SUPERVINS_REQUIRE_SHARED(clip, kClip);
  const auto dir = test::scratchDir("never");
  const auto r = test::runCommand(supervins() + " run --dataset " + clip.string() + " --config " +
                                  shippedConfig("euroc_stereo_imu.yaml") + " --progress 0 --max-frames 5 --out " +
                                  (dir / "t.tum").string() + " --stats " + (dir / "s.json").string());
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find("never initialised"), std::string::npos) << r.output;
  EXPECT_TRUE(std::filesystem::exists(dir / "s.json"));
  EXPECT_FALSE(std::filesystem::exists(dir / "t.tum"));
}

// Black frames to the end: the estimator loses track and never recovers. The run exits 3 and
// says why; the dead-reckoned poses are in the status file as lost, not in the trajectory
// (before: exit 0 with a full, plausible-looking trajectory).
TEST(RunCommand, ARunThatEndsLostExitsWithThreeAndFlagsTheLostPoses) {
  SUPERVINS_REQUIRE_SHARED(clip, kClip);
  const auto dir = test::scratchDir("ends_lost");
  const auto root = linkedCopy(clip, dir);
  const std::filesystem::path black = dir / "black.png";
  const cv::Mat first = cv::imread(imageOfFrame(root, "cam0", 0).string(), cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(first.empty());
  ASSERT_TRUE(cv::imwrite(black.string(), cv::Mat(first.size(), CV_8UC1, cv::Scalar(0))));
  for (const char* cam : {"cam0", "cam1"}) {
    for (std::size_t i = 50; i < 95; ++i) {
      const auto path = imageOfFrame(root, cam, i);
      std::filesystem::remove(path);
      std::filesystem::copy_file(black, path);
    }
  }
  const std::string out = (dir / "t.tum").string();
  const auto r = test::runCommand(supervins() + " run --dataset " + root.string() + " --config " +
                                  shippedConfig("euroc_stereo_imu.yaml") + " --progress 0 --deterministic --out " +
                                  out + " --stats " + (dir / "s.json").string());
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find("ended lost"), std::string::npos) << r.output;
  const Trajectory tracked = readTum(out);
  const std::string status = test::readText(out + ".status.csv");
  std::size_t lost = 0, tracking = 0;
  for (std::size_t at = status.find(",lost,"); at != std::string::npos; at = status.find(",lost,", at + 1)) ++lost;
  for (std::size_t at = status.find(",tracking,"); at != std::string::npos; at = status.find(",tracking,", at + 1))
    ++tracking;
  EXPECT_GT(lost, 20U) << status;
  EXPECT_EQ(tracking, tracked.size());
  // Every pose in the trajectory was taken while tracking: none after the blackout began (+ the
  // frames the estimator carries on with its IMU before it declares the failure).
  ASSERT_FALSE(tracked.empty());
  const auto stats = nlohmann::json::parse(test::readText(dir / "s.json"));
  EXPECT_EQ(stats["final_status"], "reinitialising") << stats.dump(1);
  EXPECT_EQ(stats["poses_lost"], lost);
  // eval scores the tracked poses, or with --include-lost every pose of the status file.
  SUPERVINS_REQUIRE_SHARED(gt_file, kClipGroundTruth);
  const auto all = test::runCommand(supervins() + " eval --gt " + gt_file.string() + " --est " + out +
                                    " --include-lost --json " + (dir / "all.json").string());
  ASSERT_EQ(all.exit_code, 0) << all.output;
  EXPECT_NE(all.output.find(std::to_string(lost + tracking) + " poses, " + std::to_string(lost) + " of them lost"),
            std::string::npos)
      << all.output;
  const auto scored = nlohmann::json::parse(test::readText(dir / "all.json"));
  EXPECT_EQ(scored["ate"]["translation_m"]["count"], lost + tracking) << scored["ate"].dump(1);
}

}  // namespace
}  // namespace supervins
