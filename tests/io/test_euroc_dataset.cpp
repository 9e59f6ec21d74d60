#include <gtest/gtest.h>

#include <stdexcept>
#include <variant>

#include "io/euroc_fixture.h"
#include "supervins/io/euroc_dataset.h"
#include "support/test_support.h"

namespace supervins {
namespace {

TEST(EurocDataset, CameraOnlyFolderOpensWhenTheImuIsNotRequired) {
  // Like ../shared/data/real/euroc_MH05_clip_10s: cam0 and ground truth, no imu0/.
  const auto root = test::writeTinyEuroc(test::scratchDir("camera_only"));
  std::filesystem::remove_all(root / "mav0" / "imu0");
  try {
    const EurocDataset required(root);
    ADD_FAILURE() << "a folder without imu0 opened by default";
  } catch (const std::runtime_error& e) {  // ConfigError for the missing imu0/sensor.yaml
    EXPECT_NE(std::string(e.what()).find("imu0"), std::string::npos) << e.what();
  }
  EurocDatasetOptions options;
  options.require_imu = false;
  const EurocDataset dataset(root, options);
  EXPECT_EQ(dataset.frames().size(), 4u);
  EXPECT_TRUE(dataset.imu().empty());
  EXPECT_TRUE(dataset.groundTruth().has_value());
  // imu0 is still read when it is there.
  const auto with_imu = test::writeTinyEuroc(test::scratchDir("camera_only_with_imu"));
  EXPECT_EQ(EurocDataset(with_imu, options).imu().size(), 40u);
}

TEST(EurocDataset, ReadsTinyFolderInTimeOrder) {
  const auto root = test::writeTinyEuroc(test::scratchDir("tiny"));
  const EurocDataset dataset(root);
  EXPECT_TRUE(dataset.isStereo());
  ASSERT_EQ(dataset.frames().size(), 4u);
  EXPECT_TRUE(dataset.frames()[0].right.has_value());
  EXPECT_EQ(dataset.imu().size(), 40u);
  ASSERT_TRUE(dataset.groundTruth().has_value());
  EXPECT_EQ(dataset.groundTruth()->size(), 4u);
  EXPECT_DOUBLE_EQ(dataset.cam0().intrinsics[0], 10.0);
  EXPECT_DOUBLE_EQ(dataset.imuCalibration().accelerometer_random_walk, 3e-3);

  auto stream = dataset.stream();
  TimestampNs previous = std::numeric_limits<TimestampNs>::min();
  std::size_t imu = 0;
  std::size_t frames = 0;
  while (auto event = stream.next()) {
    const TimestampNs t = std::visit([](const auto& e) { return e.t; }, *event);
    EXPECT_GE(t, previous);
    previous = t;
    if (std::holds_alternative<ImuSample>(*event)) {
      ++imu;
    } else {
      // Every IMU sample up to the frame's time has been delivered before it.
      const auto& frame = std::get<CameraFrameRef>(*event);
      std::size_t expected = 0;
      for (const auto& s : dataset.imu()) expected += s.t <= frame.t ? 1 : 0;
      EXPECT_EQ(imu, expected);
      ++frames;
      const cv::Mat image = dataset.loadImage(frame.left, dataset.cam0());
      EXPECT_EQ(image.cols, 16);
      EXPECT_EQ(image.type(), CV_8UC1);
    }
  }
  EXPECT_EQ(imu, 40u);
  EXPECT_EQ(frames, 4u);
}

TEST(EurocDataset, MonocularWhenAskedOrWithoutCam1) {
  const auto root = test::writeTinyEuroc(test::scratchDir("tiny"));
  EurocDatasetOptions options;
  options.use_cam1 = false;
  EXPECT_FALSE(EurocDataset(root, options).isStereo());
  test::TinyEurocOptions mono;
  mono.stereo = false;
  const auto root2 = test::writeTinyEuroc(test::scratchDir("mono"), mono);
  EXPECT_FALSE(EurocDataset(root2).isStereo());
}

TEST(EurocDataset, ReadsTheRealV101Clip) {
  SUPERVINS_REQUIRE_SHARED(clip, "data/real/kimera_micro_euroc_V1_01");
  SUPERVINS_REQUIRE_SHARED(gt, "data/real/openvins_euroc_groundtruth/V1_01_easy_original.txt");
  EurocDatasetOptions options;
  options.ground_truth_file = gt;
  const EurocDataset dataset(clip, options);
  // cam1/data.csv lists 99 rows for 95 images: the 4 without a file are skipped.
  EXPECT_EQ(dataset.frames().size(), 95u);
  std::size_t stereo = 0;
  for (const auto& f : dataset.frames()) stereo += f.right ? 1 : 0;
  EXPECT_EQ(stereo, 95u);
  EXPECT_EQ(dataset.imu().size(), 29120u);
  EXPECT_EQ(dataset.frames().front().t, 1403715273262142976);
  EXPECT_EQ(dataset.cam0().width, 752);
  EXPECT_NEAR(dataset.cam0().intrinsics[0], 458.654, 1e-12);
  EXPECT_NEAR(dataset.cam0().distortion[0], -0.28340811, 1e-12);
  EXPECT_NEAR(dataset.cam0().T_B_S.translation().x(), -0.0216401454975, 1e-12);
  EXPECT_NEAR(dataset.imuCalibration().gyroscope_noise_density, 1.6968e-04, 1e-12);
  // This ground truth starts about a second after the first image.
  ASSERT_TRUE(dataset.groundTruth().has_value());
  EXPECT_GT(dataset.groundTruth()->front().pose.t, dataset.frames().front().t);
  const cv::Mat image = dataset.loadImage(dataset.frames()[10].left, dataset.cam0());
  EXPECT_EQ(image.rows, 480);
  EXPECT_EQ(image.type(), CV_8UC1);
}

TEST(EurocDataset, ReadsGroundTruthInEurocCsvForm) {
  SUPERVINS_REQUIRE_SHARED(clip, "data/real/kimera_micro_euroc_V1_01");
  SUPERVINS_REQUIRE_SHARED(gt, "data/real/openvins_euroc_groundtruth/V1_01_easy.csv");
  EurocDatasetOptions options;
  options.ground_truth_file = gt;
  const EurocDataset dataset(clip, options);
  ASSERT_TRUE(dataset.groundTruth().has_value());
  EXPECT_EQ(dataset.groundTruth()->front().pose.t, dataset.frames().front().t);
  EXPECT_TRUE(dataset.groundTruth()->front().has_velocity_and_biases);
}

TEST(EurocDataset, ReadsTheRealImuClip) {
  SUPERVINS_REQUIRE_SHARED(gt, "data/real/kimera_online_alignment_V1_02_40s/mav0/gt0/data.csv");
  const auto states = readEurocStates(gt);
  EXPECT_EQ(states.size(), 3340u);
}

}  // namespace
}  // namespace supervins
