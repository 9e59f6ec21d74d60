// `supervins convert IN OUT`: an EuRoC/ASL folder into a ROS 1 bag (EuRoC's topics and types,
// plus the folder's calibration and ground truth), or a bag into a folder. The direction follows
// from IN: a folder is written as a bag, a bag file as a folder. See
// src/supervins/bag/bag_conversion.h for what is written.

#include <cmath>
#include <filesystem>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "commands/commands.h"
#include "commands/dataset_source_options.h"
#include "supervins/common/error.h"
#include "supervins/config/vins_config.h"
#include "supervins/io/euroc_dataset.h"
#if SUPERVINS_WITH_ROS
#include "supervins/bag/bag_conversion.h"
#include "supervins/bag/bag_dataset.h"
#endif

namespace supervins::app {

namespace {

struct ConvertArguments {
  std::string in;
  std::string out;
  std::string config;
  std::string compression = "none";
  bool mono = false;
  bool no_calibration = false;
  bool no_ground_truth = false;
  DatasetSourceArguments source;  // topic overrides only
};

#if SUPERVINS_WITH_ROS
BagTopics topicsOf(const ConvertArguments& args) {
  BagTopics topics;
  if (!args.config.empty()) {
    const VinsTopics t = readVinsTopics(args.config);
    topics.imu = t.imu;
    topics.image0 = t.image0;
    topics.image1 = t.image1;
  }
  if (!args.source.imu_topic.empty()) topics.imu = args.source.imu_topic;
  if (!args.source.image0_topic.empty()) topics.image0 = args.source.image0_topic;
  if (!args.source.image1_topic.empty()) topics.image1 = args.source.image1_topic;
  topics.ground_truth = args.source.gt_topic;
  return topics;
}

void folderToBag(const ConvertArguments& args) {
  EurocDatasetOptions folder_options;
  folder_options.use_cam1 = !args.mono;
  folder_options.require_imu = false;
  const EurocDataset folder(args.in, folder_options);
  FolderToBagOptions options;
  options.topics = topicsOf(args);
  options.compression = args.compression == "lz4"   ? BagCompression::kLz4
                        : args.compression == "bz2" ? BagCompression::kBz2
                                                    : BagCompression::kNone;
  options.write_calibration = !args.no_calibration;
  options.write_ground_truth = !args.no_ground_truth;
  spdlog::info("convert: {} ({} frames, {}, {} IMU samples) -> {}", folder.name(), folder.frames().size(),
               folder.isStereo() ? "stereo" : "mono", folder.imu().size(), args.out);
  const ConversionSummary s = convertFolderToBag(folder, args.out, options);
  fmt::print(
      "wrote {}: {} frames ({} images on {}{}), {} IMU samples on {}, {} ground-truth poses, {:.1f} MB in "
      "{:.1f} s{}\n",
      args.out, s.frames, s.images, options.topics.image0,
      folder.isStereo() ? " and " + options.topics.image1 : std::string(), s.imu_samples, options.topics.imu,
      s.ground_truth, static_cast<double>(s.bytes) / 1e6, s.seconds,
      s.images_skipped > 0 ? fmt::format("; {} frames left out (bad images)", s.images_skipped) : "");
}

void bagToFolder(const ConvertArguments& args) {
  DatasetSourceArguments source = args.source;
  source.bag = args.in;
  EurocDatasetOptions bag_options;
  bag_options.use_cam1 = !args.mono;
  bag_options.require_imu = false;
  auto opened = openDatasetSource(source, args.config, args.mono, false, bag_options);
  const auto& bag = dynamic_cast<const BagDataset&>(*opened);
  BagToFolderOptions options;
  if (bag.calibrationText("imu0").empty() && !args.config.empty() && !bag.imu().empty()) {
    // The config's per-sample noise as the densities a sensor.yaml holds (ImuNoise::fromDensities).
    VinsConfigOptions config_options;
    if (args.mono) config_options.num_cameras = 1;
    const VinsConfig config = readVinsConfig(args.config, config_options);
    ImuCalibration imu;
    imu.rate_hz = bag.imuCalibration().rate_hz;
    const double root_rate = std::sqrt(imu.rate_hz);
    imu.accelerometer_noise_density = config.estimator.imu_noise.acc_n / root_rate;
    imu.gyroscope_noise_density = config.estimator.imu_noise.gyr_n / root_rate;
    imu.accelerometer_random_walk = config.estimator.imu_noise.acc_w / root_rate;
    imu.gyroscope_random_walk = config.estimator.imu_noise.gyr_w / root_rate;
    options.imu_calibration = imu;
  }
  const ConversionSummary s = convertBagToFolder(bag, args.out, options);
  fmt::print("wrote {}: {} frames ({} images), {} IMU samples, {} ground-truth poses, {:.1f} MB in {:.1f} s{}\n",
             args.out, s.frames, s.images, s.imu_samples, s.ground_truth, static_cast<double>(s.bytes) / 1e6, s.seconds,
             s.images_skipped > 0 ? fmt::format("; {} images left out (unreadable)", s.images_skipped) : "");
}
#endif

void convert(const ConvertArguments& args) {
#if SUPERVINS_WITH_ROS
  std::error_code ec;
  if (std::filesystem::is_directory(args.in, ec)) {
    folderToBag(args);
  } else {
    bagToFolder(args);
  }
#else
  (void)args;
  throw InputError(
      "convert: this supervins was built without ROS 1 (SUPERVINS_WITH_ROS=OFF, or configured without Debian's "
      "ROS 1 packages); run scripts/install_deps.sh and configure again");
#endif
}

}  // namespace

void registerConvertCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "convert", "Convert an EuRoC/ASL folder into a ROS 1 bag (EuRoC's topics), or a bag into a folder");
  auto args = std::make_shared<ConvertArguments>();
  cmd->add_option("in", args->in, "Folder holding mav0/ (written as a bag), or a bag file (written as a folder)")
      ->required()
      ->check(CLI::ExistingPath);
  cmd->add_option("out", args->out, "The bag file, or the folder to create")->required();
  cmd->add_option("--config", args->config,
                  "Topics (imu_topic, image0_topic, image1_topic) and, for a bag without calibration, the "
                  "calibration written into the folder's sensor.yaml files")
      ->check(CLI::ExistingFile);
  cmd->add_option("--compression", args->compression, "Chunk compression of a bag written: none, lz4 or bz2")
      ->check(CLI::IsMember({"none", "lz4", "bz2"}))
      ->capture_default_str();
  cmd->add_flag("--mono", args->mono, "cam0 only (leave cam1 out)");
  cmd->add_flag("--no-calibration", args->no_calibration,
                "Folder -> bag: leave the sensor.yaml files out (as a real EuRoC bag; runs then need a config with "
                "the calibration)");
  cmd->add_flag("--no-ground-truth", args->no_ground_truth, "Folder -> bag: leave the ground truth out");
  addBagTopicOptions(*cmd, args->source);
  cmd->callback([args] { convert(*args); });
}

}  // namespace supervins::app
