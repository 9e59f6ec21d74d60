#pragma once
// Auto-exposure and gain control as a machine-vision camera does it (the MT9V034's AEC/AGC and
// those of its kind): the mean brightness of a frame is measured, and the exposure time, then
// the analog gain, is moved towards what would bring it to the target. The sensor applies a new
// setting only a few frames later (register latency and the frame being integrated), the step
// per frame is limited so the image does not pump, and small errors are left alone. So when
// the view swings between bright and dark regions, consecutive frames differ in brightness for
// a few frames until the controller catches up: the brightness steps that break
// brightness-constancy tracking.

#include <cstddef>
#include <deque>

namespace supervins::sim {

struct AutoExposureConfig {
  bool enabled = false;
  double target_mean_dn = 90.0;  ///< mean brightness the controller aims at [DN, 0-255]
  /// Errors within this fraction of the target are left alone (no hunting).
  double tolerance = 0.08;
  double min_exposure_s = 2e-5;
  /// The longest exposure it will use; VIO cameras cap it to limit motion blur.
  double max_exposure_s = 0.012;
  double max_gain = 4.0;  ///< the MT9V034's analog gain range is 1-4x
  /// A measurement of frame k sets the exposure of frame k + lag_frames.
  int lag_frames = 2;
  /// At most this factor of change in exposure x gain per frame.
  double max_step = 1.25;
};

struct ExposureSetting {
  double exposure_s = 0.003;
  double gain = 1.0;
};

class AutoExposure {
 public:
  /// Starts from `initial` (the configured exposure and gain).
  AutoExposure(const AutoExposureConfig& config, ExposureSetting initial);

  /// The setting of the next frame to be exposed.
  ExposureSetting next() const { return current_; }
  /// The mean brightness of the frame just exposed with next(); moves to the following frame.
  void observe(double mean_dn);

  /// A camera that has been running before the recording starts: observes `measure(next())`
  /// (the mean DN of the first view under that setting) until the controller is at rest, at
  /// most `max_frames` times. Returns the frames it took. Does nothing when disabled.
  template <typename Measure>
  int settle(Measure&& measure, int max_frames = 60) {
    if (!config_.enabled) return 0;
    for (int k = 0; k < max_frames; ++k) {
      const ExposureSetting before = decided_;
      const double mean = measure(current_);
      observe(mean);
      if (atRest(before, mean)) return k + 1;
    }
    return max_frames;
  }

 private:
  /// True when the last observation changed nothing and nothing is on its way.
  bool atRest(const ExposureSetting& before, double mean_dn) const;

  AutoExposureConfig config_;
  ExposureSetting current_;
  /// Settings decided but not yet applied (the sensor's latency), oldest first.
  std::deque<ExposureSetting> pending_;
  /// The setting the controller last decided (what it reasons from).
  ExposureSetting decided_;
};

}  // namespace supervins::sim
