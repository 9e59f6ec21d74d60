#include "supervins/sim/auto_exposure.h"

#include <algorithm>
#include <cmath>

namespace supervins::sim {

AutoExposure::AutoExposure(const AutoExposureConfig& config, ExposureSetting initial)
    : config_(config), current_(initial), decided_(initial) {
  // Frames 1 .. lag-1 are exposed with settings decided before the first measurement.
  for (int k = 1; k < config_.lag_frames; ++k) pending_.push_back(initial);
}

void AutoExposure::observe(double mean_dn) {
  if (config_.enabled) {
    // The measurement of a frame exposed with an older setting: scale what it would have
    // needed, relative to the setting it was exposed with (current_), onto the newest decision.
    const double measured = std::max(mean_dn, 0.5);
    double ratio = config_.target_mean_dn / measured;
    if (std::abs(ratio - 1.0) > config_.tolerance) {
      // Exposed with current_, but decided_ may already include corrections on their way.
      const double exposed = current_.exposure_s * current_.gain;
      const double wanted = exposed * ratio;
      const double from = decided_.exposure_s * decided_.gain;
      double step = wanted / from;
      step = std::clamp(step, 1.0 / config_.max_step, config_.max_step);
      const double total = from * step;
      ExposureSetting s;
      s.exposure_s = std::clamp(total, config_.min_exposure_s, config_.max_exposure_s);
      s.gain = std::clamp(total / s.exposure_s, 1.0, config_.max_gain);
      decided_ = s;
    }
  }
  pending_.push_back(decided_);
  current_ = pending_.front();
  pending_.pop_front();
}

bool AutoExposure::atRest(const ExposureSetting& before, double mean_dn) const {
  const bool unchanged = before.exposure_s == decided_.exposure_s && before.gain == decided_.gain;
  const bool applied = current_.exposure_s == decided_.exposure_s && current_.gain == decided_.gain;
  // At rest also when it cannot do more: at a limit and still off target.
  return unchanged && applied && mean_dn > 0.0;
}

}  // namespace supervins::sim
