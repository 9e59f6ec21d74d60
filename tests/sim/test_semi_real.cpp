// `supervins add-imu` / addSyntheticImu: a real-like folder (cam0 + ground truth, no IMU) gets a
// synthetic imu0 at 200 Hz covering the images; integrating the noise-free IMU reproduces the
// ground-truth motion; the output says the IMU is synthetic; missing or too short ground truth
// fails naming the file. On the real MH_05 clip (../shared) the command itself.

#include <cmath>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "supervins/common/error.h"
#include "supervins/common/so3.h"
#include "supervins/io/euroc_dataset.h"
#include "supervins/io/euroc_sensor_yaml.h"
#include "supervins/io/trajectory_io.h"
#include "supervins/sim/procedural_path.h"
#include "supervins/sim/semi_real.h"
#include "support/test_support.h"

namespace supervins::sim {
namespace {

namespace fs = std::filesystem;

constexpr TimestampNs kStart = 1'403'638'536'000'000'000;
constexpr TimestampNs kCameraPeriod = 50'000'000;  // 20 Hz

/// A folder like ../shared/data/real/euroc_MH05_clip_10s: `frames` tiny cam0 images from 1 s
/// into a procedural flight, its 200 Hz ground truth from `gt_from_s` to `gt_to_s`, no imu0.
fs::path makeCameraOnlyFolder(const std::string& name, int frames, double gt_from_s, double gt_to_s) {
  const fs::path root = test::scratchDir(name);
  const fs::path mav0 = root / "mav0";
  CameraCalibration cam;
  cam.intrinsics = {40.0, 40.0, 16.0, 12.0};
  cam.distortion = {0.0, 0.0, 0.0, 0.0};
  cam.width = 32;
  cam.height = 24;
  cam.rate_hz = 20.0;
  writeCameraSensorYaml(mav0 / "cam0" / "sensor.yaml", cam, "test camera");
  fs::create_directories(mav0 / "cam0" / "data");
  std::string list = "#timestamp [ns],filename\n";
  const TimestampNs first = kStart + 1'000'000'000;
  for (int f = 0; f < frames; ++f) {
    const TimestampNs t = first + f * kCameraPeriod;
    cv::imwrite((mav0 / "cam0" / "data" / fmt::format("{}.png", t)).string(),
                cv::Mat(cam.height, cam.width, CV_8UC1, cv::Scalar(10 * f)));
    list += fmt::format("{},{}.png\n", t, t);
  }
  test::writeText(mav0 / "cam0" / "data.csv", list);
  const Trajectory path = proceduralTrajectory(6.0, kStart);
  std::vector<GroundTruthState> states;
  for (const auto& pose : path) {
    const double t = toSeconds(pose.t - kStart);
    if (t < gt_from_s - 1e-9 || t > gt_to_s + 1e-9) continue;
    GroundTruthState s;
    s.pose = pose;
    states.push_back(s);
  }
  writeEurocStates(mav0 / "state_groundtruth_estimate0" / "data.csv", states);
  return root;
}

/// Strapdown integration (trapezoid, as test_imu_synthesis) of `imu` from the ground truth's
/// state at the first sample (velocity by central differences of the ground-truth positions);
/// the errors against the ground truth after `seconds`.
struct IntegrationErrors {
  double rotation_deg = 0.0;
  double position_m = 0.0;
};
IntegrationErrors integrateAgainstGroundTruth(const std::vector<ImuSample>& imu, const Trajectory& gt, double gravity,
                                              double seconds) {
  const auto at = [&gt](TimestampNs t) {
    const auto it =
        std::lower_bound(gt.begin(), gt.end(), t, [](const StampedPose& p, TimestampNs time) { return p.t < time; });
    return it;
  };
  const auto k0 = at(imu.front().t);
  EXPECT_EQ(k0->t, imu.front().t) << "the test expects ground truth on the IMU grid";
  const double h = toSeconds((k0 + 1)->t - k0->t);
  Eigen::Vector3d v = ((k0 + 1)->p - (k0 - 1)->p) / (2.0 * h);
  Eigen::Vector3d p = k0->p;
  Eigen::Quaterniond q = k0->q;
  const Eigen::Vector3d g(0.0, 0.0, -gravity);
  std::size_t k = 0;
  const TimestampNs end = imu.front().t + fromSeconds(seconds);
  for (; k + 1 < imu.size() && imu[k + 1].t <= end; ++k) {
    const double dt = toSeconds(imu[k + 1].t - imu[k].t);
    const Eigen::Quaterniond q1 =
        (q * so3::exp(Eigen::Vector3d(0.5 * dt * (imu[k].gyro + imu[k + 1].gyro)))).normalized();
    const Eigen::Vector3d a0 = q * imu[k].accel + g;
    const Eigen::Vector3d a1 = q1 * imu[k + 1].accel + g;
    p += dt * v + dt * dt * (2.0 * a0 + a1) / 6.0;
    v += 0.5 * dt * (a0 + a1);
    q = q1;
  }
  const auto k1 = at(imu[k].t);
  EXPECT_EQ(k1->t, imu[k].t);
  return {so3::angleBetween(q, k1->q) * 180.0 / M_PI, (p - k1->p).norm()};
}

TEST(SemiReal, AddsA200HzImuCoveringTheImagesMarkedSynthetic) {
  const fs::path source = makeCameraOnlyFolder("semi_real_source", 20, 0.0, 3.0);
  const fs::path out = test::scratchDir("semi_real_out");
  SemiRealOptions options;
  const SemiRealSummary summary = addSyntheticImu(source, out, options);

  const EurocDataset dataset(out);  // requires imu0, as `supervins run` does
  ASSERT_EQ(dataset.frames().size(), 20u);
  EXPECT_EQ(summary.images_linked + summary.images_copied, 20u);
  const auto& imu = dataset.imu();
  ASSERT_EQ(imu.size(), summary.imu_samples);
  for (std::size_t k = 1; k < imu.size(); ++k) ASSERT_EQ(imu[k].t - imu[k - 1].t, 5'000'000) << "sample " << k;
  EXPECT_EQ(imu.front().t, dataset.frames().front().t - fromSeconds(options.lead_s));
  EXPECT_GE(imu.back().t, dataset.frames().back().t + fromSeconds(options.lead_s) - 5'000'000);
  EXPECT_LE(imu.back().t, dataset.frames().back().t + fromSeconds(options.lead_s));
  EXPECT_DOUBLE_EQ(dataset.imuCalibration().rate_hz, 200.0);
  EXPECT_DOUBLE_EQ(dataset.imuCalibration().gyroscope_noise_density, options.noise.gyroscope_noise_density);
  // The marker, in the calibration and beside the data.
  EXPECT_NE(test::readText(out / "mav0" / "imu0" / "sensor.yaml").find("SYNTHETIC IMU"), std::string::npos);
  ASSERT_TRUE(fs::is_regular_file(out / "SYNTHETIC_IMU.md"));
  EXPECT_NE(test::readText(out / "SYNTHETIC_IMU.md").find("SYNTHETIC"), std::string::npos);
  // The ground truth is the source's, unchanged.
  EXPECT_EQ(test::readText(out / "mav0" / "state_groundtruth_estimate0" / "data.csv"),
            test::readText(source / "mav0" / "state_groundtruth_estimate0" / "data.csv"));
  // A second run into the same folder needs --overwrite.
  EXPECT_THROW(addSyntheticImu(source, out, options), InputError);
  options.overwrite = true;
  EXPECT_NO_THROW(addSyntheticImu(source, out, options));
}

TEST(SemiReal, NoiseFreeImuIntegratesToTheGroundTruth) {
  const fs::path source = makeCameraOnlyFolder("semi_real_exact_source", 20, 0.0, 3.0);
  const fs::path out = test::scratchDir("semi_real_exact_out");
  SemiRealOptions options;
  options.noise.enabled = false;
  addSyntheticImu(source, out, options);
  const EurocDataset dataset(out);
  const Trajectory gt = readEurocTrajectory(out / "mav0" / "state_groundtruth_estimate0" / "data.csv");
  // 1 s of dead reckoning from the true state: the splines follow the smooth procedural path
  // closely, so only the integration scheme and the finite-difference start velocity err.
  const IntegrationErrors e = integrateAgainstGroundTruth(dataset.imu(), gt, options.gravity, 1.0);
  EXPECT_LT(e.rotation_deg, 0.05);
  EXPECT_LT(e.position_m, 0.005);
  // With the wrong gravity the same integration drifts by about g t^2 / 2: the check can fail.
  const IntegrationErrors wrong = integrateAgainstGroundTruth(dataset.imu(), gt, options.gravity + 0.1, 1.0);
  EXPECT_GT(wrong.position_m, 0.03);
}

TEST(SemiReal, FailsNamingTheGroundTruthFile) {
  const fs::path out = test::scratchDir("semi_real_bad_out");
  // No ground truth.
  const fs::path bare = makeCameraOnlyFolder("semi_real_no_gt", 5, 0.0, 3.0);
  fs::remove_all(bare / "mav0" / "state_groundtruth_estimate0");
  try {
    addSyntheticImu(bare, out, {});
    ADD_FAILURE() << "no ground truth was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("state_groundtruth_estimate0/data.csv"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("missing"), std::string::npos) << e.what();
  }
  // Ground truth that covers the images but not the IMU's lead before them (images from 1 s).
  const fs::path short_gt = makeCameraOnlyFolder("semi_real_short_gt", 5, 0.9, 3.0);
  try {
    addSyntheticImu(short_gt, out, {});
    ADD_FAILURE() << "too short ground truth was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("state_groundtruth_estimate0/data.csv"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("covers"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(out / "mav0"));
  // Never into the source folder.
  const fs::path ok = makeCameraOnlyFolder("semi_real_inside", 5, 0.0, 3.0);
  EXPECT_THROW(addSyntheticImu(ok, ok / "derived", {}), InputError);
}

TEST(SemiReal, CommandOnTheRealClip) {
  SUPERVINS_REQUIRE_SHARED(clip, "data/real/euroc_MH05_clip_10s");
  const fs::path out = test::scratchDir("semi_real_mh05");
  const auto result = test::runCommand(
      fmt::format("{} add-imu --dataset {} --out {}", test::supervinsBinary().string(), clip.string(), out.string()));
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_NE(result.output.find("SYNTHETIC imu0"), std::string::npos) << result.output;
  const EurocDataset dataset(out);
  EXPECT_EQ(dataset.frames().size(), 200u);
  const auto& imu = dataset.imu();
  EXPECT_LE(imu.front().t, dataset.frames().front().t);
  EXPECT_GE(imu.back().t, dataset.frames().back().t);
  EXPECT_NEAR(static_cast<double>(imu.size() - 1) / toSeconds(imu.back().t - imu.front().t), 200.0, 1e-6);

  // A folder without ground truth: exit 1, naming the file.
  const fs::path bare = test::scratchDir("semi_real_mh05_bare");
  fs::create_directories(bare / "mav0");
  fs::create_directory_symlink(clip / "mav0" / "cam0", bare / "mav0" / "cam0");
  const auto bad = test::runCommand(fmt::format("{} add-imu --dataset {} --out {}", test::supervinsBinary().string(),
                                                bare.string(), (out / "bad").string()));
  EXPECT_EQ(bad.exit_code, 1) << bad.output;
  EXPECT_NE(bad.output.find("state_groundtruth_estimate0/data.csv"), std::string::npos) << bad.output;
}

}  // namespace
}  // namespace supervins::sim
