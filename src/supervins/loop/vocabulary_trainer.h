#pragma once
// Trains a vocabulary: hierarchical k-means++ (each node split into `branching` clusters down
// to depth `levels`), then IDF weights from the training images.
//
// After each node is split, its descriptors are re-assigned to the children with the same
// quantised nearest-centroid test the vocabulary uses at query time, so a training
// descriptor always descends to the leaf it helped build. Deterministic for a given seed,
// whatever the number of threads: large nodes run k-means on both cores, the many small nodes
// deep in the tree are shared out between the cores, and every result lands in a fixed slot.

#include <cstddef>
#include <cstdint>
#include <functional>

#include "supervins/loop/training_set.h"
#include "supervins/loop/vocabulary.h"

namespace supervins::loop {

struct VocabularyTrainingOptions {
  /// k: children per node. DBoW's default; with 6 levels up to a million words.
  int branching = 10;
  /// L: depth of the tree (a word is at most L splits below the root).
  int levels = 6;
  /// Lloyd iterations per node at most (it stops earlier when no descriptor moves).
  int max_iterations = 30;
  std::uint64_t seed = 1;
};

struct TrainingProgress {
  int level = 0;  ///< the level just finished, 1..levels
  int levels = 0;
  std::size_t nodes_split = 0;  ///< nodes split at this level
  std::size_t words = 0;        ///< leaves so far
};

/// Throws InputError for an empty training set, ConfigError-like std::invalid_argument for
/// branching < 2 or levels outside 1..16.
Vocabulary trainVocabulary(const TrainingSet& set, const VocabularyTrainingOptions& options,
                           const std::function<void(const TrainingProgress&)>& progress = {});

}  // namespace supervins::loop
