#include "commands/dataset_source_options.h"

#include <fmt/format.h>

#include "supervins/common/error.h"
#include "supervins/config/vins_config.h"
#if SUPERVINS_WITH_ROS
#include "supervins/bag/bag_dataset.h"
#endif

namespace supervins::app {

void addDatasetSourceOptions(CLI::App& cmd, DatasetSourceArguments& args, const std::string& dataset_help) {
  auto* dataset = cmd.add_option("--dataset", args.dataset, dataset_help)->check(CLI::ExistingPath);
  auto* bag = cmd.add_option("--bag", args.bag,
                             "ROS 1 bag instead of a folder: topics from the config's imu_topic/image0_topic/"
                             "image1_topic (docs/ros.md)")
                  ->check(CLI::ExistingFile);
  dataset->excludes(bag);
  addBagTopicOptions(cmd, args, bag);
}

void addBagTopicOptions(CLI::App& cmd, DatasetSourceArguments& args, CLI::Option* bag) {
  const auto topic = [&](const char* name, std::string& value, const char* help) {
    auto* option = cmd.add_option(name, value, help)->group("Bag topics");
    if (bag != nullptr) option->needs(bag);
  };
  topic("--imu-topic", args.imu_topic, "IMU topic (sensor_msgs/Imu) instead of the config's imu_topic");
  topic("--image0-topic", args.image0_topic, "Left image topic instead of the config's image0_topic");
  topic("--image1-topic", args.image1_topic, "Right image topic instead of the config's image1_topic");
  topic("--gt-topic", args.gt_topic,
        "Ground-truth topic (TransformStamped, PoseStamped, PointStamped or Odometry); default: found in the bag");
}

void requireDatasetSource(const DatasetSourceArguments& args) {
  if (args.dataset.empty() && args.bag.empty()) throw CLI::RequiredError("--dataset or --bag");
}

std::unique_ptr<DatasetSource> openDatasetSource(const DatasetSourceArguments& args, const std::string& config_path,
                                                 bool mono, bool stereo, const EurocDatasetOptions& folder_options,
                                                 bool calibration_optional) {
  requireDatasetSource(args);
  if (!args.isBag()) return std::make_unique<EurocDataset>(args.dataset, folder_options);
#if SUPERVINS_WITH_ROS
  BagDatasetOptions options;
  if (!config_path.empty()) {
    const VinsTopics topics = readVinsTopics(config_path);
    options.topics.imu = topics.imu;
    options.topics.image0 = topics.image0;
    options.topics.image1 = topics.image1;
  }
  if (!args.imu_topic.empty()) options.topics.imu = args.imu_topic;
  if (!args.image0_topic.empty()) options.topics.image0 = args.image0_topic;
  if (!args.image1_topic.empty()) options.topics.image1 = args.image1_topic;
  options.topics.ground_truth = args.gt_topic;
  options.ground_truth_file = folder_options.ground_truth_file;
  options.use_cam1 = folder_options.use_cam1;
  options.require_imu = folder_options.require_imu;
  auto bag = std::make_unique<BagDataset>(args.bag, options);
  if (!bag->shipsCalibration() && !(calibration_optional && config_path.empty())) {
    if (config_path.empty())
      throw InputError(args.bag, 0,
                       "the bag carries no calibration (only bags written by `supervins convert` do): "
                       "give a --config with cam0_calib and body_T_cam0");
    VinsConfigOptions config_options;
    if (mono) config_options.num_cameras = 1;
    if (stereo) config_options.num_cameras = 2;
    try {
      const VinsConfig config = readVinsConfig(config_path, config_options);
      bag->useCalibration(config.cameras.at(0),
                          config.cameras.size() > 1 ? std::optional(config.cameras[1]) : std::nullopt);
    } catch (const ConfigError& e) {
      throw InputError(
          fmt::format("{} ({} carries no calibration, so the config must give all of it: cam0_calib, "
                      "body_T_cam0, the IMU noise; a bag that `supervins convert` wrote from a folder "
                      "carries the folder's)",
                      e.what(), args.bag));
    }
  }
  return bag;
#else
  (void)config_path;
  (void)mono;
  (void)stereo;
  (void)calibration_optional;
  throw InputError(args.bag, 0,
                   "--bag: this supervins was built without ROS 1 (SUPERVINS_WITH_ROS=OFF, or configured without "
                   "Debian's ROS 1 packages); run scripts/install_deps.sh and configure again, or convert the bag "
                   "to a folder on a machine with ROS (`supervins convert`)");
#endif
}

}  // namespace supervins::app
