// `supervins sim` end to end on tiny images: the folder it writes is an EuRoC dataset that the
// EuRoC source reads unchanged, the same seed gives byte-identical files, and bad
// configurations fail with a message naming the key.

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "supervins/camera/camera_factory.h"
#include "supervins/common/so3.h"
#include "supervins/io/euroc_dataset.h"
#include "supervins/io/trajectory_io.h"
#include "supervins/sim/sim_config.h"
#include "support/test_support.h"

namespace supervins::sim {
namespace {

namespace fs = std::filesystem;

/// 188 x 120 images (a quarter of EuRoC's resolution, intrinsics scaled alike), procedural
/// textures and path: a second of data in well under a second.
std::string tinyConfig(const std::string& preset, const std::string& extra = "",
                       const std::string& motion = "{trajectory: procedural}") {
  const CameraCalibration c0 = RigConfig::eurocCam0();
  const CameraCalibration c1 = RigConfig::eurocCam1();
  auto camera = [](const CameraCalibration& c) {
    return fmt::format("{{resolution: [188, 120], intrinsics: [{}, {}, {}, {}]}}", c.intrinsics[0] / 4,
                       c.intrinsics[1] / 4, (c.intrinsics[2] + 0.5) / 4 - 0.5, (c.intrinsics[3] + 0.5) / 4 - 0.5);
  };
  return fmt::format(
      "preset: {}\nmotion: {}\n"
      "scene: {{textures: {{source: procedural, procedural_size: 64, procedural_count: 4}}}}\n"
      "rig:\n  cam0: {}\n  cam1: {}\n{}",
      preset, motion, camera(c0), camera(c1), extra);
}

std::string runSim(const std::string& arguments) {
  const auto result = test::runCommand(fmt::format("{} sim {}", test::supervinsBinary().string(), arguments));
  EXPECT_EQ(result.exit_code, 0) << result.output;
  return result.output;
}

std::vector<fs::path> filesUnder(const fs::path& root) {
  std::vector<fs::path> files;
  for (const auto& entry : fs::recursive_directory_iterator(root))
    if (entry.is_regular_file()) files.push_back(fs::relative(entry.path(), root));
  std::sort(files.begin(), files.end());
  return files;
}

TEST(SimCommand, WritesAnEurocDatasetTheEurocSourceReads) {
  const fs::path dir = test::scratchDir("out");
  test::writeText(dir / "tiny.yaml", tinyConfig("dark_blur"));
  const std::string output =
      runSim(fmt::format("--config {} --out {} --duration 1.0", (dir / "tiny.yaml").string(), (dir / "seq").string()));
  EXPECT_NE(output.find("frame 21/21"), std::string::npos) << "progress is reported: " << output;

  const EurocDataset dataset(dir / "seq");
  ASSERT_TRUE(dataset.isStereo());
  ASSERT_EQ(dataset.frames().size(), 21u);  // 0 .. 1 s at 20 Hz
  EXPECT_EQ(dataset.imu().size(), 201u);    // 0 .. 1 s at 200 Hz
  ASSERT_TRUE(dataset.groundTruth().has_value());
  const auto& gt = *dataset.groundTruth();
  ASSERT_EQ(gt.size(), 201u);
  EXPECT_EQ(dataset.cam0().width, 188);
  EXPECT_NEAR(dataset.cam0().intrinsics[0], RigConfig::eurocCam0().intrinsics[0] / 4, 1e-9);
  EXPECT_TRUE(dataset.cam1()->T_B_S.isApprox(RigConfig::eurocCam1().T_B_S, 1e-12));
  EXPECT_NEAR(dataset.imuCalibration().accelerometer_noise_density, 2.0e-3, 1e-12);
  for (std::size_t f = 0; f < dataset.frames().size(); ++f) {
    const auto& frame = dataset.frames()[f];
    ASSERT_TRUE(frame.right.has_value());
    EXPECT_EQ(frame.t, dataset.imu()[10 * f].t) << "a frame every 10th IMU sample, same clock";
    const cv::Mat image = dataset.loadImage(frame.left, dataset.cam0());
    EXPECT_GT(cv::mean(image)[0], 5.0) << "the image shows the scene";
  }
  // Ground truth is consistent with itself: velocity is the derivative of position.
  for (std::size_t k = 1; k + 1 < gt.size(); ++k) {
    const Eigen::Vector3d numeric = (gt[k + 1].pose.p - gt[k - 1].pose.p) / 0.01;
    EXPECT_LT((numeric - gt[k].velocity).norm(), 1e-3) << k;  // central difference error ~dt^2/6 |p'''|
    EXPECT_TRUE(gt[k].has_velocity_and_biases);
  }
  // The effective configuration is saved next to mav0/ and reproduces the run.
  EXPECT_TRUE(fs::is_regular_file(dir / "seq" / "sim_config.yaml"));
}

TEST(SimCommand, SameSeedGivesByteIdenticalFilesAndAnotherSeedDoesNot) {
  const fs::path dir = test::scratchDir("out");
  test::writeText(dir / "tiny.yaml", tinyConfig("dark"));
  const std::string config = (dir / "tiny.yaml").string();
  runSim(fmt::format("--config {} --out {} --duration 0.5 --seed 11", config, (dir / "a").string()));
  runSim(fmt::format("--config {} --out {} --duration 0.5 --seed 11 --threads 1", config, (dir / "b").string()));
  runSim(fmt::format("--config {} --out {} --duration 0.5 --seed 12", config, (dir / "c").string()));
  // The saved configuration reproduces the sequence, too.
  runSim(fmt::format("--config {} --out {}", (dir / "a" / "sim_config.yaml").string(), (dir / "d").string()));
  const auto files = filesUnder(dir / "a");
  ASSERT_GT(files.size(), 20u);
  EXPECT_EQ(files, filesUnder(dir / "b"));
  EXPECT_EQ(files, filesUnder(dir / "d"));
  std::size_t differing = 0, seeded = 0;
  for (const auto& f : files) {
    const std::string a = test::readText(dir / "a" / f);
    EXPECT_EQ(a, test::readText(dir / "b" / f)) << f << " differs between two runs with seed 11 (1 vs 2 threads)";
    EXPECT_EQ(a, test::readText(dir / "d" / f)) << f << " differs when rerun from the saved sim_config.yaml";
    // Without auto-exposure every frame has the configured exposure, whatever the seed.
    if (f.filename() == "exposure.csv") continue;
    ++seeded;
    if (fs::exists(dir / "c" / f) && a != test::readText(dir / "c" / f)) ++differing;
  }
  // Seed 12: other noise in every image and IMU sample, another scene (sensor.yaml files
  // agree; sim_config.yaml differs in its seed).
  EXPECT_GE(differing, seeded - 8) << "another seed must change the data";
}

TEST(SimCommand, BadConfigurationsFailWithTheKey) {
  const fs::path dir = test::scratchDir("out");
  struct Case {
    std::string yaml;
    std::string expected;
  };
  const std::vector<Case> cases = {
      {tinyConfig("normal", "imaging: {exposur_s: 0.01}\n"), "imaging.exposur_s"},
      {tinyConfig("normal", "imaging: {exposure_s: 0.2}\n"), "imaging.exposure_s"},
      {tinyConfig("normal", "imaging: {gain: -1}\n"), "imaging.gain"},
      {tinyConfig("normal", "duration_s: banana\n"), "duration_s"},
      {"preset: moonlight\n", "moonlight"},
      {"preset: normal\nscene: {kind: cave}\n", "scene.kind"},
  };
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const fs::path file = dir / fmt::format("bad{}.yaml", i);
    test::writeText(file, cases[i].yaml);
    const auto result = test::runCommand(fmt::format("{} sim --config {} --out {}", test::supervinsBinary().string(),
                                                     file.string(), (dir / fmt::format("o{}", i)).string()));
    EXPECT_EQ(result.exit_code, 1) << cases[i].yaml << result.output;
    EXPECT_NE(result.output.find(cases[i].expected), std::string::npos) << result.output;
    EXPECT_NE(result.output.find(file.string()), std::string::npos) << "names the file: " << result.output;
  }
  // A missing trajectory file, and a duration longer than the trajectory.
  auto missing =
      test::runCommand(fmt::format("{} sim --preset normal --trajectory {} --out {}", test::supervinsBinary().string(),
                                   (dir / "nope.txt").string(), (dir / "o9").string()));
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.output.find("nope.txt"), std::string::npos) << missing.output;
  // A calibration the run would refuse (distortion no lens has), refused before rendering.
  std::string distorted_yaml = tinyConfig("normal");
  const std::size_t cam0 = distorted_yaml.find("cam0: {");
  ASSERT_NE(cam0, std::string::npos);
  distorted_yaml.insert(cam0 + 7, "distortion_coefficients: [1e6, -1e6, 0, 0], ");
  test::writeText(dir / "bad_k1.yaml", distorted_yaml);
  const auto distorted = test::runCommand(fmt::format("{} sim --config {} --out {}", test::supervinsBinary().string(),
                                                      (dir / "bad_k1.yaml").string(), (dir / "o11").string()));
  EXPECT_EQ(distorted.exit_code, 1) << distorted.output;
  EXPECT_NE(distorted.output.find("rig.cam0.distortion_coefficients"), std::string::npos) << distorted.output;
  // An output folder that is a file, or in a place nothing can be written: a command-line error
  // before anything is simulated.
  test::writeText(dir / "a_file", "x");
  std::vector<fs::path> bad_outputs = {dir / "a_file", dir / "a_file" / "seq"};
  if (fs::is_directory("/sys")) bad_outputs.emplace_back("/sys/supervins-seq");  // sysfs: no new files, even for root
  for (const fs::path& out : bad_outputs) {
    const auto r = test::runCommand(
        fmt::format("{} sim --preset normal --duration 0.2 --out {}", test::supervinsBinary().string(), out.string()));
    EXPECT_EQ(r.exit_code, 2) << out << ": " << r.output;
    EXPECT_NE(r.output.find("--out"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(out.string()), std::string::npos) << r.output;
  }
  // Neither --preset nor --config: a command-line error.
  EXPECT_EQ(test::runCommand(fmt::format("{} sim --out {}", test::supervinsBinary().string(), (dir / "o10").string()))
                .exit_code,
            2);
}

TEST(SimCommand, RefusesToOverwriteUnlessAsked) {
  const fs::path dir = test::scratchDir("out");
  test::writeText(dir / "tiny.yaml", tinyConfig("normal"));
  const std::string base = fmt::format("{} sim --config {} --out {} --duration 0.2", test::supervinsBinary().string(),
                                       (dir / "tiny.yaml").string(), (dir / "seq").string());
  ASSERT_EQ(test::runCommand(base).exit_code, 0);
  const auto again = test::runCommand(base);
  EXPECT_EQ(again.exit_code, 1);
  EXPECT_NE(again.output.find("--overwrite"), std::string::npos) << again.output;
  EXPECT_EQ(test::runCommand(base + " --overwrite").exit_code, 0);
}

TEST(SimCommand, FliesTheRealEurocTrajectoryWhenPresent) {
  SUPERVINS_REQUIRE_SHARED(gt_file, "data/real/openvins_euroc_groundtruth/MH_01_easy.txt");
  const fs::path dir = test::scratchDir("out");
  test::writeText(dir / "mh.yaml", tinyConfig("normal", "duration_s: 1.0\n",
                                              "{trajectory: " + gt_file.string() + ", start_offset_s: 30, speed: 2}"));
  runSim(fmt::format("--config {} --out {}", (dir / "mh.yaml").string(), (dir / "seq").string()));
  const EurocDataset dataset(dir / "seq");
  const auto& gt = *dataset.groundTruth();
  // The ground truth follows the source trajectory (played at 2x from 30 s) to within the
  // spline fit's smoothing: a few millimetres.
  const Trajectory source = readTrajectory(gt_file);
  for (std::size_t k = 0; k < gt.size(); k += 20) {
    const TimestampNs source_time = source.front().t + fromSeconds(30.0 + 2.0 * 0.005 * static_cast<double>(k));
    const auto it = std::lower_bound(source.begin(), source.end(), source_time,
                                     [](const StampedPose& p, TimestampNs t) { return p.t < t; });
    ASSERT_NE(it, source.end());
    EXPECT_LT((it->p - gt[k].pose.p).norm(), 0.02) << k;
    EXPECT_LT(so3::angleBetween(it->q, gt[k].pose.q), 0.02) << k;
  }
}

/// One row of camN/depth/data.csv.
struct DepthRow {
  TimestampNs t = 0;
  std::string file;
  Eigen::Isometry3d T_wc = Eigen::Isometry3d::Identity();
};

std::vector<DepthRow> readDepthList(const fs::path& csv) {
  std::stringstream text(test::readText(csv));
  std::string line;
  std::getline(text, line);
  EXPECT_EQ(line.rfind("#timestamp [ns],filename,p_WC_x [m]", 0), 0u) << line;
  std::vector<DepthRow> rows;
  while (std::getline(text, line)) {
    std::vector<std::string> fields;
    std::stringstream cells(line);
    std::string cell;
    while (std::getline(cells, cell, ',')) fields.push_back(cell);
    EXPECT_EQ(fields.size(), 9u) << line;
    if (fields.size() != 9u) continue;
    DepthRow row;
    row.t = std::stoll(fields[0]);
    row.file = fields[1];
    row.T_wc.translation() = Eigen::Vector3d(std::stod(fields[2]), std::stod(fields[3]), std::stod(fields[4]));
    row.T_wc.linear() =
        Eigen::Quaterniond(std::stod(fields[5]), std::stod(fields[6]), std::stod(fields[7]), std::stod(fields[8]))
            .normalized()
            .toRotationMatrix();
    rows.push_back(row);
  }
  return rows;
}

/// Fraction of the pixels of view A (with a depth, projecting inside B) whose depth, moved into
/// view B, agrees with B's depth there (bilinear; 1 % + 5 mm), and how many were compared.
std::pair<double, int> depthAgreement(const camera::CameraModel& model_a, const cv::Mat& depth_a,
                                      const Eigen::Isometry3d& T_w_a, const camera::CameraModel& model_b,
                                      const cv::Mat& depth_b, const Eigen::Isometry3d& T_w_b) {
  const Eigen::Isometry3d T_b_a = T_w_b.inverse() * T_w_a;
  int compared = 0, agree = 0;
  for (int v = 0; v < depth_a.rows; v += 3) {
    for (int u = 0; u < depth_a.cols; u += 3) {
      const double z = depth_a.at<std::uint16_t>(v, u) * 1e-3;
      if (z <= 0.0) continue;
      const Eigen::Vector3d ray = model_a.unproject(Eigen::Vector2d(u, v));
      const Eigen::Vector3d X_b = T_b_a * (z / ray.z() * ray);
      Eigen::Vector2d uv;
      if (X_b.z() <= 0.05 || !model_b.project(X_b, uv, nullptr)) continue;
      if (uv.x() < 0.0 || uv.y() < 0.0 || uv.x() > depth_b.cols - 1.001 || uv.y() > depth_b.rows - 1.001) continue;
      const int u0 = static_cast<int>(uv.x()), v0 = static_cast<int>(uv.y());
      const double fu = uv.x() - u0, fv = uv.y() - v0;
      auto at = [&](int du, int dv) { return depth_b.at<std::uint16_t>(v0 + dv, u0 + du) * 1e-3; };
      const double zb = (1 - fv) * ((1 - fu) * at(0, 0) + fu * at(1, 0)) + fv * ((1 - fu) * at(0, 1) + fu * at(1, 1));
      ++compared;
      agree += std::abs(zb - X_b.z()) < 0.01 * X_b.z() + 0.005 ? 1 : 0;
    }
  }
  return {compared > 0 ? static_cast<double>(agree) / compared : 0.0, compared};
}

TEST(SimCommand, DepthAndCameraPosesAreTheGroundTruthOfEveryImage) {
  const fs::path dir = test::scratchDir("out");
  test::writeText(dir / "tiny.yaml", tinyConfig("normal"));
  runSim(
      fmt::format("--config {} --out {} --duration 1.0 --depth", (dir / "tiny.yaml").string(), (dir / "seq").string()));
  const EurocDataset dataset(dir / "seq");
  const auto& gt = *dataset.groundTruth();
  const std::vector<CameraCalibration> calibrations = {dataset.cam0(), *dataset.cam1()};
  std::vector<std::vector<DepthRow>> lists;
  std::vector<std::vector<cv::Mat>> depths;
  for (int c = 0; c < 2; ++c) {
    const fs::path folder = dir / "seq" / "mav0" / fmt::format("cam{}", c) / "depth";
    lists.push_back(readDepthList(folder / "data.csv"));
    ASSERT_EQ(lists[c].size(), dataset.frames().size()) << "one depth image per image";
    depths.emplace_back();
    for (std::size_t f = 0; f < lists[c].size(); ++f) {
      const DepthRow& row = lists[c][f];
      EXPECT_EQ(row.t, dataset.frames()[f].t);
      // The pose is the ground-truth body pose at the image time (a frame every 10th IMU
      // sample) times the camera extrinsics.
      const Eigen::Isometry3d expected = gt[10 * f].pose.isometry() * calibrations[c].T_B_S;
      EXPECT_LT((row.T_wc.translation() - expected.translation()).norm(), 1e-9) << c << " " << f;
      EXPECT_TRUE(row.T_wc.linear().isApprox(expected.linear(), 1e-9)) << c << " " << f;
      const cv::Mat depth = cv::imread((folder / "data" / row.file).string(), cv::IMREAD_UNCHANGED);
      ASSERT_EQ(depth.type(), CV_16UC1) << row.file;
      ASSERT_EQ(depth.cols, 188);
      ASSERT_EQ(depth.rows, 120);
      EXPECT_EQ(cv::countNonZero(depth), depth.total()) << "inside the room every pixel sees a surface";
      depths[c].push_back(depth);
    }
  }
  // Depth moved by the true relative pose lands on the other view's depth: between frames of
  // one camera and between the two cameras of a frame. A wrong relative pose (frame 0's pose
  // used for frame 10) does not: that is what makes the check able to fail. Measured: 0.95-0.99
  // agree with the true poses (the rest are box edges, where bilinear interpolation mixes two
  // surfaces, and occlusions: a few percent of these 188 x 120 images), 0.07 with the wrong one.
  const auto model0 = camera::makeCameraModel(calibrations[0]);
  const auto model1 = camera::makeCameraModel(calibrations[1]);
  for (const std::size_t b : {1u, 4u, 10u}) {
    const auto [fraction, compared] =
        depthAgreement(*model0, depths[0][0], lists[0][0].T_wc, *model0, depths[0][b], lists[0][b].T_wc);
    EXPECT_GT(compared, 1000) << b;
    EXPECT_GT(fraction, 0.9) << "cam0 frame 0 -> " << b << " over " << compared << " pixels";
  }
  const auto [stereo, stereo_compared] =
      depthAgreement(*model0, depths[0][5], lists[0][5].T_wc, *model1, depths[1][5], lists[1][5].T_wc);
  EXPECT_GT(stereo_compared, 1000);
  EXPECT_GT(stereo, 0.9) << "cam0 -> cam1, frame 5";
  const auto [wrong, wrong_compared] =
      depthAgreement(*model0, depths[0][0], lists[0][0].T_wc, *model0, depths[0][10], lists[0][0].T_wc);
  EXPECT_GT(wrong_compared, 1000);
  EXPECT_LT(wrong, 0.5) << "frame 0 -> 10 with frame 0's pose";
}

/// A suite entry: the tiny config indented under a list item with a name.
std::string suiteEntry(const std::string& name, const std::string& preset, int seed) {
  std::string entry = fmt::format("  - name: {}\n    seed: {}\n    duration_s: 0.2\n", name, seed);
  std::stringstream lines(tinyConfig(preset));
  std::string line;
  while (std::getline(lines, line)) entry += "    " + line + "\n";
  return entry;
}

TEST(SimCommand, SuiteGeneratesEverySequenceAndSkipsFinishedOnes) {
  const fs::path dir = test::scratchDir("out");
  test::writeText(dir / "suite.yaml",
                  "description: tiny\nsequences:\n" + suiteEntry("one", "normal", 1) + suiteEntry("two", "dark", 2));
  const std::string command = fmt::format("--suite {} --out {}", (dir / "suite.yaml").string(), (dir / "s").string());
  runSim(command);
  for (const std::string name : {"one", "two"}) {
    const EurocDataset dataset(dir / "s" / name);
    EXPECT_EQ(dataset.frames().size(), 5u) << name;
  }
  const std::string again = runSim(command);
  EXPECT_NE(again.find("one is up to date"), std::string::npos) << again;
  EXPECT_NE(again.find("two is up to date"), std::string::npos) << again;
  // --only picks sequences, and names it does not know are errors.
  const auto unknown =
      test::runCommand(fmt::format("{} sim {} --only three", test::supervinsBinary().string(), command));
  EXPECT_EQ(unknown.exit_code, 1);
  EXPECT_NE(unknown.output.find("three"), std::string::npos) << unknown.output;
  // Two sequences with one name are an error naming the entry.
  test::writeText(dir / "twice.yaml", "sequences:\n" + suiteEntry("one", "normal", 1) + suiteEntry("one", "dark", 2));
  const auto twice = test::runCommand(fmt::format("{} sim --suite {} --out {}", test::supervinsBinary().string(),
                                                  (dir / "twice.yaml").string(), (dir / "t").string()));
  EXPECT_EQ(twice.exit_code, 1);
  EXPECT_NE(twice.output.find("sequences[1].name"), std::string::npos) << twice.output;
}

TEST(SimCommand, TheBenchmarkSuiteIsValid) {
  // bench/suites/sim.yaml parses, has at least 8 sequences of 60 s covering every preset on
  // Vicon-room and machine-hall motion, each with its own name and an explicit seed.
  const auto suite = loadSimSuite(test::sourceDir() / "bench" / "suites" / "sim.yaml");
  ASSERT_GE(suite.size(), 8u);
  std::set<std::string> v_presets, mh_presets;
  for (const auto& s : suite) {
    EXPECT_EQ(s.config.duration_s, 60.0) << s.name;
    EXPECT_EQ(s.config.motion.trajectory.rfind("euroc:", 0), 0u) << s.name << ": motion from real EuRoC ground truth";
    const bool machine_hall = s.config.motion.trajectory.find("MH_") != std::string::npos;
    (machine_hall ? mh_presets : v_presets).insert(s.config.preset);
  }
  for (const auto& preset : presetNames()) {
    EXPECT_TRUE(v_presets.count(preset)) << preset << " on V motion";
    EXPECT_TRUE(mh_presets.count(preset)) << preset << " on MH motion";
  }
  const std::string text = test::readText(test::sourceDir() / "bench" / "suites" / "sim.yaml");
  std::size_t seeds = 0;
  for (std::size_t at = text.find("seed:"); at != std::string::npos; at = text.find("seed:", at + 1)) ++seeds;
  EXPECT_EQ(seeds, suite.size()) << "every sequence states its seed";
}

}  // namespace
}  // namespace supervins::sim
