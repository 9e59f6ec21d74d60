#include "supervins/eval/error_statistics.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace supervins::eval {

ErrorStatistics computeStatistics(const std::vector<double>& errors) {
  if (errors.empty()) throw std::invalid_argument("no errors to summarise");
  ErrorStatistics s;
  s.count = errors.size();
  const double n = static_cast<double>(errors.size());
  double sum = 0.0;
  for (const double e : errors) {
    sum += e;
    s.sse += e * e;
  }
  s.mean = sum / n;
  s.rmse = std::sqrt(s.sse / n);
  double variance = 0.0;
  for (const double e : errors) variance += (e - s.mean) * (e - s.mean);
  s.std = std::sqrt(variance / n);
  std::vector<double> sorted = errors;
  std::sort(sorted.begin(), sorted.end());
  s.min = sorted.front();
  s.max = sorted.back();
  const std::size_t mid = sorted.size() / 2;
  s.median = sorted.size() % 2 == 1 ? sorted[mid] : 0.5 * (sorted[mid - 1] + sorted[mid]);
  return s;
}

}  // namespace supervins::eval
