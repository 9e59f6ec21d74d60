#include "supervins/loop/keyframe_matcher.h"

#include <cmath>
#include <limits>
#include <numeric>

namespace supervins::loop {

void NearestNeighbourMatcher::matchGroup(const LoopKeyframe& query, const std::uint32_t* q, std::size_t nq,
                                         const LoopKeyframe& candidate, const std::uint32_t* c, std::size_t nc,
                                         std::vector<KeyframeMatch>& matches) {
  constexpr float inf = std::numeric_limits<float>::infinity();
  query_best_.assign(nq, Best{inf, inf, -1});
  candidate_best_.assign(nc, Best{inf, inf, -1});
  for (std::size_t i = 0; i < nq; ++i) {
    for (std::size_t j = 0; j < nc; ++j) {
      const float d2 = query.descriptors.squaredDistance(q[i], candidate.descriptors, c[j]);
      Best& bq = query_best_[i];
      if (d2 < bq.d1) {
        bq.d2 = bq.d1;
        bq.d1 = d2;
        bq.index = static_cast<std::int32_t>(j);
      } else if (d2 < bq.d2) {
        bq.d2 = d2;
      }
      Best& bc = candidate_best_[j];
      if (d2 < bc.d1) {
        bc.d2 = bc.d1;
        bc.d1 = d2;
        bc.index = static_cast<std::int32_t>(i);
      } else if (d2 < bc.d2) {
        bc.d2 = d2;
      }
    }
  }
  // Squared distances: d1 < ratio * d2  <=>  d1^2 < ratio^2 * d2^2. A lone candidate (no
  // second best) passes the ratio test; the mutual check still applies.
  const float ratio2 = config_.ratio * config_.ratio;
  for (std::size_t i = 0; i < nq; ++i) {
    const Best& bq = query_best_[i];
    if (bq.index < 0) continue;
    const Best& bc = candidate_best_[static_cast<std::size_t>(bq.index)];
    if (bc.index != static_cast<std::int32_t>(i)) continue;
    if (!(bq.d1 < ratio2 * bq.d2) || !(bc.d1 < ratio2 * bc.d2)) continue;
    matches.push_back({q[i], c[static_cast<std::size_t>(bq.index)]});
  }
}

void NearestNeighbourMatcher::match(const LoopKeyframe& query, const FeatureVector& query_direct,
                                    const LoopKeyframe& candidate, const FeatureVector& candidate_direct,
                                    std::vector<KeyframeMatch>& matches) {
  matches.clear();
  if (config_.only_candidate_points) {
    all_query_.resize(query.size());
    std::iota(all_query_.begin(), all_query_.end(), 0u);
    all_candidate_.clear();
    for (std::uint32_t j = 0; j < candidate.size(); ++j)
      if (candidate.hasPoint(j)) all_candidate_.push_back(j);
    matchGroup(query, all_query_.data(), all_query_.size(), candidate, all_candidate_.data(), all_candidate_.size(),
               matches);
    return;
  }
  if (!config_.use_direct_index) {
    all_query_.resize(query.size());
    all_candidate_.resize(candidate.size());
    std::iota(all_query_.begin(), all_query_.end(), 0u);
    std::iota(all_candidate_.begin(), all_candidate_.end(), 0u);
    matchGroup(query, all_query_.data(), all_query_.size(), candidate, all_candidate_.data(), all_candidate_.size(),
               matches);
    return;
  }
  // Walk the two sorted node lists; match within each shared node.
  std::size_t a = 0, b = 0;
  while (a < query_direct.nodes.size() && b < candidate_direct.nodes.size()) {
    if (query_direct.nodes[a] < candidate_direct.nodes[b]) {
      ++a;
    } else if (candidate_direct.nodes[b] < query_direct.nodes[a]) {
      ++b;
    } else {
      const std::uint32_t* q = query_direct.features.data() + query_direct.begin[a];
      const std::uint32_t* c = candidate_direct.features.data() + candidate_direct.begin[b];
      matchGroup(query, q, query_direct.begin[a + 1] - query_direct.begin[a], candidate, c,
                 candidate_direct.begin[b + 1] - candidate_direct.begin[b], matches);
      ++a;
      ++b;
    }
  }
}

}  // namespace supervins::loop
