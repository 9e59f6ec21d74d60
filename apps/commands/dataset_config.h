#pragma once
// The config of a run on a dataset, as `run` and `sweep` read it: the VINS-Fusion/SuperVINS YAML
// with the dataset's own calibration (sensor.yaml, or what a converted bag carries) filling what
// the YAML leaves out.

#include <string>

#include "supervins/config/vins_config.h"
#include "supervins/io/euroc_dataset.h"

namespace supervins::app {

/// Reads `config_path` for a run on `dataset`; `mono`/`stereo` override the config's camera
/// count (neither: the config decides). Logs where every value came from (debug) and warns about
/// keys the config sets that nothing reads. Throws ConfigError/InputError naming the file and key.
VinsConfig readDatasetVinsConfig(const DatasetSource& dataset, const std::string& config_path, bool mono, bool stereo);

}  // namespace supervins::app
