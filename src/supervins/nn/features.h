#pragma once
// What a learned extractor hands to a matcher: keypoints in the input image's pixels, their
// scores, and one L2-normalised descriptor per keypoint (row-major N x D). Plain vectors so that
// a caller reusing one Features object across frames keeps its capacity (no per-frame allocation
// once the largest frame has been seen).

#include <span>
#include <vector>

#include <Eigen/Core>

namespace supervins::nn {

struct Features {
  std::vector<Eigen::Vector2f> keypoints;  ///< (x, y) pixels, pixel centres at integers
  std::vector<float> scores;               ///< detector confidence, descending
  std::vector<float> descriptors;          ///< keypoints.size() x descriptor_dim, row-major
  int descriptor_dim = 0;
  int image_width = 0;  ///< size of the image the keypoints refer to
  int image_height = 0;

  std::size_t size() const { return keypoints.size(); }
  std::span<const float> descriptor(std::size_t i) const {
    return {descriptors.data() + i * static_cast<std::size_t>(descriptor_dim),
            static_cast<std::size_t>(descriptor_dim)};
  }
  void clear() {
    keypoints.clear();
    scores.clear();
    descriptors.clear();
  }
};

}  // namespace supervins::nn
