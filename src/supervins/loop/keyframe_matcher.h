#pragma once
// Putative feature correspondences between a query keyframe and a loop candidate, the input of
// geometric verification. An interface, so that LightGlue (lightglue_keyframe_matcher.h) and
// plain descriptor matching are interchangeable.

#include <cstdint>
#include <vector>

#include "supervins/loop/bow_vector.h"
#include "supervins/loop/loop_keyframe.h"

namespace supervins::loop {

struct KeyframeMatch {
  std::uint32_t query = 0;      ///< feature index in the query keyframe
  std::uint32_t candidate = 0;  ///< feature index in the candidate keyframe
};

class KeyframeMatcher {
 public:
  virtual ~KeyframeMatcher() = default;
  /// Replaces `matches`. The direct indices come from the same vocabulary level.
  virtual void match(const LoopKeyframe& query, const FeatureVector& query_direct, const LoopKeyframe& candidate,
                     const FeatureVector& candidate_direct, std::vector<KeyframeMatch>& matches) = 0;
};

struct NearestNeighbourMatcherConfig {
  /// Lowe's ratio: best distance < ratio * second best (L2 distances). 0.9: PnP RANSAC sorts
  /// out the extra wrong matches, and a revisit 20-30 deg turned keeps more right ones.
  float ratio = 0.9f;
  /// Compare only features that fell in the same vocabulary node (the direct index, as DBoW
  /// does): ~k^level fewer comparisons. Off: all pairs.
  bool use_direct_index = true;
  /// Match only the candidate's features that carry a 3D point (the only ones PnP can use)
  /// against all of the query's, brute force: the ratio test still looks at every query
  /// feature, but a point is no longer lost because its descriptor fell into another
  /// vocabulary node than its match, or because an extracted keypoint without a point won the
  /// mutual check. Overrides use_direct_index. (VINS-Fusion matches its points against all of
  /// the other keyframe's descriptors the same way.)
  bool only_candidate_points = true;
};

/// Mutual nearest neighbours in descriptor space that pass the ratio test.
class NearestNeighbourMatcher final : public KeyframeMatcher {
 public:
  explicit NearestNeighbourMatcher(NearestNeighbourMatcherConfig config = {}) : config_(config) {}
  void match(const LoopKeyframe& query, const FeatureVector& query_direct, const LoopKeyframe& candidate,
             const FeatureVector& candidate_direct, std::vector<KeyframeMatch>& matches) override;

 private:
  struct Best {
    float d1 = 0, d2 = 0;
    std::int32_t index = -1;
  };
  void matchGroup(const LoopKeyframe& query, const std::uint32_t* q, std::size_t nq, const LoopKeyframe& candidate,
                  const std::uint32_t* c, std::size_t nc, std::vector<KeyframeMatch>& matches);

  NearestNeighbourMatcherConfig config_;
  std::vector<Best> query_best_, candidate_best_;  // reused scratch
  std::vector<std::uint32_t> all_query_, all_candidate_;
};

}  // namespace supervins::loop
