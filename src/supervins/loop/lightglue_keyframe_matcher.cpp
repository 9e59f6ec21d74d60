#include "supervins/loop/lightglue_keyframe_matcher.h"

#include <fmt/format.h>

#include "supervins/common/error.h"

namespace supervins::loop {

LightGlueKeyframeMatcher::LightGlueKeyframeMatcher(std::unique_ptr<nn::LightGlue> network, int descriptor_dimension)
    : network_(std::move(network)) {
  if (!network_) throw std::invalid_argument("LightGlueKeyframeMatcher needs a network");
  if (network_->config().input_dim != descriptor_dimension) {
    throw InputError(fmt::format("LightGlue takes {}-d descriptors, the keyframes have {}-d ones",
                                 network_->config().input_dim, descriptor_dimension));
  }
}

void LightGlueKeyframeMatcher::match(const LoopKeyframe& query, const FeatureVector& /*query_direct*/,
                                     const LoopKeyframe& candidate, const FeatureVector& /*candidate_direct*/,
                                     std::vector<KeyframeMatch>& matches) {
  matches.clear();
  if (query.size() == 0 || candidate.size() == 0) return;
  // The network takes floats: the stored (int8) descriptors dequantised into reused buffers.
  query.descriptors.toFloat(query_floats_);
  candidate.descriptors.toFloat(candidate_floats_);
  network_->match(query.pixels, query_floats_.data(), query.image_size, candidate.pixels, candidate_floats_.data(),
                  candidate.image_size, result_);
  for (const nn::Match& m : result_.matches) {
    matches.push_back({static_cast<std::uint32_t>(m.index0), static_cast<std::uint32_t>(m.index1)});
  }
}

}  // namespace supervins::loop
