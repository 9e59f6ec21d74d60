#include "synthetic_images.h"

#include <random>

#include <opencv2/imgproc.hpp>

namespace supervins::test {

cv::Mat makeTexture(int width, int height, std::uint32_t seed, double blur_sigma) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> uniform(0.0F, 1.0F);
  cv::Mat noise(height, width, CV_32FC1);
  for (int r = 0; r < height; ++r)
    for (int c = 0; c < width; ++c) noise.at<float>(r, c) = uniform(rng);
  cv::Mat smooth;
  cv::GaussianBlur(noise, smooth, cv::Size(0, 0), blur_sigma, blur_sigma, cv::BORDER_REFLECT_101);
  cv::Mat out;
  cv::normalize(smooth, smooth, 0.0, 255.0, cv::NORM_MINMAX);
  smooth.convertTo(out, CV_8UC1);
  return out;
}

cv::Mat warpByHomography(const cv::Mat& source, const cv::Matx33d& H, cv::Size size) {
  cv::Mat out;
  cv::warpPerspective(source, out, cv::Mat(H), size, cv::INTER_LINEAR, cv::BORDER_REFLECT_101);
  return out;
}

cv::Mat shifted(const cv::Mat& source, double dx, double dy, cv::Size size) {
  const cv::Matx23d A(1, 0, dx, 0, 1, dy);
  cv::Mat out;
  cv::warpAffine(source, out, cv::Mat(A), size, cv::INTER_LINEAR, cv::BORDER_REFLECT_101);
  return out;
}

}  // namespace supervins::test
