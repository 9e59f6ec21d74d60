#pragma once
// Outlier rejection between two views with a homography fitted by RANSAC on the undistorted
// normalised plane: the SuperVINS matching enhancement's model (its `ransacReprojThreshold`).
//
// A homography is exact for a pure rotation or a planar scene and close for the small baselines
// between consecutive frames of a distant scene; it is stricter than a fundamental matrix
// (a point must land near one position, not anywhere on a line), so it catches wrong matches that
// happen to lie along the epipolar line. The points are mapped to a virtual pinhole camera with
// focal length `virtual_focal_px`, so the threshold reads in pixels whatever the real lens.

#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

namespace supervins::features {

struct HomographyRansacOptions {
  /// Largest transfer error [virtual px] of an inlier.
  double threshold_px = 1.0;
  /// Focal length of the virtual camera the threshold refers to (VINS: 460).
  double virtual_focal_px = 460.0;
  /// RANSAC confidence.
  double confidence = 0.995;
  /// OpenCV's robust method: cv::RANSAC, or a USAC one such as cv::USAC_MAGSAC (MAGSAC++, which
  /// takes threshold_px as its largest threshold).
  int method = cv::RANSAC;
};

class HomographyRansac {
 public:
  explicit HomographyRansac(const HomographyRansacOptions& options = {}) : options_(options) {}

  /// `inliers[i]` is 1 when pair i fits the model. Fewer than 5 pairs (4 fit any homography
  /// exactly) cannot be tested and are all kept.
  void reject(const std::vector<Eigen::Vector2d>& xy_a, const std::vector<Eigen::Vector2d>& xy_b,
              std::vector<std::uint8_t>& inliers);

 private:
  HomographyRansacOptions options_;
  std::vector<cv::Point2f> a_;
  std::vector<cv::Point2f> b_;
  std::vector<std::uint8_t> mask_;
};

}  // namespace supervins::features
