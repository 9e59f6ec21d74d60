#pragma once
// The min-distance mask that keeps tracked points spread over the image (VINS-Fusion's
// `min_dist`, the radius `r` of SuperVINS' matching enhancement).
//
// Points are visited from the longest track to the shortest; a point inside the disc of an
// already kept point is dropped, otherwise it is kept and its disc is marked taken. Long tracks
// therefore win over new ones, which is what the estimator wants: they carry the most
// parallax. The free part of the mask is where new points may be detected.

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

namespace supervins::features {

class SpreadMask {
 public:
  /// `track_lengths[i]` is how many frames point i has been seen in. On return `keep[i]` is 1
  /// for the points that survive; freeMask() is 255 where new points may go and 0 inside the
  /// discs of radius `radius` [px] around kept points. Ties in track length keep the earlier
  /// point, so the result does not depend on the sort implementation.
  void build(cv::Size image_size, double radius, const std::vector<cv::Point2f>& points,
             const std::vector<int>& track_lengths, std::vector<std::uint8_t>& keep);

  /// 8-bit mask, 255 = free. Valid until the next build().
  const cv::Mat& freeMask() const { return mask_; }

 private:
  cv::Mat mask_;
  std::vector<std::size_t> order_;
};

}  // namespace supervins::features
