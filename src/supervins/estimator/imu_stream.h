#pragma once
// The IMU side of the sliding window (what feeds OpenVINS' propagator): screens the incoming
// samples (drops what no working IMU produces and counts it), learns the stream's nominal sample
// period and from it what counts as a gap, and integrates the interval from one camera frame to
// the next.

#include <vector>

#include <Eigen/Core>

#include "supervins/estimator/estimator_config.h"
#include "supervins/estimator/estimator_update.h"
#include "supervins/estimator/imu_buffer.h"
#include "supervins/imu/imu_preintegration.h"
#include "supervins/io/sensor_data.h"

namespace supervins {

class ImuStream {
 public:
  /// `config` must outlive the stream.
  explicit ImuStream(const EstimatorImuFaultConfig& config) : config_(&config) {}

  /// Keeps a sample a working IMU can produce; counts a dropped one in `faults`. The hole a
  /// dropped sample leaves is handled like any gap in the stream.
  void add(const ImuSample& s, EstimatorFaultCounts& faults);

  /// Whether the stream has started by IMU time t.
  bool covers(TimestampNs t) const { return !buffer_.empty() && t >= first_t_; }
  /// Whether a frame's interval has been integrated since the last reset.
  bool hasPrevious() const { return have_previous_; }
  /// The longest stretch between the previous frame's IMU time and t without samples close
  /// together; a gap when above gapThreshold().
  TimestampNs holeBefore(TimestampNs t) const { return buffer_.longestHole(previous_t_, t); }
  /// max_gap_periods times the median of the stream's first sample spacings (50 ms before any).
  TimestampNs gapThreshold() const { return gap_threshold_; }

  /// Integrates the interval from the previous frame's IMU time to t into `pre` (linearised at
  /// the biases ba, bg); the first frame gets an empty interval starting at the reading at t.
  void integrateTo(TimestampNs t, const ImuNoise& noise, const Eigen::Vector3d& ba, const Eigen::Vector3d& bg,
                   ImuPreintegration& pre);

  const ImuBuffer& buffer() const { return buffer_; }

  /// Forgets the samples and the frames (the learned period too).
  void reset();

 private:
  const EstimatorImuFaultConfig* config_;
  ImuBuffer buffer_;
  bool have_sample_ = false;
  TimestampNs first_t_ = 0, last_t_ = 0;
  std::vector<TimestampNs> first_intervals_;  // the stream's first sample spacings: its nominal period
  TimestampNs gap_threshold_ = fromSeconds(0.05);
  bool have_previous_ = false;
  TimestampNs previous_t_ = 0;
  ImuSample previous_reading_;
};

}  // namespace supervins
