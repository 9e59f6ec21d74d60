#pragma once
// Builds the front end a run asks for by name (`supervins run --frontend NAME`).

#include <memory>
#include <string>
#include <vector>

#include "supervins/frontend/feature_tracker.h"
#include "supervins/frontend/frontend_config.h"

namespace supervins {

/// The names makeFeatureTracker accepts.
const std::vector<std::string>& featureTrackerNames();

/// Throws ConfigError (key "frontend") for an unknown name.
std::unique_ptr<FeatureTracker> makeFeatureTracker(const std::string& name, const FrontendConfig& config,
                                                   const TrackerCameras& cameras);

}  // namespace supervins
