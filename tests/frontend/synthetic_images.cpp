#include "synthetic_images.h"

#include <algorithm>
#include <cmath>
#include <map>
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

std::vector<double> errorsAfterPlaneFlight(FeatureTracker& tracker, int frames, cv::Size image_size, int* dropped) {
  const cv::Mat texture = makeTexture(image_size.width + 200, image_size.height + 200, 71);
  const double cx = 0.5 * image_size.width;
  const double cy = 0.5 * image_size.height;
  auto homography = [&](int k) {
    const double a = 0.3 * k * M_PI / 180.0;
    const double s = std::pow(1.005, k);
    const cv::Matx33d to_centre(1, 0, -(cx + 100), 0, 1, -(cy + 100), 0, 0, 1);
    const cv::Matx33d from_centre(1, 0, cx + 2.1 * k, 0, 1, cy - 0.7 * k, 0, 0, 1);
    const cv::Matx33d rotate_zoom(s * std::cos(a), -s * std::sin(a), 0, s * std::sin(a), s * std::cos(a), 0, 0, 0, 1);
    return from_centre * rotate_zoom * to_centre;
  };
  auto apply = [](const cv::Matx33d& H, const Eigen::Vector2d& p) {
    const cv::Vec3d q = H * cv::Vec3d(p.x(), p.y(), 1.0);
    return Eigen::Vector2d(q[0] / q[2], q[1] / q[2]);
  };
  std::map<FeatureId, Eigen::Vector2d> first;  // texture coordinates of each track's first observation
  FeatureFrame frame;
  cv::RNG rng(5);
  if (dropped) *dropped = 0;
  for (int k = 0; k < frames; ++k) {
    const cv::Matx33d H = homography(k);
    const cv::Mat image = warpByHomography(texture, H, image_size);
    cv::Mat noise(image.size(), CV_16SC1);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, 4.0);
    cv::Mat noisy;
    cv::add(image, noise, noisy, cv::noArray(), CV_8UC1);
    frame = tracker.track({k * TimestampNs{50'000'000}, noisy, {}});
    if (dropped) *dropped += tracker.lastStats().rejected_anchor;
    for (const auto& o : frame.observations)
      if (k == 0 && o.camera == 0) first[o.id] = apply(H.inv(), o.uv);
  }
  std::vector<double> errors;
  const cv::Matx33d H = homography(frames - 1);
  for (const auto& o : frame.observations) {
    const auto it = first.find(o.id);
    if (o.camera == 0 && it != first.end()) errors.push_back((o.uv - apply(H, it->second)).norm());
  }
  std::sort(errors.begin(), errors.end());
  return errors;
}

}  // namespace supervins::test
