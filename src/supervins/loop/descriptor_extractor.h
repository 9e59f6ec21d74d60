#pragma once
// Where descriptors come from: an interface that SuperPoint (nn/), SIFT (OpenCV) and later
// XFeat are wrapped in, so that vocabulary training and loop closure do not care which network
// made them. Each extractor names its DescriptorKind; vocabularies and maps record it.

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>

#include "supervins/loop/descriptor_kind.h"
#include "supervins/nn/features.h"

namespace supervins::loop {

class DescriptorExtractor {
 public:
  virtual ~DescriptorExtractor() = default;
  virtual const DescriptorKind& kind() const = 0;
  /// Keypoints (pixels) and their L2-normalised descriptors of an 8-bit grey image; reuses
  /// `out`'s storage.
  virtual void extract(const cv::Mat& gray, nn::Features& out) = 0;
  /// Descriptors of the image last given to extract() at arbitrary pixels (the features the
  /// estimator has 3D points for: loop verification needs descriptors exactly there), written
  /// row-major and L2-normalised into `out`. Returns false when this extractor cannot describe
  /// arbitrary points; the caller then falls back to the nearest extracted keypoint.
  virtual bool describeAt(const std::vector<Eigen::Vector2f>& /*pixels*/, std::vector<float>& /*out*/) { return false; }
};

struct DescriptorExtractorOptions {
  /// "superpoint" or "xfeat" (both need `weights`, safetensors), or "sift" (OpenCV, 128-d,
  /// no weights).
  std::string name = "superpoint";
  std::filesystem::path weights;
  /// Keep at most this many keypoints per image (the strongest).
  int max_features = 1000;
};

/// Throws ConfigError-style InputError for an unknown name or missing weights.
std::unique_ptr<DescriptorExtractor> makeDescriptorExtractor(const DescriptorExtractorOptions& options);
/// Names makeDescriptorExtractor accepts.
std::vector<std::string> descriptorExtractorNames();

/// The descriptors of `features` as a matrix (one row each), copied.
DescriptorMatrix descriptorMatrix(const nn::Features& features);

}  // namespace supervins::loop
