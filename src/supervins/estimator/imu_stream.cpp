#include "supervins/estimator/imu_stream.h"

#include <algorithm>

namespace supervins {

void ImuStream::add(const ImuSample& s, EstimatorFaultCounts& faults) {
  if (!s.accel.allFinite() || !s.gyro.allFinite()) {
    ++faults.imu_non_finite;
    return;
  }
  if (s.accel.cwiseAbs().maxCoeff() > config_->accel_range || s.gyro.cwiseAbs().maxCoeff() > config_->gyro_range) {
    ++faults.imu_out_of_range;
    return;
  }
  if (have_sample_ && s.t <= last_t_) {
    ++faults.imu_out_of_order;
    return;
  }
  if (have_sample_ && first_intervals_.size() < 32) {
    first_intervals_.push_back(s.t - last_t_);
    std::vector<TimestampNs> sorted = first_intervals_;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    gap_threshold_ =
        static_cast<TimestampNs>(config_->max_gap_periods * static_cast<double>(sorted[sorted.size() / 2]));
  }
  if (!have_sample_) first_t_ = s.t;
  have_sample_ = true;
  last_t_ = s.t;
  buffer_.add(s);
}

void ImuStream::integrateTo(TimestampNs t, const ImuNoise& noise, const Eigen::Vector3d& ba,
                            const Eigen::Vector3d& bg, ImuPreintegration& pre) {
  if (have_previous_ && t > previous_t_) {
    pre.reset(noise, previous_reading_.accel, previous_reading_.gyro, ba, bg);
    buffer_.integrate(previous_t_, t, pre);
  } else {
    const ImuSample now = buffer_.sampleAt(t);
    pre.reset(noise, now.accel, now.gyro, ba, bg);
  }
  previous_reading_ = buffer_.sampleAt(t);
  previous_t_ = t;
  have_previous_ = true;
}

void ImuStream::reset() {
  buffer_.clear();
  have_sample_ = false;
  first_intervals_.clear();
  gap_threshold_ = fromSeconds(0.05);
  have_previous_ = false;
}

}  // namespace supervins
