#include "supervins/estimator/imu_buffer.h"

#include <algorithm>

#include <fmt/format.h>

#include "supervins/common/error.h"

namespace supervins {

void ImuBuffer::add(const ImuSample& s) {
  if (!s.accel.allFinite() || !s.gyro.allFinite()) {
    throw InputError(fmt::format("IMU sample at t = {} s has a non-finite reading", formatSeconds(s.t)));
  }
  if (!samples_.empty() && s.t <= samples_.back().t) {
    throw InputError(fmt::format("IMU sample at t = {} s does not come after the previous one (t = {} s)",
                                 formatSeconds(s.t), formatSeconds(samples_.back().t)));
  }
  samples_.push_back(s);
}

ImuSample ImuBuffer::sampleAt(TimestampNs t) const {
  if (samples_.empty()) return ImuSample{t, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  if (t <= samples_.front().t) return ImuSample{t, samples_.front().gyro, samples_.front().accel};
  if (t >= samples_.back().t) return ImuSample{t, samples_.back().gyro, samples_.back().accel};
  std::size_t hi = 1;
  while (samples_[hi].t < t) ++hi;
  const ImuSample& a = samples_[hi - 1];
  const ImuSample& b = samples_[hi];
  const double s = static_cast<double>(t - a.t) / static_cast<double>(b.t - a.t);
  return ImuSample{t, (1.0 - s) * a.gyro + s * b.gyro, (1.0 - s) * a.accel + s * b.accel};
}

void ImuBuffer::integrate(TimestampNs from, TimestampNs to, ImuPreintegration& pre) {
  TimestampNs previous = from;
  for (const ImuSample& s : samples_) {
    if (s.t <= from) continue;
    if (s.t >= to) break;
    pre.integrate(toSeconds(s.t - previous), s.accel, s.gyro);
    previous = s.t;
  }
  if (to > previous) {
    const ImuSample end = sampleAt(to);
    pre.integrate(toSeconds(to - previous), end.accel, end.gyro);
  }
  dropBefore(to);
}

TimestampNs ImuBuffer::longestHole(TimestampNs from, TimestampNs to) const {
  if (to <= from) return 0;
  if (samples_.empty()) return to - from;
  TimestampNs hole = 0;
  if (samples_.front().t > from) hole = std::min(samples_.front().t, to) - from;
  for (std::size_t i = 1; i < samples_.size(); ++i) {
    const TimestampNs a = samples_[i - 1].t, b = samples_[i].t;
    if (b <= from) continue;
    if (a >= to) break;
    hole = std::max(hole, b - a);
  }
  if (samples_.back().t < to) hole = std::max(hole, to - std::max(samples_.back().t, from));
  return hole;
}

bool ImuBuffer::meanAccel(TimestampNs t, TimestampNs window, Eigen::Vector3d& mean) const {
  mean.setZero();
  int n = 0;
  for (const ImuSample& s : samples_) {
    if (s.t > t - window && s.t <= t) {
      mean += s.accel;
      ++n;
    }
  }
  if (n == 0) return false;
  mean /= n;
  return true;
}

void ImuBuffer::dropBefore(TimestampNs t) {
  // Keep the last sample at or before t: the next interval interpolates from it.
  while (samples_.size() >= 2 && samples_[1].t <= t) samples_.pop_front();
}

}  // namespace supervins
