#pragma once
// The IMU samples not yet integrated, and the integration of the interval between two camera
// times (interpolating the reading at each end, as the samples rarely fall on camera times).

#include <deque>

#include <Eigen/Core>

#include "supervins/imu/imu_preintegration.h"
#include "supervins/io/sensor_data.h"

namespace supervins {

class ImuBuffer {
 public:
  /// Throws InputError for a non-finite reading or a time stamp that does not increase.
  void add(const ImuSample& sample);
  void clear() { samples_.clear(); }
  bool empty() const { return samples_.empty(); }
  TimestampNs lastTime() const { return samples_.empty() ? 0 : samples_.back().t; }

  /// The reading at time t: interpolated between the samples around it, held at the ends.
  ImuSample sampleAt(TimestampNs t) const;

  /// Integrates the readings between `from` and `to` (from < to) into `pre`, whose start reading
  /// must be the one at `from`; keeps only what is needed after `to`.
  void integrate(TimestampNs from, TimestampNs to, ImuPreintegration& pre);

  /// The longest stretch of (from, to] that no pair of consecutive samples brackets closely:
  /// the largest spacing of consecutive samples overlapping the interval, or how much of it lies
  /// before the first or after the last sample held. An interval inside one gap gets the gap's
  /// whole length. 0 for an empty interval.
  TimestampNs longestHole(TimestampNs from, TimestampNs to) const;

  /// Mean accelerometer reading over (t - window, t]; false when there is none.
  bool meanAccel(TimestampNs t, TimestampNs window, Eigen::Vector3d& mean) const;

 private:
  void dropBefore(TimestampNs t);
  std::deque<ImuSample> samples_;
};

}  // namespace supervins
