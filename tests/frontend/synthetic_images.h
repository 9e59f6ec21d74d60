#pragma once
// Synthetic images with known motion for front-end tests: a smooth random texture (corner-rich,
// so Shi-Tomasi finds plenty and KLT converges) that can be warped by a known map.

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "supervins/frontend/feature_tracker.h"

namespace supervins::test {

/// A width x height 8-bit texture: Gaussian-blurred white noise, contrast-stretched to 0..255.
/// `blur_sigma` [px] sets the blob size. The same seed gives the same image.
cv::Mat makeTexture(int width, int height, std::uint32_t seed, double blur_sigma = 2.5);

/// `source` warped by the 3x3 homography H (destination = H * source pixel), bilinear,
/// borders reflected so that no black edge appears.
cv::Mat warpByHomography(const cv::Mat& source, const cv::Matx33d& H, cv::Size size);

/// `source` moved by (dx, dy) px (subpixel, bilinear): pixel (u, v) of the result shows
/// source pixel (u - dx, v - dy).
cv::Mat shifted(const cv::Mat& source, double dx, double dy, cv::Size size);

/// A plane flown over for `frames` frames (20 Hz) while the camera turns, closes in and slides
/// (0.3 deg, 0.5 % and (2.1, -0.7) px a frame) with fresh sensor noise (sigma 4 grey levels) in
/// every `image_size` image, through `tracker`: the sorted errors [px] of the last frame's
/// observations of the tracks that started in the first frame, against where the plane's motion
/// puts them. Frame-to-frame KLT's small errors add up along such a track. `dropped`, when given,
/// receives the tracks the anchor refinement dropped.
std::vector<double> errorsAfterPlaneFlight(FeatureTracker& tracker, int frames, cv::Size image_size,
                                           int* dropped = nullptr);

}  // namespace supervins::test
