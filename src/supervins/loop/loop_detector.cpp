#include "supervins/loop/loop_detector.h"

#include <algorithm>

namespace supervins::loop {

std::optional<LoopCandidate> LoopDetector::detect(KeyframeDatabase& database, const BowVector& query,
                                                  double previous_score, KeyframeIndex query_index,
                                                  KeyframeIndex eligible_before) {
  const bool follows_last = consistent_ > 0 && query_index == last_query_ + 1;
  last_result_ = LoopQueryResult{};
  last_result_.previous_score = previous_score;
  const auto lose = [&]() -> std::optional<LoopCandidate> {
    consistent_ = 0;
    return std::nullopt;
  };
  if (previous_score < config_.min_previous_score || eligible_before == 0) return lose();

  last_result_.queried = true;
  database.query(query, eligible_before, config_.min_normalised_score * previous_score, matches_);
  if (matches_.empty()) return lose();

  // Islands over the matches sorted by keyframe index.
  std::sort(matches_.begin(), matches_.end(),
            [](const DatabaseMatch& a, const DatabaseMatch& b) { return a.keyframe < b.keyframe; });
  struct Island {
    KeyframeIndex first, last;
    double sum;
    DatabaseMatch best;
  };
  std::optional<Island> winner;
  Island current{matches_[0].keyframe, matches_[0].keyframe, 0.0, matches_[0]};
  const auto close = [&](const Island& island) {
    // Strictly greater sum wins, so on a tie the older island (first found) is kept.
    if (!winner || island.sum > winner->sum) winner = island;
  };
  for (const DatabaseMatch& m : matches_) {
    if (m.keyframe > current.last + static_cast<KeyframeIndex>(config_.island_gap)) {
      close(current);
      current = {m.keyframe, m.keyframe, 0.0, m};
    }
    current.last = m.keyframe;
    current.sum += m.score;
    if (m.score > current.best.score) current.best = m;
  }
  close(current);

  // Temporal consistency with the previous query's winner.
  const auto gap = static_cast<KeyframeIndex>(config_.max_island_distance);
  const bool overlaps = follows_last && winner->first <= last_last_ + gap && last_first_ <= winner->last + gap;
  consistent_ = overlaps ? consistent_ + 1 : 1;
  last_result_.has_winner = true;
  last_result_.keyframe = winner->best.keyframe;
  last_result_.score = winner->best.score;
  last_result_.normalised_score = winner->best.score / previous_score;
  last_result_.consistent_queries = consistent_;
  last_query_ = query_index;
  last_first_ = winner->first;
  last_last_ = winner->last;
  if (consistent_ < config_.temporal_consistency) return std::nullopt;

  LoopCandidate candidate;
  candidate.keyframe = winner->best.keyframe;
  candidate.score = winner->best.score;
  candidate.normalised_score = winner->best.score / previous_score;
  candidate.island_first = winner->first;
  candidate.island_last = winner->last;
  candidate.consistent_queries = consistent_;
  return candidate;
}

}  // namespace supervins::loop
