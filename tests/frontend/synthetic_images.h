#pragma once
// Synthetic images with known motion for front-end tests: a smooth random texture (corner-rich,
// so Shi-Tomasi finds plenty and KLT converges) that can be warped by a known map.

#include <cstdint>

#include <opencv2/core.hpp>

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

}  // namespace supervins::test
