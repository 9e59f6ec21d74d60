// `supervins dataset-info DIR`: opens an EuRoC/ASL folder with every check the runs use and
// prints what is in it. The quickest way to see whether a dataset will load.

#include <fmt/format.h>

#include "commands/commands.h"
#include "supervins/io/euroc_dataset.h"

namespace supervins::app {

void registerDatasetInfoCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("dataset-info", "Check an EuRoC/ASL dataset folder and summarise it");
  auto root = std::make_shared<std::string>();
  auto decode = std::make_shared<bool>(false);
  cmd->add_option("dataset", *root, "Folder holding mav0/")->required();
  cmd->add_flag("--decode-images", *decode, "Also decode every image and check its size");
  cmd->callback([root, decode] {
    const EurocDataset dataset(*root);
    const auto& frames = dataset.frames();
    const auto& imu = dataset.imu();
    std::size_t stereo = 0;
    for (const auto& f : frames) stereo += f.right ? 1 : 0;
    fmt::print("dataset  {}\n", dataset.root().string());
    fmt::print("cam0     {} frames, {:.3f} s .. {:.3f} s, {}x{} {}/{}\n", frames.size(), toSeconds(frames.front().t),
               toSeconds(frames.back().t), dataset.cam0().width, dataset.cam0().height, dataset.cam0().camera_model,
               dataset.cam0().distortion_model);
    fmt::print("cam1     {}\n", dataset.isStereo() ? fmt::format("{} frames paired with cam0", stereo) : "absent");
    fmt::print("imu0     {} samples, {:.3f} s .. {:.3f} s ({} Hz nominal)\n", imu.size(), toSeconds(imu.front().t),
               toSeconds(imu.back().t), dataset.imuCalibration().rate_hz);
    if (const auto& gt = dataset.groundTruth()) {
      fmt::print("gt       {} states, {:.3f} s .. {:.3f} s\n", gt->size(), toSeconds(gt->front().pose.t),
                 toSeconds(gt->back().pose.t));
    } else {
      fmt::print("gt       absent\n");
    }
    if (*decode) {
      for (const auto& f : frames) {
        dataset.loadImage(f.left, dataset.cam0());
        if (f.right) dataset.loadImage(*f.right, *dataset.cam1());
      }
      fmt::print("images   all {} decoded at the calibrated size\n", frames.size() + stereo);
    }
  });
}

}  // namespace supervins::app
