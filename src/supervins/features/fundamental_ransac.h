#pragma once
// Outlier rejection between two views with a fundamental matrix fitted by RANSAC, on
// undistorted points (VINS' `rejectWithF`, the `F_threshold` key).
//
// The points come in on the undistorted normalised plane; they are mapped to a virtual pinhole
// camera with focal length `virtual_focal_px` so that the threshold reads in pixels whatever the
// real lens (VINS uses 460 px, about EuRoC's focal length, and the image centre). A model that
// fits the motion of a rigid scene leaves independent movers and wrong tracks as outliers.

#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

namespace supervins::features {

struct FundamentalRansacOptions {
  /// Largest distance to the epipolar line [virtual px] for an inlier (VINS' F_threshold: 1.0).
  double threshold_px = 1.0;
  /// Focal length of the virtual camera the threshold refers to (VINS: 460).
  double virtual_focal_px = 460.0;
  /// RANSAC confidence (VINS: 0.99).
  double confidence = 0.99;
  /// OpenCV's robust method: cv::RANSAC, or a USAC one such as cv::USAC_MAGSAC (MAGSAC++, which
  /// takes threshold_px as its largest threshold).
  int method = cv::RANSAC;
};

class FundamentalRansac {
 public:
  explicit FundamentalRansac(const FundamentalRansacOptions& options = {}) : options_(options) {}

  /// `inliers[i]` is 1 when pair i fits the model. Fewer than 8 pairs cannot be tested and are
  /// all kept. `image_size` places the virtual principal point at the image centre.
  void reject(const std::vector<Eigen::Vector2d>& xy_a, const std::vector<Eigen::Vector2d>& xy_b, cv::Size image_size,
              std::vector<std::uint8_t>& inliers);

 private:
  FundamentalRansacOptions options_;
  std::vector<cv::Point2f> a_;
  std::vector<cv::Point2f> b_;
  std::vector<std::uint8_t> mask_;
};

}  // namespace supervins::features
