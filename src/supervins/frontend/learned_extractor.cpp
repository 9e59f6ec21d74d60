#include "supervins/frontend/learned_extractor.h"

#include <cmath>

#include <opencv2/imgproc.hpp>

namespace supervins {

LearnedExtractorOptions learnedExtractorOptions(const LearnedTrackerConfig& c, LearnedExtractorKind kind,
                                                const std::filesystem::path& weights) {
  LearnedExtractorOptions o;
  o.kind = kind;
  o.weights = weights;
  o.long_side = c.long_side;
  o.max_keypoints = c.max_keypoints;
  o.keypoint_threshold = static_cast<float>(c.keypoint_threshold);
  o.min_keypoints = c.min_keypoints;
  o.keypoint_threshold_min = static_cast<float>(c.keypoint_threshold_min);
  o.nms_radius = c.nms_radius;
  o.subpixel = nn::parseSubpixelRefinement(c.subpixel);
  o.subpixel_window = c.subpixel_window;
  o.precision = nn::parsePrecision(c.precision);
  return o;
}

LearnedExtractor::LearnedExtractor(const LearnedExtractorOptions& options) : options_(options) {
  if (options_.kind == LearnedExtractorKind::kSuperPoint) {
    auto config = nn::SuperPointConfig::fromWeights(options_.weights);
    config.max_keypoints = options_.max_keypoints;
    config.keypoint_threshold = options_.keypoint_threshold;
    config.min_keypoints = options_.min_keypoints;
    config.keypoint_threshold_min = options_.keypoint_threshold_min;
    config.nms_radius = options_.nms_radius;
    config.subpixel = options_.subpixel;
    config.subpixel_window = options_.subpixel_window;
    config.precision = options_.precision;
    superpoint_ = std::make_unique<nn::SuperPoint>(options_.weights, config);
  } else {
    nn::XFeatConfig config;
    config.max_keypoints = options_.max_keypoints;
    config.precision = options_.precision;
    xfeat_ = std::make_unique<nn::XFeat>(options_.weights, config);
  }
}

int LearnedExtractor::descriptorDim() const {
  return superpoint_ ? superpoint_->config().descriptor_dim : 64;
}

std::string LearnedExtractor::descriptorSpace() const {
  return superpoint_ ? nn::descriptorSpaceName(superpoint_->config()) : "xfeat";
}

void LearnedExtractor::moreKeypoints(const LearnedKeypoints& last, std::size_t max_keypoints, nn::Features& out) const {
  if (superpoint_) {
    superpoint_->moreKeypoints(last.net, max_keypoints, out);
  } else {
    out = last.net;
  }
}

const float* LearnedExtractor::denseDescriptors() const {
  return superpoint_ ? superpoint_->denseDescriptors() : nullptr;
}

int LearnedExtractor::cellsHigh() const { return superpoint_ ? superpoint_->cellsHigh() : 0; }
int LearnedExtractor::cellsWide() const { return superpoint_ ? superpoint_->cellsWide() : 0; }

cv::Size LearnedExtractor::networkSize(cv::Size size) const {
  const int long_side = std::max(size.width, size.height);
  if (options_.long_side <= 0 || options_.long_side >= long_side) return size;
  const double scale = static_cast<double>(options_.long_side) / long_side;
  return {std::max(1, static_cast<int>(std::lround(size.width * scale))),
          std::max(1, static_cast<int>(std::lround(size.height * scale)))};
}

void LearnedExtractor::extract(const cv::Mat& gray, LearnedKeypoints& out) {
  const cv::Size net_size = networkSize(gray.size());
  const cv::Mat* input = &gray;
  if (net_size != gray.size()) {
    // INTER_AREA averages the pixels a network pixel covers: no aliasing, less noise in the dark.
    cv::resize(gray, resized_, net_size, 0, 0, cv::INTER_AREA);
    input = &resized_;
  }
  if (superpoint_) {
    superpoint_->detectAndDescribe(*input, out.net);
  } else {
    xfeat_->detectAndDescribe(*input, out.net);
  }
  out.net_size = {net_size.width, net_size.height};
  // Pixel centres sit at integers in both images: u = (x + 0.5) * W / w - 0.5.
  const double sx = static_cast<double>(gray.cols) / net_size.width;
  const double sy = static_cast<double>(gray.rows) / net_size.height;
  out.uv.resize(out.net.size());
  for (std::size_t i = 0; i < out.net.size(); ++i) {
    const Eigen::Vector2f& k = out.net.keypoints[i];
    out.uv[i] = {(k.x() + 0.5) * sx - 0.5, (k.y() + 0.5) * sy - 0.5};
  }
}

}  // namespace supervins
