#pragma once
// The right-image observation of every current track by left-to-right KLT plus the stereo
// epipolar check (VINS-Fusion's stereo matching). Shared by the KLT tracker and the learned
// tracker's `learned_stereo_matcher: klt`.

#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core/types.hpp>

#include "supervins/camera/camera_model.h"
#include "supervins/features/image_pyramid.h"
#include "supervins/features/pyramidal_klt.h"
#include "supervins/features/stereo_epipolar_check.h"
#include "supervins/frontend/feature_tracker.h"

namespace supervins::frontend_detail {

/// Tracks `left_uv` (normalised `left_xy`) from `left` into `right`, lifts the results with
/// `right_camera` and drops those `epipolar` (optional) refuses: `status[i]` is 1 for a kept
/// match. Outputs have one entry per track and keep their allocation across frames. Adds the
/// counts to `stats.stereo_matched` / `stats.stereo_rejected`.
void matchRightByKlt(features::PyramidalKlt& klt, const features::ImagePyramid& left,
                     const features::ImagePyramid& right, const std::vector<cv::Point2f>& left_uv,
                     const std::vector<Eigen::Vector2d>& left_xy, const camera::CameraModel& right_camera,
                     const features::StereoEpipolarCheck* epipolar, std::vector<cv::Point2f>& right_uv,
                     std::vector<Eigen::Vector2d>& right_xy, std::vector<std::uint8_t>& status, TrackingStats& stats);

}  // namespace supervins::frontend_detail
