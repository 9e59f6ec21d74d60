#include "supervins/pipeline/tracker_factory.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "supervins/common/error.h"
#include "supervins/frontend/klt_feature_tracker.h"
#include "supervins/frontend/learned_feature_tracker.h"

namespace supervins {

const std::vector<std::string>& featureTrackerNames() {
  static const std::vector<std::string> names = {"klt", "superpoint", "hybrid", "xfeat"};
  return names;
}

std::unique_ptr<FeatureTracker> makeFeatureTracker(const std::string& name, const FrontendConfig& config,
                                                   const TrackerCameras& cameras) {
  if (name == "klt") return std::make_unique<KltFeatureTracker>(config, cameras);
  if (name == "superpoint" || name == "hybrid" || name == "xfeat")
    return makeLearnedFeatureTracker(name, config, cameras);
  throw ConfigError(
      "command line", "frontend",
      fmt::format("unknown front end '{}' (available: {})", name, fmt::join(featureTrackerNames(), ", ")));
}

}  // namespace supervins
