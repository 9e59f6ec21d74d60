#pragma once
// Shi-Tomasi corners (minimum eigenvalue of the structure tensor) where a mask allows, at least
// `min_distance` apart: VINS-Fusion's detector, cv::goodFeaturesToTrack.

#include <vector>

#include <opencv2/core.hpp>

namespace supervins::features {

struct ShiTomasiOptions {
  /// Corners weaker than this fraction of the strongest corner's score are not returned
  /// (VINS-Fusion: 0.01).
  double quality_level = 0.01;
  /// Side of the structure-tensor window [px] (OpenCV's default, which VINS-Fusion uses).
  int block_size = 3;
};

class ShiTomasiDetector {
 public:
  explicit ShiTomasiDetector(const ShiTomasiOptions& options = {}) : options_(options) {}

  /// Appends up to `max_count` corners of `image` (8-bit grey) to `corners`, strongest first,
  /// only where `mask` (8-bit, same size; empty = everywhere) is non-zero and at least
  /// `min_distance` [px] from each other. Does nothing when `max_count` <= 0.
  void detect(const cv::Mat& image, const cv::Mat& mask, int max_count, double min_distance,
              std::vector<cv::Point2f>& corners);

 private:
  ShiTomasiOptions options_;
  std::vector<cv::Point2f> found_;
};

}  // namespace supervins::features
