#pragma once
// A ROS 1 bag as a dataset source, read with the rosbag_storage C++ API (no ROS master, no
// `rosbag play`): the same DatasetSource the EuRoC/ASL folder is, so that `run`, `sweep`,
// `dataset-info` and `vocab train` read either.
//
// Opening reads the bag once: every IMU message (sensor_msgs/Imu), the header of every image
// message (sensor_msgs/Image or sensor_msgs/CompressedImage; the pixels stay in the bag and are
// read when a frame is asked for), the ground truth, and the calibration a converted bag
// carries (bag_layout.h). Time stamps are the messages' header stamps, as VINS-Fusion uses them.
//
// Bad input: a topic the bag lacks, a topic of the wrong type, an unsupported image encoding,
// or a bag that cannot be read (truncated, unindexed, corrupt) is an InputError naming the file
// (and the topic, with the bag's topics and types listed). Messages out of time order or with a
// repeated stamp are skipped, counted and logged once, as the estimator would drop them.

#include <cstddef>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "supervins/io/dataset_source.h"

namespace supervins {

struct BagTopics {
  std::string imu = "/imu0";
  std::string image0 = "/cam0/image_raw";
  std::string image1 = "/cam1/image_raw";
  /// Empty: look for one (convert's /supervins/ground_truth first, then any
  /// geometry_msgs/TransformStamped, PoseStamped, PointStamped or nav_msgs/Odometry topic).
  std::string ground_truth;
};

struct BagDatasetOptions {
  BagTopics topics;
  /// Ground truth to use instead of the bag's (EuRoC CSV or TUM).
  std::optional<std::filesystem::path> ground_truth_file;
  /// Read image1 when the bag has it (stereo). Off: monocular.
  bool use_cam1 = true;
  /// Require the IMU topic. Off: a camera-only bag opens with no IMU samples.
  bool require_imu = true;
  /// Wall-clock seconds between progress lines while the bag is read (spdlog info); <= 0: none.
  double progress_interval_s = 2.0;
};

/// One topic of a bag, for messages and `dataset-info`.
struct BagTopicInfo {
  std::string topic;
  std::string type;
  std::size_t messages = 0;
};

/// What reading the bag skipped, by reason (each also logged once).
struct BagReadCounts {
  std::size_t imu_out_of_order = 0;      ///< IMU stamp not after the previous one (repeats included)
  std::size_t frames_out_of_order = 0;   ///< image stamp not after the previous one on its topic
  std::size_t cam1_without_partner = 0;  ///< image1 messages with no image0 at the same time
  std::size_t cam0_without_partner = 0;  ///< image0 messages used as monocular frames
};

class BagDataset : public DatasetSource {
 public:
  /// Throws InputError for a bag that cannot be read or lacks the image0 (or IMU) topic.
  BagDataset(const std::filesystem::path& file, const BagDatasetOptions& options = {});
  ~BagDataset() override;

  const std::filesystem::path& file() const;
  const std::vector<BagTopicInfo>& topics() const;
  const BagReadCounts& readCounts() const;
  /// The ground truth's topic (empty: none, or read from options.ground_truth_file).
  const std::string& groundTruthTopic() const;
  /// The image encoding (Image) or format (CompressedImage) of image0's first message.
  const std::string& image0Encoding() const;
  /// The sensor.yaml text a converted bag carries for "cam0", "cam1" or "imu0" (empty: none).
  std::string calibrationText(const std::string& sensor) const;

  /// The calibration of a bag that carries none (shipsCalibration() false), from the config:
  /// until then cam0()/cam1() give only the images' size and the bag is monocular. cam1 is used
  /// when the bag has image1 frames. Ignored for a bag that carries its calibration.
  void useCalibration(const CameraCalibration& cam0, const std::optional<CameraCalibration>& cam1);

  std::string name() const override;
  const CameraCalibration& cam0() const override;
  const std::optional<CameraCalibration>& cam1() const override;
  const ImuCalibration& imuCalibration() const override;
  bool shipsCalibration() const override;
  const std::vector<CameraFrameRef>& frames() const override;
  const std::vector<ImuSample>& imu() const override;
  std::size_t missingImages() const override { return 0; }
  const std::optional<std::vector<GroundTruthState>>& groundTruth() const override;
  /// Reads the message from the bag (one reader at a time: the bag API is not thread-safe).
  LoadedImage tryLoadFrameImage(const CameraFrameRef& frame, int camera,
                                const CameraCalibration& calibration) const override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace supervins
