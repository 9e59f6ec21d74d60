#pragma once
// Per-frame durations of one pipeline stage and their summary (mean, median, 95th percentile),
// for the timing table a run prints at the end.

#include <string>
#include <vector>

namespace supervins {

struct TimingSummary {
  std::size_t count = 0;
  double mean_ms = 0.0;
  double median_ms = 0.0;
  double p95_ms = 0.0;
  double max_ms = 0.0;
};

class TimingSeries {
 public:
  void add(double ms) { samples_.push_back(ms); }
  std::size_t size() const { return samples_.size(); }
  /// Percentiles by the nearest-rank method; all zero when empty.
  TimingSummary summary() const;

 private:
  std::vector<double> samples_;
};

}  // namespace supervins
