// The bag source on bags written here message by message: what it reads (header stamps, IMU
// values, pixels of every supported encoding, stereo pairs, ground truth) and how it refuses what
// it cannot read (a missing topic, a wrong type, 16-bit images, truncated or foreign files).

#include <gtest/gtest.h>

#include <fstream>
#include <iostream>
#include <thread>

#include <geometry_msgs/PointStamped.h>
#include <geometry_msgs/TransformStamped.h>
#include <sensor_msgs/CompressedImage.h>
#include <std_msgs/String.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "bag_fixture.h"
#include "supervins/bag/bag_dataset.h"
#include "supervins/common/error.h"
#include "support/test_support.h"

namespace supervins {
namespace {

namespace fs = std::filesystem;

// The message of the InputError the call throws ("" when it throws nothing).
template <typename F>
std::string inputErrorOf(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

CameraCalibration calibrationOfSize(int width, int height) {
  CameraCalibration c;
  c.intrinsics = Eigen::Vector4d(50, 50, width / 2.0, height / 2.0);
  c.distortion = {0, 0, 0, 0};
  c.width = width;
  c.height = height;
  return c;
}

TEST(BagDataset, ReadsImuAndFramesStampedByTheirHeaders) {
  const fs::path file = test::scratchDir("plain") / "a.bag";
  {
    rosbag::Bag bag(file.string(), rosbag::bagmode::Write);
    // Bag (receive) times lag the header stamps by 7 ms, as a recording does.
    for (int i = 0; i < 40; ++i) {
      const std::int64_t t = std::int64_t{2'000'000'000} + i * std::int64_t{5'000'000};
      bag.write("/imu0", test::rosTime(t + 7'000'000), test::imuMessage(t, 0.001 * i, 9.8));
      if (i % 10 == 0)
        bag.write("/cam0/image_raw", test::rosTime(t + 7'000'000),
                  test::imageMessage(t, test::testImage(32, 24, i), "mono8"));
    }
  }
  BagDatasetOptions options;
  options.progress_interval_s = 0.0;
  const BagDataset dataset(file, options);
  ASSERT_EQ(dataset.imu().size(), 40U);
  EXPECT_EQ(dataset.imu()[3].t, 2'015'000'000);
  EXPECT_EQ(dataset.imu()[3].gyro.x(), 0.003);
  EXPECT_EQ(dataset.imu()[3].gyro.y(), 0.25);
  EXPECT_EQ(dataset.imu()[3].accel.z(), 9.8);
  ASSERT_EQ(dataset.frames().size(), 4U);
  EXPECT_EQ(dataset.frames()[1].t, 2'050'000'000);
  EXPECT_FALSE(dataset.isStereo());
  EXPECT_FALSE(dataset.shipsCalibration());
  // Without calibration the images' size stands in.
  EXPECT_EQ(dataset.cam0().width, 32);
  EXPECT_EQ(dataset.cam0().height, 24);
  EXPECT_NEAR(dataset.imuCalibration().rate_hz, 200.0, 1e-9);
  const cv::Mat image = dataset.loadFrameImage(dataset.frames()[2], 0, calibrationOfSize(32, 24));
  EXPECT_EQ(cv::norm(image, test::testImage(32, 24, 20), cv::NORM_INF), 0.0);
  // Frames are named after the bag, the topic and the time, for messages.
  EXPECT_NE(dataset.frames()[2].left.string().find("a.bag:/cam0/image_raw@2.1"), std::string::npos)
      << dataset.frames()[2].left;
  // The stream merges them in time order, IMU first at equal stamps.
  auto stream = dataset.stream();
  auto first = stream.next();
  ASSERT_TRUE(first);
  EXPECT_TRUE(std::holds_alternative<ImuSample>(*first));
  auto second = stream.next();
  ASSERT_TRUE(second);
  EXPECT_TRUE(std::holds_alternative<CameraFrameRef>(*second));
}

TEST(BagDataset, ColourBayerAndCompressedImagesBecomeGrey) {
  const fs::path file = test::scratchDir("encodings") / "a.bag";
  const cv::Mat grey = test::testImage(40, 30, 5);
  cv::Mat bgr;
  cv::Mat channels[3] = {grey, 255 - grey, grey / 2};
  cv::merge(channels, 3, bgr);
  cv::Mat expected_colour;
  cv::cvtColor(bgr, expected_colour, cv::COLOR_BGR2GRAY);
  const std::vector<std::string> encodings = {"mono8", "8UC1", "bgr8", "rgb8", "bayer_rggb8"};
  {
    rosbag::Bag bag(file.string(), rosbag::bagmode::Write);
    for (std::size_t i = 0; i < encodings.size(); ++i) {
      const std::int64_t t = 1'000'000'000 + static_cast<std::int64_t>(i) * 50'000'000;
      const bool colour = encodings[i] == "bgr8" || encodings[i] == "rgb8";
      // Each topic has one encoding; one bag per topic keeps the cases apart.
      bag.write("/cam_" + std::to_string(i), test::rosTime(t),
                test::imageMessage(t, colour ? bgr : grey, encodings[i]));
    }
    sensor_msgs::CompressedImage png;
    png.header.stamp = test::rosTime(1'000'000'000);
    png.format = "mono8; png compressed ";
    cv::imencode(".png", grey, png.data);
    bag.write("/cam_png", png.header.stamp, png);
  }
  for (std::size_t i = 0; i < encodings.size(); ++i) {
    SCOPED_TRACE(encodings[i]);
    BagDatasetOptions options;
    options.topics.image0 = "/cam_" + std::to_string(i);
    options.require_imu = false;
    options.progress_interval_s = 0.0;
    const BagDataset dataset(file, options);
    EXPECT_EQ(dataset.image0Encoding(), encodings[i]);
    const cv::Mat image = dataset.loadFrameImage(dataset.frames().at(0), 0, calibrationOfSize(40, 30));
    ASSERT_EQ(image.type(), CV_8UC1);
    if (encodings[i] == "bayer_rggb8") {
      cv::Mat expected;
      cv::cvtColor(grey, expected, cv::COLOR_BayerBG2GRAY);
      EXPECT_EQ(cv::norm(image, expected, cv::NORM_INF), 0.0);
    } else {
      const bool colour = encodings[i] == "bgr8" || encodings[i] == "rgb8";
      EXPECT_EQ(cv::norm(image, colour ? expected_colour : grey, cv::NORM_INF), 0.0);
    }
  }
  BagDatasetOptions options;
  options.topics.image0 = "/cam_png";
  options.require_imu = false;
  options.progress_interval_s = 0.0;
  const BagDataset compressed(file, options);
  EXPECT_EQ(compressed.cam0().width, 40);  // decoded once to learn the size
  const cv::Mat image = compressed.loadFrameImage(compressed.frames().at(0), 0, calibrationOfSize(40, 30));
  EXPECT_EQ(cv::norm(image, grey, cv::NORM_INF), 0.0);
  // The wrong size for the calibration is a fault the run counts, naming the sizes.
  const LoadedImage wrong = compressed.tryLoadFrameImage(compressed.frames().at(0), 0, calibrationOfSize(80, 60));
  EXPECT_EQ(wrong.fault, ImageFault::kWrongSize);
  EXPECT_NE(wrong.message.find("40x30"), std::string::npos) << wrong.message;
}

TEST(BagDataset, SixteenBitImagesAreRefusedNamingTheTopicAndEncoding) {
  const fs::path file = test::scratchDir("mono16") / "a.bag";
  {
    rosbag::Bag bag(file.string(), rosbag::bagmode::Write);
    cv::Mat deep;
    test::testImage(32, 24, 1).convertTo(deep, CV_16UC1, 256.0);
    bag.write("/imu0", test::rosTime(1'000'000'000), test::imuMessage(1'000'000'000, 0, 9.8));
    bag.write("/cam0/image_raw", test::rosTime(1'000'000'000), test::imageMessage(1'000'000'000, deep, "mono16"));
  }
  const std::string message = inputErrorOf([&] { BagDataset dataset(file); });
  EXPECT_NE(message.find("/cam0/image_raw"), std::string::npos) << message;
  EXPECT_NE(message.find("'mono16'"), std::string::npos) << message;
  EXPECT_NE(message.find("mono8"), std::string::npos) << message;  // says what would do
}

TEST(BagDataset, AMissingTopicIsAnErrorListingTheBagsTopicsAndTypes) {
  const fs::path file = test::scratchDir("missing") / "a.bag";
  test::writeSimpleBag(file, 3, false);
  BagDatasetOptions options;
  options.topics.image0 = "/camera/left/image_raw";
  const std::string message = inputErrorOf([&] { BagDataset dataset(file, options); });
  EXPECT_NE(message.find("a.bag"), std::string::npos) << message;
  EXPECT_NE(message.find("'/camera/left/image_raw'"), std::string::npos) << message;
  EXPECT_NE(message.find("image0_topic"), std::string::npos) << message;
  EXPECT_NE(message.find("/cam0/image_raw (sensor_msgs/Image, 3 messages)"), std::string::npos) << message;
  EXPECT_NE(message.find("/imu0 (sensor_msgs/Imu, 31 messages)"), std::string::npos) << message;

  BagDatasetOptions no_imu;
  no_imu.topics.imu = "/imu";
  const std::string imu_message = inputErrorOf([&] { BagDataset dataset(file, no_imu); });
  EXPECT_NE(imu_message.find("'/imu'"), std::string::npos) << imu_message;
  EXPECT_NE(imu_message.find("imu_topic"), std::string::npos) << imu_message;

  // A topic of the wrong type says what it carries.
  BagDatasetOptions swapped;
  swapped.topics.image0 = "/imu0";
  const std::string type_message = inputErrorOf([&] { BagDataset dataset(file, swapped); });
  EXPECT_NE(type_message.find("carries sensor_msgs/Imu"), std::string::npos) << type_message;
}

TEST(BagDataset, TruncatedCorruptAndForeignFilesAreInputErrors) {
  const fs::path dir = test::scratchDir("broken");
  const fs::path good = dir / "good.bag";
  test::writeSimpleBag(good, 10, true);
  const std::string bytes = test::readText(good);
  ASSERT_GT(bytes.size(), 10000U);

  // Truncated: the recording stopped before the index was written.
  const fs::path truncated = dir / "truncated.bag";
  test::writeText(truncated, bytes.substr(0, bytes.size() / 2));
  const std::string t_message = inputErrorOf([&] { BagDataset dataset(truncated); });
  EXPECT_NE(t_message.find("truncated.bag"), std::string::npos) << t_message;
  EXPECT_NE(t_message.find("reindex"), std::string::npos) << t_message;

  // Not a bag at all.
  const fs::path foreign = dir / "foreign.bag";
  test::writeText(foreign, "#ROSBAG V1.2\nthis is not a bag\n" + std::string(2000, 'x'));
  EXPECT_NE(inputErrorOf([&] { BagDataset dataset(foreign); }).find("foreign.bag"), std::string::npos);
  const fs::path empty = dir / "empty.bag";
  test::writeText(empty, "");
  EXPECT_NE(inputErrorOf([&] { BagDataset dataset(empty); }).find("empty.bag"), std::string::npos);
  EXPECT_NE(inputErrorOf([&] { BagDataset dataset(dir / "absent.bag"); }).find("does not exist"), std::string::npos);

  // Corrupt records in the middle: bytes overwritten after the header. The format has no
  // checksums, so damaged pixels cannot be told from good ones; damaged records must make the bag
  // an InputError or its frames faults, never a crash.
  std::string damaged = bytes;
  for (std::size_t i = bytes.size() / 3; i < bytes.size() / 3 + 4000; ++i) damaged[i] = static_cast<char>(i * 131);
  const fs::path corrupt = dir / "corrupt.bag";
  test::writeText(corrupt, damaged);
  try {
    BagDatasetOptions options;
    options.progress_interval_s = 0.0;
    const BagDataset dataset(corrupt, options);
    std::size_t faults = 0;
    for (const CameraFrameRef& f : dataset.frames()) {
      const LoadedImage loaded = dataset.tryLoadFrameImage(f, 0, calibrationOfSize(64, 48));
      if (loaded.fault != ImageFault::kNone) {
        ++faults;
        EXPECT_FALSE(loaded.message.empty());
      }
    }
    std::cout << "corrupt.bag opened: " << dataset.frames().size() << " frames, " << faults << " of them faults\n";
  } catch (const InputError& e) {
    std::cout << "corrupt.bag refused: " << e.what() << "\n";
    EXPECT_NE(std::string(e.what()).find("corrupt.bag"), std::string::npos) << e.what();
  }
}

TEST(BagDataset, OutOfOrderAndRepeatedStampsAreSkippedAndCounted) {
  const fs::path file = test::scratchDir("order") / "a.bag";
  {
    rosbag::Bag bag(file.string(), rosbag::bagmode::Write);
    // IMU stamps 0, 5, 10, 10 (repeat), 3 (back in time), 15 ms; frames at 0, 0 (repeat), 50 ms.
    const std::vector<std::int64_t> imu = {0, 5, 10, 10, 3, 15};
    for (std::size_t i = 0; i < imu.size(); ++i)
      bag.write("/imu0", test::rosTime(1'000'000'000 + static_cast<std::int64_t>(i)),
                test::imuMessage(1'000'000'000 + imu[i] * 1'000'000, static_cast<double>(i), 9.8));
    for (const std::int64_t t : {0, 0, 50})
      bag.write("/cam0/image_raw", test::rosTime(1'000'000'000 + t * 1'000'000 + 1),
                test::imageMessage(1'000'000'000 + t * 1'000'000, test::testImage(16, 16, 0), "mono8"));
  }
  BagDatasetOptions options;
  options.progress_interval_s = 0.0;
  const BagDataset dataset(file, options);
  ASSERT_EQ(dataset.imu().size(), 4U);
  EXPECT_EQ(dataset.imu()[3].gyro.x(), 5.0);  // the 15 ms sample, the sixth message
  EXPECT_EQ(dataset.readCounts().imu_out_of_order, 2U);
  EXPECT_EQ(dataset.frames().size(), 2U);
  EXPECT_EQ(dataset.readCounts().frames_out_of_order, 1U);
  for (std::size_t i = 1; i < dataset.imu().size(); ++i) EXPECT_GT(dataset.imu()[i].t, dataset.imu()[i - 1].t);
}

TEST(BagDataset, StereoPairsWithinAMillisecondAndCountsTheRest) {
  const fs::path file = test::scratchDir("stereo") / "a.bag";
  {
    rosbag::Bag bag(file.string(), rosbag::bagmode::Write);
    bag.write("/imu0", test::rosTime(1'000'000'000), test::imuMessage(1'000'000'000, 0, 9.8));
    for (int k = 0; k < 6; ++k) {
      const std::int64_t t = 1'000'000'000 + k * 50'000'000;
      bag.write("/cam0/image_raw", test::rosTime(t), test::imageMessage(t, test::testImage(16, 16, k), "mono8"));
      // Right images 0.4 ms late; frame 2 has none, and one lone right image sits between 4 and 5.
      if (k != 2)
        bag.write("/cam1/image_raw", test::rosTime(t + 400'000),
                  test::imageMessage(t + 400'000, test::testImage(16, 16, 100 + k), "mono8"));
      if (k == 4)
        bag.write("/cam1/image_raw", test::rosTime(t + 25'000'000),
                  test::imageMessage(t + 25'000'000, test::testImage(16, 16, 99), "mono8"));
    }
  }
  BagDatasetOptions options;
  options.progress_interval_s = 0.0;
  BagDataset dataset(file, options);
  ASSERT_EQ(dataset.frames().size(), 6U);
  EXPECT_FALSE(dataset.frames()[2].right.has_value());
  EXPECT_TRUE(dataset.frames()[3].right.has_value());
  EXPECT_EQ(dataset.readCounts().cam0_without_partner, 1U);
  EXPECT_EQ(dataset.readCounts().cam1_without_partner, 1U);
  // Stereo once a calibration for cam1 is given.
  EXPECT_FALSE(dataset.isStereo());
  dataset.useCalibration(calibrationOfSize(16, 16), calibrationOfSize(16, 16));
  ASSERT_TRUE(dataset.isStereo());
  const cv::Mat right = dataset.loadFrameImage(dataset.frames()[5], 1, *dataset.cam1());
  EXPECT_EQ(cv::norm(right, test::testImage(16, 16, 105), cv::NORM_INF), 0.0);

  // Monocular on request: no right images.
  options.use_cam1 = false;
  const BagDataset mono(file, options);
  for (const CameraFrameRef& f : mono.frames()) EXPECT_FALSE(f.right.has_value());
}

TEST(BagDataset, GroundTruthFromATopicOrTheNamedOne) {
  const fs::path file = test::scratchDir("gt") / "a.bag";
  test::writeSimpleBag(file, 3, false);
  {
    rosbag::Bag bag(file.string(), rosbag::bagmode::Append);
    for (int i = 0; i < 5; ++i) {
      const std::int64_t t = 1'000'000'000 + i * 10'000'000;
      geometry_msgs::TransformStamped vicon;
      vicon.header.stamp = test::rosTime(t);
      vicon.transform.translation.x = 0.1 * i;
      vicon.transform.rotation.w = 2.0;  // not normalised: the reader normalises
      bag.write("/vicon/firefly_sbx/firefly_sbx", vicon.header.stamp, vicon);
      geometry_msgs::PointStamped leica;
      leica.header.stamp = test::rosTime(t);
      leica.point.y = -0.2 * i;
      bag.write("/leica/position", leica.header.stamp, leica);
    }
  }
  BagDatasetOptions options;
  options.progress_interval_s = 0.0;
  const BagDataset found(file, options);
  EXPECT_EQ(found.groundTruthTopic(), "/vicon/firefly_sbx/firefly_sbx");  // TransformStamped first
  ASSERT_TRUE(found.groundTruth());
  ASSERT_EQ(found.groundTruth()->size(), 5U);
  EXPECT_DOUBLE_EQ((*found.groundTruth())[3].pose.p.x(), 0.3);
  EXPECT_DOUBLE_EQ((*found.groundTruth())[3].pose.q.w(), 1.0);

  options.topics.ground_truth = "/leica/position";
  const BagDataset leica(file, options);
  ASSERT_TRUE(leica.groundTruth());
  EXPECT_DOUBLE_EQ((*leica.groundTruth())[2].pose.p.y(), -0.4);

  options.topics.ground_truth = "/vrpn/pose";
  const std::string message = inputErrorOf([&] { BagDataset dataset(file, options); });
  EXPECT_NE(message.find("'/vrpn/pose'"), std::string::npos) << message;
  EXPECT_NE(message.find("/leica/position (geometry_msgs/PointStamped"), std::string::npos) << message;
}

TEST(BagDataset, TwoThreadsReadImagesAtOnce) {
  // The front end and the loop closure read frames concurrently in a threaded run.
  const fs::path file = test::scratchDir("threads") / "a.bag";
  test::writeSimpleBag(file, 40, true);
  BagDatasetOptions options;
  options.progress_interval_s = 0.0;
  const BagDataset dataset(file, options);
  const CameraCalibration c = calibrationOfSize(64, 48);
  std::vector<int> wrong(2, 0);
  const auto read = [&](int camera) {
    for (int pass = 0; pass < 3; ++pass)
      for (const CameraFrameRef& f : dataset.frames()) {
        const cv::Mat image =
            camera == 0 || !f.right ? dataset.loadFrameImage(f, 0, c) : dataset.loadFrameImage(f, 1, c);
        const int seed = 2 * static_cast<int>(f.index) + (camera == 1 && f.right ? 1 : 0);
        if (cv::norm(image, test::testImage(64, 48, seed), cv::NORM_INF) != 0.0) ++wrong[camera];
      }
  };
  std::thread a(read, 0);
  std::thread b(read, 1);
  a.join();
  b.join();
  EXPECT_EQ(wrong[0], 0);
  EXPECT_EQ(wrong[1], 0);
}

}  // namespace
}  // namespace supervins
