#pragma once
// The keyframe database: every keyframe's bag of words and direct index, plus the inverted
// index (word -> keyframes that contain it with their weights) that makes a query cost only
// the postings of the query's own words, not a pass over all keyframes.

#include <cstddef>
#include <cstdint>
#include <vector>

#include "supervins/loop/bow_vector.h"

namespace supervins::loop {

/// Position of a keyframe in the database (insertion order, from 0).
using KeyframeIndex = std::uint32_t;

struct DatabaseMatch {
  KeyframeIndex keyframe = 0;
  double score = 0.0;  ///< L1 score against the query, in [0, 1]
};

class KeyframeDatabase {
 public:
  /// Appends a keyframe; returns its index.
  KeyframeIndex add(BowVector bow, FeatureVector direct);

  std::size_t size() const { return bows_.size(); }
  const BowVector& bow(KeyframeIndex k) const { return bows_[k]; }
  const FeatureVector& direct(KeyframeIndex k) const { return directs_[k]; }

  /// Every keyframe with index < `before` whose L1 score against `query` is at least
  /// `min_score` (and > 0), best first (ties: lower index first). Reuses its scratch buffers,
  /// so a query allocates nothing once the database has stopped growing; not thread-safe.
  void query(const BowVector& query, KeyframeIndex before, double min_score, std::vector<DatabaseMatch>& results);

  /// Bytes held by the bags of words, direct and inverted index.
  std::size_t memoryBytes() const;

 private:
  struct Posting {
    KeyframeIndex keyframe;
    float weight;
  };
  std::vector<BowVector> bows_;
  std::vector<FeatureVector> directs_;
  /// Indexed by word; postings in increasing keyframe order. Grown to the largest word seen.
  std::vector<std::vector<Posting>> inverted_;
  std::vector<double> scores_;  ///< scratch, one per keyframe, kept at zero between queries
  std::vector<KeyframeIndex> touched_;
};

}  // namespace supervins::loop
