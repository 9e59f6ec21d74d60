#include "supervins/pipeline/timing_series.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace supervins {

TimingSummary TimingSeries::summary() const {
  TimingSummary s;
  s.count = samples_.size();
  if (samples_.empty()) return s;
  std::vector<double> sorted = samples_;
  std::sort(sorted.begin(), sorted.end());
  const auto n = static_cast<double>(sorted.size());
  // Nearest rank: the smallest sample with at least p of the samples at or below it.
  auto rank = [&](double p) {
    const auto k = static_cast<std::size_t>(std::ceil(p * n));
    return sorted[std::clamp<std::size_t>(k, 1, sorted.size()) - 1];
  };
  s.mean_ms = std::accumulate(sorted.begin(), sorted.end(), 0.0) / n;
  s.median_ms = rank(0.5);
  s.p95_ms = rank(0.95);
  s.max_ms = sorted.back();
  return s;
}

}  // namespace supervins
