#include "supervins/loop/descriptor_extractor.h"

#include <algorithm>
#include <stdexcept>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <opencv2/features2d.hpp>

#include "supervins/common/error.h"
#include "supervins/nn/dense_ops.h"
#include "supervins/nn/superpoint.h"
#include "supervins/nn/xfeat.h"

namespace supervins::loop {

namespace {

// OpenCV's SIFT, descriptors L2-normalised like the learned ones. A classical stand-in that
// needs no weights: enough to train and test vocabularies on real images.
class SiftExtractor final : public DescriptorExtractor {
 public:
  explicit SiftExtractor(int max_features) : sift_(cv::SIFT::create(max_features)), kind_{"sift", 128} {}
  const DescriptorKind& kind() const override { return kind_; }
  void extract(const cv::Mat& gray, nn::Features& out) override {
    keypoints_.clear();
    sift_->detectAndCompute(gray, cv::noArray(), keypoints_, descriptors_);
    out.clear();
    out.descriptor_dim = kind_.dimension;
    out.image_width = gray.cols;
    out.image_height = gray.rows;
    for (std::size_t i = 0; i < keypoints_.size(); ++i) {
      const float* d = descriptors_.ptr<float>(static_cast<int>(i));
      double norm = 0.0;
      for (int j = 0; j < kind_.dimension; ++j) norm += static_cast<double>(d[j]) * d[j];
      if (!(norm > 0.0)) continue;
      const auto inverse = static_cast<float>(1.0 / std::sqrt(norm));
      out.keypoints.emplace_back(keypoints_[i].pt.x, keypoints_[i].pt.y);
      out.scores.push_back(keypoints_[i].response);
      for (int j = 0; j < kind_.dimension; ++j) out.descriptors.push_back(d[j] * inverse);
    }
  }

 private:
  cv::Ptr<cv::SIFT> sift_;
  DescriptorKind kind_;
  std::vector<cv::KeyPoint> keypoints_;
  cv::Mat descriptors_;
};

class SuperPointExtractor final : public DescriptorExtractor {
 public:
  SuperPointExtractor(const std::filesystem::path& weights, int max_features)
      : network_(weights, configFor(weights, max_features)) {
    const auto& c = network_.config();
    // Lighter variants live in other descriptor spaces: their widths are part of the name.
    kind_.extractor = nn::descriptorSpaceName(c);
    kind_.dimension = c.descriptor_dim;
  }
  const DescriptorKind& kind() const override { return kind_; }
  void extract(const cv::Mat& gray, nn::Features& out) override {
    network_.detectAndDescribe(gray, out);
    image_width_ = out.image_width;
    image_height_ = out.image_height;
  }
  // The same bilinear sampling of the (already normalised) dense descriptor map that
  // detectAndDescribe applies at its own keypoints, so both kinds of point share one space.
  bool describeAt(const std::vector<Eigen::Vector2f>& pixels, std::vector<float>& out) override {
    const int dim = network_.config().descriptor_dim;
    out.resize(pixels.size() * static_cast<std::size_t>(dim));
    if (pixels.empty()) return true;
    if (image_width_ == 0) throw std::logic_error("SuperPointExtractor::describeAt before extract");
    nn::sampleDenseDescriptors(network_.denseDescriptors(), network_.cellsHigh(), network_.cellsWide(), dim,
                               image_width_, image_height_, pixels.data(), pixels.size(), out.data());
    return true;
  }

 private:
  static nn::SuperPointConfig configFor(const std::filesystem::path& weights, int max_features) {
    nn::SuperPointConfig config = nn::SuperPointConfig::fromWeights(weights);
    config.max_keypoints = max_features;
    return config;
  }
  nn::SuperPoint network_;
  DescriptorKind kind_;
  int image_width_ = 0;
  int image_height_ = 0;
};

// XFeat with its official post-processing (64-d descriptors).
class XFeatExtractor final : public DescriptorExtractor {
 public:
  XFeatExtractor(const std::filesystem::path& weights, int max_features)
      : network_(weights, configFor(max_features)), kind_{"xfeat", 64} {}
  const DescriptorKind& kind() const override { return kind_; }
  void extract(const cv::Mat& gray, nn::Features& out) override { network_.detectAndDescribe(gray, out); }

 private:
  static nn::XFeatConfig configFor(int max_features) {
    nn::XFeatConfig config;
    config.max_keypoints = max_features;
    return config;
  }
  nn::XFeat network_;
  DescriptorKind kind_;
};

}  // namespace

std::vector<std::string> descriptorExtractorNames() {
  return {"superpoint", "xfeat", "sift"};
}

std::unique_ptr<DescriptorExtractor> makeDescriptorExtractor(const DescriptorExtractorOptions& options) {
  if (options.max_features < 1)
    throw InputError(fmt::format("max features must be >= 1, got {}", options.max_features));
  if (options.name == "sift") return std::make_unique<SiftExtractor>(options.max_features);
  if (options.name == "superpoint" || options.name == "xfeat") {
    if (options.weights.empty()) {
      throw InputError(
          fmt::format("the {} extractor needs its weights (a safetensors file, e.g. from "
                      "training/convert_official.py or training/onnx_to_safetensors.py); pass --weights FILE",
                      options.name));
    }
    if (options.name == "xfeat") return std::make_unique<XFeatExtractor>(options.weights, options.max_features);
    return std::make_unique<SuperPointExtractor>(options.weights, options.max_features);
  }
  throw InputError(
      fmt::format("unknown extractor '{}' (known: {})", options.name, fmt::join(descriptorExtractorNames(), ", ")));
}

DescriptorMatrix descriptorMatrix(const nn::Features& features) {
  const auto n = static_cast<Eigen::Index>(features.size());
  if (n == 0) return DescriptorMatrix(0, features.descriptor_dim);
  return Eigen::Map<const DescriptorMatrix>(features.descriptors.data(), n, features.descriptor_dim);
}

}  // namespace supervins::loop
