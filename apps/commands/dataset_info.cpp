// `supervins dataset-info DIR|FILE.bag`: opens an EuRoC/ASL folder or a ROS 1 bag with every
// check the runs use and prints what is in it. The quickest way to see whether a dataset will load.

#include <filesystem>

#include <fmt/format.h>

#include "commands/commands.h"
#include "commands/dataset_source_options.h"
#include "supervins/io/dataset_source.h"
#if SUPERVINS_WITH_ROS
#include "supervins/bag/bag_dataset.h"
#endif

namespace supervins::app {

namespace {

struct DatasetInfoArguments {
  std::string path;
  std::string config;
  bool decode = false;
  DatasetSourceArguments source;
};

void printBagDetails([[maybe_unused]] const DatasetSource& dataset) {
#if SUPERVINS_WITH_ROS
  const auto* bag = dynamic_cast<const BagDataset*>(&dataset);
  if (bag == nullptr) return;
  for (const BagTopicInfo& t : bag->topics()) fmt::print("topic    {} {} ({} messages)\n", t.topic, t.type, t.messages);
  fmt::print("images   {}\n", bag->image0Encoding());
  fmt::print("calib    {}\n", bag->shipsCalibration()            ? "carried by the bag (written by supervins convert)"
                              : dataset.cam0().intrinsics[0] > 0 ? "from the config (the bag carries none)"
                                                                 : "none (the bag carries none; give --config)");
  const BagReadCounts& c = bag->readCounts();
  if (c.imu_out_of_order + c.frames_out_of_order + c.cam0_without_partner + c.cam1_without_partner > 0)
    fmt::print("skipped  {} IMU and {} image messages out of time order, {} right images without a left one\n",
               c.imu_out_of_order, c.frames_out_of_order, c.cam1_without_partner);
  if (!bag->groundTruthTopic().empty()) fmt::print("gt topic {}\n", bag->groundTruthTopic());
#endif
}

void printDatasetInfo(const DatasetInfoArguments& args) {
  DatasetSourceArguments source = args.source;
  std::error_code ec;
  (std::filesystem::is_regular_file(args.path, ec) ? source.bag : source.dataset) = args.path;
  const auto opened = openDatasetSource(source, args.config, false, false, {}, true);
  const DatasetSource& dataset = *opened;
  const auto& frames = dataset.frames();
  const auto& imu = dataset.imu();
  std::size_t stereo = 0;
  for (const auto& f : frames) stereo += f.right ? 1 : 0;
  fmt::print("dataset  {}\n", dataset.name());
  fmt::print("cam0     {} frames, {:.3f} s .. {:.3f} s, {}x{} {}/{}\n", frames.size(), toSeconds(frames.front().t),
             toSeconds(frames.back().t), dataset.cam0().width, dataset.cam0().height, dataset.cam0().camera_model,
             dataset.cam0().distortion_model);
  fmt::print("cam1     {}\n", dataset.isStereo() ? fmt::format("{} frames paired with cam0", stereo) : "absent");
  if (imu.empty()) {
    fmt::print("imu0     absent\n");
  } else {
    fmt::print("imu0     {} samples, {:.3f} s .. {:.3f} s ({} Hz nominal)\n", imu.size(), toSeconds(imu.front().t),
               toSeconds(imu.back().t), dataset.imuCalibration().rate_hz);
  }
  if (const auto& gt = dataset.groundTruth()) {
    fmt::print("gt       {} states, {:.3f} s .. {:.3f} s\n", gt->size(), toSeconds(gt->front().pose.t),
               toSeconds(gt->back().pose.t));
  } else {
    fmt::print("gt       absent\n");
  }
  printBagDetails(dataset);
  if (args.decode) {
    for (const auto& f : frames) {
      dataset.loadFrameImage(f, 0, dataset.cam0());
      if (f.right && dataset.isStereo()) dataset.loadFrameImage(f, 1, *dataset.cam1());
    }
    fmt::print("images   all {} decoded at the calibrated size\n", frames.size() + (dataset.isStereo() ? stereo : 0));
  }
}

}  // namespace

void registerDatasetInfoCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("dataset-info", "Check an EuRoC/ASL dataset folder or a ROS 1 bag and summarise it");
  auto args = std::make_shared<DatasetInfoArguments>();
  cmd->add_option("dataset", args->path, "Folder holding mav0/, or a ROS 1 bag file")->required();
  cmd->add_flag("--decode-images", args->decode, "Also decode every image and check its size");
  cmd->add_option("--config", args->config,
                  "A bag's topics and, when it carries none, its calibration: a VINS-Fusion / SuperVINS config")
      ->check(CLI::ExistingFile);
  addBagTopicOptions(*cmd, args->source);
  cmd->callback([args] { printDatasetInfo(*args); });
}

}  // namespace supervins::app
