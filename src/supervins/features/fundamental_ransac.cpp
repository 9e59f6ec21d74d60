#include "supervins/features/fundamental_ransac.h"

#include <stdexcept>

#include <opencv2/calib3d.hpp>

namespace supervins::features {

void FundamentalRansac::reject(const std::vector<Eigen::Vector2d>& xy_a, const std::vector<Eigen::Vector2d>& xy_b,
                               cv::Size image_size, std::vector<std::uint8_t>& inliers) {
  if (xy_a.size() != xy_b.size()) throw std::invalid_argument("FundamentalRansac: point lists differ in size");
  const std::size_t n = xy_a.size();
  inliers.assign(n, 1);
  if (n < 8) return;
  const double f = options_.virtual_focal_px;
  const double cx = image_size.width / 2.0;
  const double cy = image_size.height / 2.0;
  a_.resize(n);
  b_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    a_[i] = cv::Point2f(static_cast<float>(f * xy_a[i].x() + cx), static_cast<float>(f * xy_a[i].y() + cy));
    b_[i] = cv::Point2f(static_cast<float>(f * xy_b[i].x() + cx), static_cast<float>(f * xy_b[i].y() + cy));
  }
  // RANSAC and USAC draw their samples from fixed-seed generators, so the result is reproducible.
  const cv::Mat F = cv::findFundamentalMat(a_, b_, options_.method, options_.threshold_px, options_.confidence, mask_);
  // Degenerate input (all points on a line, no motion): no model, nothing can be rejected.
  if (F.empty() || mask_.size() != n) return;
  for (std::size_t i = 0; i < n; ++i) inliers[i] = mask_[i] ? 1 : 0;
}

}  // namespace supervins::features
