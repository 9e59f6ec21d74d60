#pragma once
// The values a run actually uses, under their config-file keys: what the file set, the defaults
// it left, the dataset's calibration it took, and the front end's overrides. For the run
// report, where "which max_cnt ran?" must be answerable without reading the code.

#include <string>
#include <vector>

#include "supervins/config/vins_config.h"

namespace supervins {

struct ConfigValue {
  std::string key;  ///< the config-file key (or a description for calibration items)
  std::string value;
  std::string group;  ///< "sensors", "front end", "learned front end", "estimator", "calibration"
};

/// `frontend`: the front end by name (klt, superpoint, hybrid, xfeat); only its keys are listed.
std::vector<ConfigValue> effectiveConfigValues(const VinsConfig& config, const std::string& frontend);

}  // namespace supervins
