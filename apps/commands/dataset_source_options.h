#pragma once
// Where a command's data comes from: an EuRoC/ASL folder (--dataset DIR) or a ROS 1 bag
// (--bag FILE, with the topics of the config or --imu-topic/--image0-topic/--image1-topic).
// Both open as a DatasetSource, so the command does the same with either.

#include <memory>
#include <string>

#include <CLI/CLI.hpp>

#include "supervins/io/dataset_source.h"
#include "supervins/io/euroc_dataset.h"

namespace supervins::app {

struct DatasetSourceArguments {
  std::string dataset;                                          ///< --dataset DIR
  std::string bag;                                              ///< --bag FILE
  std::string imu_topic, image0_topic, image1_topic, gt_topic;  ///< empty: the config's (or EuRoC's)
  bool isBag() const { return !bag.empty(); }
};

/// Adds --dataset (described by `dataset_help`), --bag and the topic options to `cmd`; --dataset
/// and --bag exclude each other.
void addDatasetSourceOptions(CLI::App& cmd, DatasetSourceArguments& args, const std::string& dataset_help);
/// Only the topic options (for a command that takes the folder or bag as its own argument);
/// `bag`, when given, is the option they need.
void addBagTopicOptions(CLI::App& cmd, DatasetSourceArguments& args, CLI::Option* bag = nullptr);
/// Throws CLI::RequiredError (a wrong command line, exit 2) when neither was given.
void requireDatasetSource(const DatasetSourceArguments& args);

/// Opens the folder or the bag. A bag's topics are the config's imu_topic/image0_topic/
/// image1_topic (EuRoC's names when `config_path` is empty or leaves them out), overridden by the
/// topic options. Its calibration is the one `supervins convert` wrote into it, or else the
/// config's (cam0_calib/cam1_calib with body_T_cam0/1, `mono`/`stereo` as readDatasetVinsConfig
/// takes them). `folder_options` apply to either (ground truth file, cam1, IMU required).
/// Throws InputError/ConfigError; for --bag in a build without ROS 1, an InputError saying so.
/// `calibration_optional`: a bag without calibration and without a config opens anyway, with
/// only its images' size as cam0 (dataset-info).
std::unique_ptr<DatasetSource> openDatasetSource(const DatasetSourceArguments& args, const std::string& config_path,
                                                 bool mono, bool stereo, const EurocDatasetOptions& folder_options = {},
                                                 bool calibration_optional = false);

}  // namespace supervins::app
