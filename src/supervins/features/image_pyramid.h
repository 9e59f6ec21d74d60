#pragma once
// An image pyramid for pyramidal Lucas-Kanade, built once per image and kept across frames.
//
// cv::calcOpticalFlowPyrLK builds both pyramids on every call when it is given plain images.
// A tracker that runs forward flow, backward flow and stereo flow on the same image would build
// each pyramid two or three times, and every build touches fresh pages. Building it here once,
// into buffers that are reused frame after frame, removes both costs.

#include <vector>

#include <opencv2/core.hpp>

namespace supervins::features {

class ImagePyramid {
 public:
  /// Rebuilds the pyramid of `image` (8-bit grey) with `max_level` levels above the base, padded
  /// for windows up to `window` x `window`, and with the image derivatives that KLT needs. The
  /// level buffers are reused when the size does not change.
  void build(const cv::Mat& image, int window, int max_level);

  bool empty() const { return levels_.empty(); }
  cv::Size size() const { return size_; }
  int maxLevel() const { return max_level_; }
  /// The level list in the layout cv::buildOpticalFlowPyramid produces (image, derivatives, ...).
  const std::vector<cv::Mat>& levels() const { return levels_; }

 private:
  std::vector<cv::Mat> levels_;
  cv::Size size_;
  int max_level_ = 0;
};

}  // namespace supervins::features
