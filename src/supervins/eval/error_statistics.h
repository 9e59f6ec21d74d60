#pragma once
// Summary statistics of an error series, defined as evo and the TUM tools define them
// (population standard deviation; median of an even count is the mean of the middle two).

#include <cstddef>
#include <vector>

namespace supervins::eval {

struct ErrorStatistics {
  std::size_t count = 0;
  double rmse = 0.0;
  double mean = 0.0;
  double median = 0.0;
  double std = 0.0;
  double min = 0.0;
  double max = 0.0;
  double sse = 0.0;
};

/// Throws std::invalid_argument for an empty series.
ErrorStatistics computeStatistics(const std::vector<double>& errors);

}  // namespace supervins::eval
