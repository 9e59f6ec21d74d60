#pragma once
// What a learned front end's network computed on one cam0 image: its keypoints (in the original
// image's pixels), their scores and L2-normalised descriptors, and, for SuperPoint, the dense
// descriptor map the descriptors were sampled from, so that a later stage can describe arbitrary
// pixels (the estimator's landmarks) in the same space. The arrow Frontend -> Loop closure: the
// loop stage describes a keyframe with it instead of running a network a second time. A plain
// value in `types`, which both sides depend on; neither depends on the other.

#include <cstddef>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "supervins/common/time.h"

namespace supervins {

struct FrameFeatures {
  /// Camera time stamp of the frame (FeatureFrame::t).
  TimestampNs t = 0;
  /// The descriptor space, as the loop's DescriptorKind names it: the extractor ("superpoint",
  /// "superpoint-16-32-64-64-128" for a lighter variant, "xfeat") and the floats per descriptor;
  /// and the weights file the network loaded (the same architecture with other weights is
  /// another space).
  std::string extractor;
  int descriptor_dim = 0;
  std::string weights;

  /// Size of the original image (width, height) and of the image the network saw.
  Eigen::Vector2i image_size = Eigen::Vector2i::Zero();
  Eigen::Vector2i network_size = Eigen::Vector2i::Zero();

  /// Keypoints in original-image pixels (pixel centres at integers), strongest first.
  std::vector<Eigen::Vector2f> keypoints;
  std::vector<float> scores;
  /// keypoints.size() x descriptor_dim, row-major, each row L2-normalised.
  std::vector<float> descriptors;

  /// SuperPoint's dense descriptor map, (cells_high, cells_wide, descriptor_dim) row-major, of
  /// the network's (padded) input; empty when the extractor has none (XFeat).
  std::vector<float> dense;
  int cells_high = 0;
  int cells_wide = 0;

  std::size_t size() const { return keypoints.size(); }
  bool hasDenseMap() const { return !dense.empty() && cells_high > 0 && cells_wide > 0; }
  /// Empties the arrays, keeping their storage.
  void clear() {
    keypoints.clear();
    scores.clear();
    descriptors.clear();
    dense.clear();
    cells_high = cells_wide = 0;
  }
};

}  // namespace supervins
