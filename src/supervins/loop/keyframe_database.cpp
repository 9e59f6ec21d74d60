#include "supervins/loop/keyframe_database.h"

#include <algorithm>

namespace supervins::loop {

KeyframeIndex KeyframeDatabase::add(BowVector bow, FeatureVector direct) {
  const auto index = static_cast<KeyframeIndex>(bows_.size());
  for (const BowEntry& entry : bow) {
    if (entry.word >= inverted_.size()) inverted_.resize(static_cast<std::size_t>(entry.word) + 1);
    inverted_[entry.word].push_back({index, entry.weight});
  }
  bows_.push_back(std::move(bow));
  directs_.push_back(std::move(direct));
  scores_.push_back(0.0);
  return index;
}

void KeyframeDatabase::query(const BowVector& query, KeyframeIndex before, double min_score,
                             std::vector<DatabaseMatch>& results) {
  results.clear();
  touched_.clear();
  for (const BowEntry& entry : query) {
    if (entry.word >= inverted_.size()) continue;
    for (const Posting& posting : inverted_[entry.word]) {
      if (posting.keyframe >= before) break;  // postings are in keyframe order
      double& score = scores_[posting.keyframe];
      if (score == 0.0) touched_.push_back(posting.keyframe);
      // L1 score of normalised non-negative vectors: sum of min over shared words.
      score += std::min(entry.weight, posting.weight);
    }
  }
  for (const KeyframeIndex k : touched_) {
    if (scores_[k] >= min_score && scores_[k] > 0.0) results.push_back({k, scores_[k]});
    scores_[k] = 0.0;
  }
  std::sort(results.begin(), results.end(), [](const DatabaseMatch& a, const DatabaseMatch& b) {
    return a.score != b.score ? a.score > b.score : a.keyframe < b.keyframe;
  });
}

std::size_t KeyframeDatabase::memoryBytes() const {
  std::size_t bytes = inverted_.capacity() * sizeof(inverted_[0]) + scores_.capacity() * sizeof(double);
  for (const auto& postings : inverted_) bytes += postings.capacity() * sizeof(Posting);
  for (const auto& bow : bows_) bytes += bow.capacity() * sizeof(BowEntry) + sizeof(bow);
  for (const auto& d : directs_) {
    bytes += sizeof(d) + d.nodes.capacity() * sizeof(NodeId) +
             (d.begin.capacity() + d.features.capacity()) * sizeof(std::uint32_t);
  }
  return bytes;
}

}  // namespace supervins::loop
