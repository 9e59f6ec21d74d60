// `supervins convert` and `run --bag` end to end: a folder converted to a bag runs to the same
// trajectory, to the last digit, as the folder (issue 16's "done when"), the bag converts back,
// and bad bags end the run with exit code 1 and a message that says what to fix.

#include <gtest/gtest.h>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>

#include "bag_fixture.h"
#include "supervins/io/euroc_dataset.h"
#include "supervins/io/trajectory_io.h"
#include "support/test_support.h"

namespace supervins {
namespace {

namespace fs = std::filesystem;

constexpr const char* kClip = "data/real/kimera_micro_euroc_V1_01";

std::string supervins() {
  return test::supervinsBinary().string();
}
std::string shippedConfig(const std::string& name) {
  return (test::sourceDir() / "config" / name).string();
}

/// Runs `supervins run` deterministically on `source` ("--dataset DIR" or "--bag FILE").
test::CommandResult run(const std::string& source, const std::string& config, const fs::path& out,
                        const std::string& extra = "") {
  return test::runCommand(fmt::format("{} run {} --config {} --deterministic --progress 0 --out {} {}", supervins(),
                                      source, config, out.string(), extra));
}

/// A 10 s simulated stereo + IMU sequence at half EuRoC resolution: monocular + IMU initialises
/// after about 4 s of it, stereo + IMU in half a second; generating it takes ~20 s here.
fs::path simulatedSequence(const fs::path& dir) {
  test::writeText(dir / "sim.yaml",
                  "preset: normal\nrig:\n"
                  "  cam0: {resolution: [376, 240], intrinsics: [229.327, 228.648, 183.3575, 123.9375]}\n"
                  "  cam1: {resolution: [376, 240], intrinsics: [228.7935, 228.067, 189.7495, 127.369]}\n");
  const auto r = test::runCommand(fmt::format("{} sim --config {} --duration 10 --seed 3 --out {}", supervins(),
                                              (dir / "sim.yaml").string(), (dir / "seq").string()));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  return dir / "seq";
}

TEST(BagCommand, AConvertedSimulatedSequenceRunsAsTheFolderMonoAndStereo) {
  const fs::path dir = test::scratchDir("sim");
  const fs::path seq = simulatedSequence(dir);
  ASSERT_TRUE(fs::exists(seq / "mav0" / "cam1" / "data.csv"));
  const fs::path bag = dir / "seq.bag";
  const auto convert = test::runCommand(fmt::format("{} convert {} {}", supervins(), seq.string(), bag.string()));
  ASSERT_EQ(convert.exit_code, 0) << convert.output;
  EXPECT_NE(convert.output.find("201 frames (402 images"), std::string::npos) << convert.output;
  EXPECT_FALSE(fs::exists(bag.string() + ".partial"));

  for (const std::string mode : {"mono", "stereo"}) {
    SCOPED_TRACE(mode);
    const std::string config = shippedConfig(fmt::format("sim_{}_imu.yaml", mode));
    const auto folder_run = run("--dataset " + seq.string(), config, dir / (mode + "_folder.tum"));
    ASSERT_EQ(folder_run.exit_code, 0) << folder_run.output;
    const auto bag_run = run("--bag " + bag.string(), config, dir / (mode + "_bag.tum"));
    ASSERT_EQ(bag_run.exit_code, 0) << bag_run.output;
    const Trajectory estimate = readTum(dir / (mode + "_bag.tum"));
    ASSERT_GE(estimate.size(), mode == "mono" ? 100U : 180U) << bag_run.output;
    // To the last digit. (Compared as a flag: printing two trajectories would bury the message.)
    EXPECT_TRUE(test::readText(dir / (mode + "_folder.tum")) == test::readText(dir / (mode + "_bag.tum")))
        << mode << "_folder.tum and " << mode << "_bag.tum differ";
  }

  // The run report of a bag run: the bag's ground-truth topic scores it, its frames are drawn.
  const auto report = run("--bag " + bag.string(), shippedConfig("sim_stereo_imu.yaml"), dir / "report.tum",
                          "--max-frames 60 --report " + (dir / "report.html").string());
  ASSERT_EQ(report.exit_code, 0) << report.output;
  const std::string page = test::readText(dir / "report.html");
  EXPECT_NE(page.find("ATE translation"), std::string::npos);
  EXPECT_NE(page.find("data:image/jpeg;base64,"), std::string::npos);

  // The bag carries the ground truth: a sweep on it needs no --gt.
  const auto sweep = test::runCommand(
      fmt::format("{} sweep --bag {} --config {} --frontend klt --stereo --deterministic --max-frames 40 --radii 30 "
                  "--thresholds 1",
                  supervins(), bag.string(), shippedConfig("sim_stereo_imu.yaml")));
  ASSERT_EQ(sweep.exit_code, 0) << sweep.output;
  EXPECT_NE(sweep.output.find("best: "), std::string::npos) << sweep.output;

  // Back to a folder: the same calibration text, pixels, IMU samples and ground-truth poses.
  const fs::path back = dir / "back";
  const auto reverse = test::runCommand(fmt::format("{} convert {} {}", supervins(), bag.string(), back.string()));
  ASSERT_EQ(reverse.exit_code, 0) << reverse.output;
  for (const char* sensor : {"cam0", "cam1", "imu0"})
    EXPECT_EQ(test::readText(back / "mav0" / sensor / "sensor.yaml"),
              test::readText(seq / "mav0" / sensor / "sensor.yaml"))
        << sensor;
  const EurocDataset original(seq);
  const EurocDataset copy(back);
  ASSERT_EQ(copy.frames().size(), original.frames().size());
  ASSERT_EQ(copy.imu().size(), original.imu().size());
  for (std::size_t i = 0; i < copy.imu().size(); ++i) {
    ASSERT_EQ(copy.imu()[i].t, original.imu()[i].t);
    ASSERT_EQ(copy.imu()[i].gyro, original.imu()[i].gyro);
    ASSERT_EQ(copy.imu()[i].accel, original.imu()[i].accel);
  }
  for (std::size_t i = 0; i < copy.frames().size(); i += 40) {
    ASSERT_EQ(copy.frames()[i].t, original.frames()[i].t);
    for (int camera = 0; camera < 2; ++camera) {
      const cv::Mat a =
          original.loadFrameImage(original.frames()[i], camera, camera == 0 ? original.cam0() : *original.cam1());
      const cv::Mat b = copy.loadFrameImage(copy.frames()[i], camera, camera == 0 ? copy.cam0() : *copy.cam1());
      EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0) << "frame " << i << " camera " << camera;
    }
  }
  ASSERT_TRUE(copy.groundTruth() && original.groundTruth());
  ASSERT_EQ(copy.groundTruth()->size(), original.groundTruth()->size());
  const auto& g0 = original.groundTruth()->at(500).pose;
  const auto& g1 = copy.groundTruth()->at(500).pose;
  EXPECT_EQ(g1.t, g0.t);
  EXPECT_EQ(g1.p, g0.p);
  EXPECT_NEAR(g1.q.angularDistance(g0.q), 0.0, 1e-15);
  // It does not write over an existing folder.
  const auto again = test::runCommand(fmt::format("{} convert {} {}", supervins(), bag.string(), back.string()));
  EXPECT_EQ(again.exit_code, 1) << again.output;
  EXPECT_NE(again.output.find("already exists"), std::string::npos) << again.output;
}

TEST(BagCommand, TheRealV101ClipFromABagMatchesTheFolderWithAndWithoutCarriedCalibration) {
  SUPERVINS_REQUIRE_SHARED(clip, kClip);
  const fs::path dir = test::scratchDir("v101");
  const std::string config = shippedConfig("euroc_stereo_imu.yaml");
  const auto folder_run =
      run("--dataset " + clip.string(), config, dir / "folder.tum", "--out-loop " + (dir / "folder_loop.tum").string());
  ASSERT_EQ(folder_run.exit_code, 0) << folder_run.output;
  ASSERT_GE(readTum(dir / "folder.tum").size(), 85U) << folder_run.output;
  for (const std::string variant : {"carried", "plain"}) {
    SCOPED_TRACE(variant);
    const fs::path bag = dir / (variant + ".bag");
    // "plain": EuRoC's own topics only, as the real EuRoC bags: the calibration is the config's.
    const auto convert = test::runCommand(fmt::format("{} convert {} {} {}", supervins(), clip.string(), bag.string(),
                                                      variant == "plain" ? "--no-calibration" : ""));
    ASSERT_EQ(convert.exit_code, 0) << convert.output;
    const auto info =
        test::runCommand(fmt::format("{} dataset-info {} --config {}", supervins(), bag.string(), config));
    ASSERT_EQ(info.exit_code, 0) << info.output;
    EXPECT_NE(info.output.find(variant == "plain" ? "from the config" : "carried by the bag"), std::string::npos)
        << info.output;
    const auto bag_run = run("--bag " + bag.string(), config, dir / (variant + ".tum"),
                             "--out-loop " + (dir / (variant + "_loop.tum")).string());
    ASSERT_EQ(bag_run.exit_code, 0) << bag_run.output;
    EXPECT_TRUE(test::readText(dir / "folder.tum") == test::readText(dir / (variant + ".tum")))
        << "folder.tum and " << variant << ".tum differ";
    EXPECT_TRUE(test::readText(dir / "folder_loop.tum") == test::readText(dir / (variant + "_loop.tum")))
        << "folder_loop.tum and " << variant << "_loop.tum differ";
  }
  // The threaded run reads the bag from two threads (front end, loop closure) and tracks every frame.
  const auto threaded = test::runCommand(fmt::format(
      "{} run --bag {} --config {} --progress 0 --out {} --out-loop {}", supervins(), (dir / "carried.bag").string(),
      config, (dir / "threaded.tum").string(), (dir / "threaded_loop.tum").string()));
  ASSERT_EQ(threaded.exit_code, 0) << threaded.output;
  EXPECT_NE(threaded.output.find("95 frames tracked"), std::string::npos) << threaded.output;
}

TEST(BagCommand, ABadBagEndsTheRunWithOneAndSaysWhatToFix) {
  const fs::path dir = test::scratchDir("bad");
  const fs::path good = dir / "good.bag";
  test::writeSimpleBag(good, 5, false);
  const std::string config = shippedConfig("euroc_mono_imu.yaml");
  // A topic the bag lacks: named, with the bag's topics.
  const auto missing = run("--bag " + good.string() + " --image0-topic /camera/image_mono", config, dir / "a.tum");
  EXPECT_EQ(missing.exit_code, 1) << missing.output;
  EXPECT_NE(missing.output.find("'/camera/image_mono'"), std::string::npos) << missing.output;
  EXPECT_NE(missing.output.find("/cam0/image_raw (sensor_msgs/Image, 5 messages)"), std::string::npos)
      << missing.output;
  // Images that are not the config's calibrated size: the first images fail, naming the size.
  const auto size = run("--bag " + good.string(), config, dir / "b.tum");
  EXPECT_EQ(size.exit_code, 1) << size.output;
  EXPECT_NE(size.output.find("64x48"), std::string::npos) << size.output;
  EXPECT_NE(size.output.find("good.bag:/cam0/image_raw@"), std::string::npos) << size.output;
  // Truncated.
  const fs::path truncated = dir / "truncated.bag";
  const std::string bytes = test::readText(good);
  test::writeText(truncated, bytes.substr(0, bytes.size() * 2 / 3));
  const auto cut = run("--bag " + truncated.string(), config, dir / "c.tum");
  EXPECT_EQ(cut.exit_code, 1) << cut.output;
  EXPECT_NE(cut.output.find("rosbag reindex"), std::string::npos) << cut.output;
  // 16-bit images.
  const fs::path deep = dir / "deep.bag";
  {
    rosbag::Bag bag(deep.string(), rosbag::bagmode::Write);
    cv::Mat image;
    test::testImage(752, 480, 0).convertTo(image, CV_16UC1, 256.0);
    bag.write("/imu0", test::rosTime(1'000'000'000), test::imuMessage(1'000'000'000, 0, 9.8));
    bag.write("/cam0/image_raw", test::rosTime(1'000'000'000), test::imageMessage(1'000'000'000, image, "16UC1"));
  }
  const auto sixteen = run("--bag " + deep.string(), config, dir / "d.tum");
  EXPECT_EQ(sixteen.exit_code, 1) << sixteen.output;
  EXPECT_NE(sixteen.output.find("'16UC1'"), std::string::npos) << sixteen.output;
  // A plain bag with a config that has no calibration (the sim configs take it from the dataset).
  const auto uncalibrated = run("--bag " + good.string(), shippedConfig("sim_mono_imu.yaml"), dir / "e.tum");
  EXPECT_EQ(uncalibrated.exit_code, 1) << uncalibrated.output;
  EXPECT_NE(uncalibrated.output.find("carries no calibration"), std::string::npos) << uncalibrated.output;
  for (const char* out : {"a.tum", "b.tum", "c.tum", "d.tum", "e.tum"}) EXPECT_FALSE(fs::exists(dir / out)) << out;
  // --bag and --dataset together, or neither, are wrong command lines.
  EXPECT_EQ(test::runCommand(fmt::format("{} run --bag {} --dataset {} --config {} --out {}", supervins(),
                                         good.string(), dir.string(), config, (dir / "f.tum").string()))
                .exit_code,
            2);
  EXPECT_EQ(test::runCommand(fmt::format("{} run --config {} --out {}", supervins(), config, (dir / "f.tum").string()))
                .exit_code,
            2);
}

TEST(BagCommand, DatasetInfoListsABagsTopicsWithoutAConfig) {
  const fs::path dir = test::scratchDir("info");
  test::writeSimpleBag(dir / "a.bag", 4, true);
  const auto info = test::runCommand(fmt::format("{} dataset-info {}", supervins(), (dir / "a.bag").string()));
  ASSERT_EQ(info.exit_code, 0) << info.output;
  for (const char* line : {"cam0     4 frames", "64x48", "topic    /imu0 sensor_msgs/Imu (41 messages)",
                           "topic    /cam1/image_raw sensor_msgs/Image (4 messages)", "images   mono8",
                           "none (the bag carries none; give --config)"})
    EXPECT_NE(info.output.find(line), std::string::npos) << line << "\n" << info.output;
}

}  // namespace
}  // namespace supervins

namespace supervins {
namespace {

TEST(BagCommand, VocabTrainReadsABagsImages) {
  const fs::path dir = test::scratchDir("vocab");
  {
    rosbag::Bag bag((dir / "cam.bag").string(), rosbag::bagmode::Write);  // images only, no IMU
    for (int k = 0; k < 6; ++k) {
      const std::int64_t t = std::int64_t{1'000'000'000} + k * std::int64_t{50'000'000};
      bag.write("/camera/image", test::rosTime(t), test::imageMessage(t, test::testImage(320, 240, k), "mono8"));
    }
  }
  const auto r = test::runCommand(
      fmt::format("{} vocab train --bag {} --image0-topic /camera/image --out {} --k 4 --levels 2 --extractor sift",
                  supervins(), (dir / "cam.bag").string(), (dir / "v.bin").string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("vocab: 6 images"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(dir / "v.bin"));
}

}  // namespace
}  // namespace supervins
