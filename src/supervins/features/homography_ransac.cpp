#include "supervins/features/homography_ransac.h"

#include <stdexcept>

#include <opencv2/calib3d.hpp>

namespace supervins::features {

void HomographyRansac::reject(const std::vector<Eigen::Vector2d>& xy_a, const std::vector<Eigen::Vector2d>& xy_b,
                              std::vector<std::uint8_t>& inliers) {
  if (xy_a.size() != xy_b.size()) throw std::invalid_argument("HomographyRansac: point lists differ in size");
  const std::size_t n = xy_a.size();
  inliers.assign(n, 1);
  if (n < 5) return;
  // The principal point does not change the transfer error, so the virtual camera sits at 0.
  const double f = options_.virtual_focal_px;
  a_.resize(n);
  b_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    a_[i] = cv::Point2f(static_cast<float>(f * xy_a[i].x()), static_cast<float>(f * xy_a[i].y()));
    b_[i] = cv::Point2f(static_cast<float>(f * xy_b[i].x()), static_cast<float>(f * xy_b[i].y()));
  }
  // OpenCV's RANSAC and USAC draw from fixed-seed generators, so the result is reproducible.
  const cv::Mat H =
      cv::findHomography(a_, b_, options_.method, options_.threshold_px, mask_, 2000, options_.confidence);
  // Degenerate input (collinear points): no model, nothing can be rejected.
  if (H.empty() || mask_.size() != n) return;
  for (std::size_t i = 0; i < n; ++i) inliers[i] = mask_[i] ? 1 : 0;
}

}  // namespace supervins::features
