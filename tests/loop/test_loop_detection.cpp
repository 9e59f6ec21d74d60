// Keyframe database and loop candidates: inverted-index scores equal the brute-force L1
// score; candidates need the normalised score, come from the best island, respect the recency
// window and need temporal consistency.

#include <algorithm>
#include <random>

#include <gtest/gtest.h>

#include "supervins/loop/keyframe_database.h"
#include "supervins/loop/loop_detector.h"

namespace supervins::loop {
namespace {

// A bag of words over a few of `words` words with random positive weights, L1-normalised.
BowVector randomBow(std::mt19937_64& rng, int words, int present) {
  std::uniform_int_distribution<int> word(0, words - 1);
  std::uniform_real_distribution<float> weight(0.1f, 1.0f);
  std::map<WordId, float> entries;
  while (static_cast<int>(entries.size()) < present) entries[static_cast<WordId>(word(rng))] = weight(rng);
  BowVector bow;
  float sum = 0.0f;
  for (const auto& [w, v] : entries) sum += v;
  for (const auto& [w, v] : entries) bow.push_back({w, v / sum});
  return bow;
}

// "Places": keyframe k sees words [10 k, 10 k + 60) with equal weights, so neighbours share
// most words and keyframes 6+ apart share none — like a camera moving along a corridor.
BowVector placeBow(int position) {
  BowVector bow;
  for (int w = 0; w < 60; ++w) bow.push_back({static_cast<WordId>(10 * position + w), 1.0f / 60.0f});
  return bow;
}

TEST(KeyframeDatabase, InvertedIndexScoresEqualBruteForce) {
  std::mt19937_64 rng(1);
  KeyframeDatabase db;
  std::vector<BowVector> bows;
  for (int k = 0; k < 200; ++k) {
    bows.push_back(randomBow(rng, 500, 40));
    db.add(bows.back(), {});
  }
  std::vector<DatabaseMatch> results;
  for (int q = 0; q < 20; ++q) {
    const BowVector query = randomBow(rng, 500, 40);
    const KeyframeIndex before = 150;
    db.query(query, before, 0.02, results);
    std::vector<DatabaseMatch> expected;
    for (KeyframeIndex k = 0; k < before; ++k) {
      const double s = l1Score(query, bows[k]);
      if (s >= 0.02 && s > 0.0) expected.push_back({k, s});
    }
    std::sort(expected.begin(), expected.end(), [](const auto& a, const auto& b) {
      return a.score != b.score ? a.score > b.score : a.keyframe < b.keyframe;
    });
    ASSERT_EQ(results.size(), expected.size());
    for (std::size_t i = 0; i < results.size(); ++i) {
      EXPECT_EQ(results[i].keyframe, expected[i].keyframe);
      EXPECT_DOUBLE_EQ(results[i].score, expected[i].score);
    }
  }
  // A second query gives the same answer: the scratch scores were reset.
  const BowVector query = randomBow(rng, 500, 40);
  std::vector<DatabaseMatch> again;
  db.query(query, 200, 0.0, results);
  db.query(query, 200, 0.0, again);
  ASSERT_EQ(results.size(), again.size());
  for (std::size_t i = 0; i < results.size(); ++i) EXPECT_EQ(results[i].score, again[i].score);
}

struct Corridor {
  KeyframeDatabase db;
  LoopDetector detector;
  std::vector<BowVector> bows;
  explicit Corridor(LoopDetectorConfig config = {}) : detector(config) {}
  // Adds a keyframe at `position`; the detector may look at keyframes before `eligible_before`.
  std::optional<LoopCandidate> visit(int position, KeyframeIndex eligible_before) {
    const BowVector bow = placeBow(position);
    const auto index = static_cast<KeyframeIndex>(bows.size());
    const double previous = bows.empty() ? 0.0 : l1Score(bow, bows.back());
    auto candidate = detector.detect(db, bow, previous, index, eligible_before);
    db.add(bow, {});
    bows.push_back(bow);
    return candidate;
  }
};

TEST(LoopDetector, FindsTheRevisitedPlaceAfterTemporalConsistency) {
  Corridor corridor;  // temporal_consistency = 2
  // First pass along positions 0..39: nothing eligible is similar (recent ones excluded).
  for (int p = 0; p < 40; ++p) {
    const auto index = static_cast<KeyframeIndex>(p);
    EXPECT_FALSE(corridor.visit(p, index > 20 ? index - 20 : 0)) << "first pass, position " << p;
  }
  // Second pass over positions 5..9. The jump from 39 to 5 shares no word with the previous
  // keyframe, so position 5 is skipped; 6 starts consistency; 7, 8, 9 report.
  std::vector<std::optional<LoopCandidate>> found;
  for (int p = 5; p < 10; ++p) found.push_back(corridor.visit(p, 20));
  EXPECT_FALSE(found[0]) << "no information against the previous keyframe";
  EXPECT_FALSE(found[1]) << "needs two consistent queries";
  for (std::size_t i = 2; i < found.size(); ++i) {
    ASSERT_TRUE(found[i]) << "revisit " << i;
    EXPECT_EQ(found[i]->keyframe, static_cast<KeyframeIndex>(5 + i)) << "best keyframe is the same place";
    EXPECT_LE(found[i]->island_first, found[i]->keyframe);
    EXPECT_GE(found[i]->island_last, found[i]->keyframe);
    EXPECT_GE(found[i]->consistent_queries, 2);
    EXPECT_GE(found[i]->normalised_score, 0.3);
  }
}

TEST(LoopDetector, RecentKeyframesAreNeverCandidates) {
  Corridor corridor;
  for (int p = 0; p < 30; ++p) corridor.visit(p, 0);
  // Standing still at position 29 for a while: all similar keyframes are too recent.
  for (int i = 0; i < 5; ++i) EXPECT_FALSE(corridor.visit(29, 25));
}

// The first `from_a` words of place a and the rest from place b.
BowVector mixedBow(int place_a, int from_a, int place_b) {
  BowVector bow;
  for (int w = 0; w < from_a; ++w) bow.push_back({static_cast<WordId>(10 * place_a + w), 1.0f / 60.0f});
  for (int w = 0; w < 60 - from_a; ++w) bow.push_back({static_cast<WordId>(10 * place_b + w), 1.0f / 60.0f});
  std::sort(bow.begin(), bow.end(), [](const BowEntry& x, const BowEntry& y) { return x.word < y.word; });
  return bow;
}

TEST(LoopDetector, ConsistencyRestartsWhenThePlaceJumps) {
  KeyframeDatabase db;
  LoopDetector detector;  // temporal_consistency = 2
  for (int p = 0; p < 40; ++p) db.add(placeBow(p), {});
  const auto query = [&](const BowVector& bow, const BowVector& previous, KeyframeIndex index) {
    auto candidate = detector.detect(db, bow, l1Score(bow, previous), index, 40);
    return candidate;
  };
  // Queries 40, 41 revisit positions 5 and 6: consistent, so the second reports.
  EXPECT_FALSE(query(placeBow(5), placeBow(4), 40));
  EXPECT_TRUE(query(placeBow(6), placeBow(5), 41));
  // Query 42 still shares a third of its words with query 41, but its best island is around
  // position 25 (island sum ~4 against ~2 around position 6): another place, so consistency
  // starts again.
  const BowVector jump = mixedBow(6, 20, 25);
  EXPECT_FALSE(query(jump, placeBow(6), 42));
  const auto candidate = query(placeBow(25), jump, 43);
  ASSERT_TRUE(candidate);
  EXPECT_EQ(candidate->keyframe, 25u);
  // A query that does not follow the last one directly (a keyframe in between was skipped)
  // does not continue its consistency either.
  EXPECT_FALSE(query(placeBow(26), placeBow(25), 45));
}

TEST(LoopDetector, QueriesThatScoreLowAgainstThePreviousKeyframeAreSkipped) {
  LoopDetectorConfig config;
  config.temporal_consistency = 1;
  Corridor corridor(config);
  for (int p = 0; p < 40; ++p) corridor.visit(p, 0);
  // Position 100 shares nothing with its predecessor (previous score 0): no query.
  EXPECT_FALSE(corridor.visit(100, 20));
  // Scored fine against its predecessor now, but nothing eligible looks like position 100.
  EXPECT_FALSE(corridor.visit(100, 20));
  // Position 7 after 100: skipped again (shares nothing with its predecessor).
  EXPECT_FALSE(corridor.visit(7, 20));
  // Position 8 after 7 is informative and, with consistency 1, reported at once.
  const auto candidate = corridor.visit(8, 20);
  ASSERT_TRUE(candidate);
  EXPECT_EQ(candidate->keyframe, 8u);
}

TEST(LoopDetector, TheIslandWithTheHighestSumWinsOverASingleBestMatch) {
  LoopDetectorConfig config;
  config.temporal_consistency = 1;
  config.min_normalised_score = 0.0;
  KeyframeDatabase db;
  LoopDetector detector(config);
  // A query sharing 30 words with one isolated keyframe (score 0.5), and 20 words with each
  // of three consecutive keyframes (0.33 each, island sum 1.0).
  BowVector query;
  for (int w = 0; w < 60; ++w) query.push_back({static_cast<WordId>(w), 1.0f / 60.0f});
  const auto bowWith = [](int first, int count) {
    BowVector bow;
    for (int w = first; w < first + count; ++w) bow.push_back({static_cast<WordId>(w), 1.0f / 60.0f});
    for (int w = 1000 + first; w < 1000 + first + 60 - count; ++w)
      bow.push_back({static_cast<WordId>(w), 1.0f / 60.0f});
    return bow;
  };
  db.add(bowWith(0, 30), {});  // 0: the isolated best
  for (int k = 1; k < 10; ++k) db.add(bowWith(5000 + k * 100, 0), {});
  db.add(bowWith(30, 20), {});  // 10..12: the island
  db.add(bowWith(35, 20), {});
  db.add(bowWith(40, 20), {});
  const auto candidate = detector.detect(db, query, 1.0, 13, 13);
  ASSERT_TRUE(candidate);
  EXPECT_GE(candidate->keyframe, 10u);
  EXPECT_EQ(candidate->island_first, 10u);
  EXPECT_EQ(candidate->island_last, 12u);
}

}  // namespace
}  // namespace supervins::loop
