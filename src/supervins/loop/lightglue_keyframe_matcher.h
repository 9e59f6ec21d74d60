#pragma once
// LightGlue as the matcher of geometric verification: the same network the learned front end
// tracks with, on the keypoints and descriptors the keyframes keep. Its matches are denser and
// cleaner than nearest neighbours between views far apart, which is the case of a loop.

#include <memory>

#include "supervins/loop/keyframe_matcher.h"
#include "supervins/nn/lightglue.h"

namespace supervins::loop {

class LightGlueKeyframeMatcher final : public KeyframeMatcher {
 public:
  /// Throws InputError when the network's input dimension differs from `descriptor_dimension`.
  LightGlueKeyframeMatcher(std::unique_ptr<nn::LightGlue> network, int descriptor_dimension);
  void match(const LoopKeyframe& query, const FeatureVector& query_direct, const LoopKeyframe& candidate,
             const FeatureVector& candidate_direct, std::vector<KeyframeMatch>& matches) override;

 private:
  std::unique_ptr<nn::LightGlue> network_;
  nn::MatchResult result_;  // reused
  DescriptorMatrix query_floats_, candidate_floats_;  // reused
};

}  // namespace supervins::loop
