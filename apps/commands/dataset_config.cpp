#include "commands/dataset_config.h"

#include <spdlog/spdlog.h>

namespace supervins::app {

VinsConfig readDatasetVinsConfig(const DatasetSource& dataset, const std::string& config_path, bool mono, bool stereo) {
  VinsConfigOptions options;
  if (mono) options.num_cameras = 1;
  if (stereo) options.num_cameras = 2;
  options.dataset.source = dataset.name();
  // A plain bag's calibration is the config's own (see openDatasetSource): nothing to fall back on.
  if (dataset.shipsCalibration()) {
    options.dataset.cam0 = dataset.cam0();
    options.dataset.cam1 = dataset.cam1();
    options.dataset.imu = dataset.imuCalibration();
  }
  VinsConfig config = readVinsConfig(config_path, options);
  for (const auto& line : config.provenance) spdlog::debug("{}", line);
  for (const auto& warning : config.warnings) spdlog::warn("{}", warning);
  return config;
}

}  // namespace supervins::app
