#pragma once
// The front end's camera models from a VINS config (cam0, and cam1 with the cam0 <- cam1
// transform for stereo), as the offline pipeline and LiveOdometry both build them.

#include "supervins/config/vins_config.h"
#include "supervins/frontend/feature_tracker.h"

namespace supervins {

TrackerCameras trackerCameras(const VinsConfig& config, bool stereo);

}  // namespace supervins
