#pragma once
// Loop candidates from the keyframe database, DBoW2-style:
// 1. the query's score against the previous keyframe normalises every score (a feature-poor
//    image scores low against everything, a rich one high); queries whose previous score is
//    too low carry no information and are skipped;
// 2. matches above the normalised threshold that are close in the database (consecutive
//    keyframes of one pass) are grouped into islands; the island with the highest summed
//    score wins, represented by its best keyframe;
// 3. temporal consistency: the winning island must overlap the previous queries' winners for a
//    number of consecutive keyframes before it is reported.
// Recent keyframes (same session, younger than a time window) are excluded by the caller
// through `eligible_before`. Geometric verification comes after (geometric_verifier.h).

#include <optional>
#include <vector>

#include "supervins/loop/keyframe_database.h"

namespace supervins::loop {

struct LoopDetectorConfig {
  /// Queries scoring below this against the previous keyframe are skipped (DBoW2's default).
  double min_previous_score = 0.005;
  /// alpha: a match needs score / previous-score >= this (DBoW2's default 0.3).
  double min_normalised_score = 0.3;
  /// Matches whose keyframe indices differ by at most this form one island.
  int island_gap = 3;
  /// Consecutive queries whose winning islands overlap needed before a candidate is reported
  /// (1 = no temporal check). DBoW2 uses 3 at 1-2 Hz keyframes; 2 suits our keyframe rate.
  int temporal_consistency = 2;
  /// Winning islands of consecutive queries "overlap" when their keyframe ranges are at most
  /// this far apart.
  int max_island_distance = 3;
};

struct LoopCandidate {
  KeyframeIndex keyframe = 0;     ///< best keyframe of the winning island
  double score = 0.0;             ///< its L1 score
  double normalised_score = 0.0;  ///< score / previous-score
  KeyframeIndex island_first = 0;
  KeyframeIndex island_last = 0;
  int consistent_queries = 0;  ///< how many consecutive queries agreed on the place
};

/// What the last query found, whether or not it became a candidate (for the recall benchmark's
/// precision-recall curve of the scores: every query's best place, its score, and whether the
/// temporal check let it through).
struct LoopQueryResult {
  bool queried = false;      ///< false: skipped (previous score too low, or nothing eligible)
  bool has_winner = false;   ///< a database match above the normalised threshold
  KeyframeIndex keyframe = 0;  ///< best keyframe of the winning island
  double score = 0.0;
  double normalised_score = 0.0;
  double previous_score = 0.0;
  int consistent_queries = 0;
};

class LoopDetector {
 public:
  explicit LoopDetector(LoopDetectorConfig config = {}) : config_(config) {}

  /// Queries the database (keyframes with index < eligible_before) for the keyframe with
  /// index `query_index`, which is not yet in the database; `previous_score` is its L1 score
  /// against the previous keyframe. Returns a candidate once temporal consistency holds.
  std::optional<LoopCandidate> detect(KeyframeDatabase& database, const BowVector& query, double previous_score,
                                      KeyframeIndex query_index, KeyframeIndex eligible_before);

  /// Forget the temporal history (e.g. after tracking was lost and VIO restarted).
  void reset() { consistent_ = 0; }
  const LoopDetectorConfig& config() const { return config_; }
  /// The last call's result (also set when it returned no candidate).
  const LoopQueryResult& lastQuery() const { return last_result_; }

 private:
  LoopDetectorConfig config_;
  std::vector<DatabaseMatch> matches_;
  // Temporal state: the last query and its winning island.
  KeyframeIndex last_query_ = 0;
  KeyframeIndex last_first_ = 0;
  KeyframeIndex last_last_ = 0;
  int consistent_ = 0;
  LoopQueryResult last_result_;
};

}  // namespace supervins::loop
