#pragma once
// Small helpers both trackers use on their per-track parallel arrays (ids, lengths, pixels,
// normalised points): filtering them in step, and converting OpenCV pixels to Eigen and back.

#include <cstdint>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core/types.hpp>

namespace supervins::frontend_detail {

/// Keeps the elements whose flag is set, in order (in place: no allocation).
template <typename T>
void keepFlagged(std::vector<T>& values, const std::vector<std::uint8_t>& keep) {
  std::size_t out = 0;
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (keep[i]) values[out++] = std::move(values[i]);
  }
  values.resize(out);
}

inline Eigen::Vector2d toEigen(const cv::Point2f& p) {
  return {static_cast<double>(p.x), static_cast<double>(p.y)};
}

inline cv::Point2f toPoint(const Eigen::Vector2d& p) {
  return {static_cast<float>(p.x()), static_cast<float>(p.y())};
}

}  // namespace supervins::frontend_detail
