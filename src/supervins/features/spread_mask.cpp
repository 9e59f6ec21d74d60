#include "supervins/features/spread_mask.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

namespace supervins::features {

void SpreadMask::build(cv::Size image_size, double radius, const std::vector<cv::Point2f>& points,
                       const std::vector<int>& track_lengths, std::vector<std::uint8_t>& keep) {
  if (track_lengths.size() != points.size()) throw std::invalid_argument("SpreadMask: one track length per point");
  mask_.create(image_size, CV_8UC1);  // reuses the buffer when the size is unchanged
  mask_.setTo(255);
  order_.resize(points.size());
  std::iota(order_.begin(), order_.end(), std::size_t{0});
  std::stable_sort(order_.begin(), order_.end(),
                   [&](std::size_t a, std::size_t b) { return track_lengths[a] > track_lengths[b]; });
  keep.assign(points.size(), 0);
  const int r = static_cast<int>(std::lround(radius));
  for (const std::size_t i : order_) {
    const cv::Point pixel(static_cast<int>(std::lround(points[i].x)), static_cast<int>(std::lround(points[i].y)));
    if (pixel.x < 0 || pixel.y < 0 || pixel.x >= image_size.width || pixel.y >= image_size.height) continue;
    if (mask_.at<std::uint8_t>(pixel) == 0) continue;
    keep[i] = 1;
    cv::circle(mask_, pixel, std::max(r, 0), cv::Scalar(0), cv::FILLED);  // r = 0 marks the pixel itself
  }
}

}  // namespace supervins::features
