#pragma once
// What a vocabulary turns a set of descriptors into:
// - BowVector: the TF-IDF weight of every word present, L1-normalised (sum = 1), sorted by
//   word; two of them are compared with the L1 score of DBoW2/DBoW3.
// - FeatureVector (the "direct index"): the features grouped by the tree node they pass
//   through at a chosen level, so that matching two images only compares features that fell
//   in the same node.

#include <cstdint>
#include <utility>
#include <vector>

namespace supervins::loop {

using WordId = std::uint32_t;
using NodeId = std::uint32_t;

struct BowEntry {
  WordId word = 0;
  float weight = 0.0f;
  bool operator==(const BowEntry&) const = default;
};

/// Sorted by word, no duplicates, weights > 0 summing to 1 (empty when no word has weight).
using BowVector = std::vector<BowEntry>;

/// DBoW's L1 score s = 1 - |a - b|_1 / 2 for L1-normalised vectors: 1 for identical word
/// histograms, 0 for disjoint ones. With non-negative weights it is the sum over shared words
/// of min(a_w, b_w), which is how it is computed.
double l1Score(const BowVector& a, const BowVector& b);

/// Features grouped by node, in compressed-row form: the features of nodes[i] are
/// features[begin[i] .. begin[i+1]).
struct FeatureVector {
  std::vector<NodeId> nodes;            ///< ascending
  std::vector<std::uint32_t> begin;     ///< nodes.size() + 1 offsets
  std::vector<std::uint32_t> features;  ///< feature indices, ascending within a node

  std::size_t nodeCount() const { return nodes.size(); }
  bool operator==(const FeatureVector&) const = default;
};

}  // namespace supervins::loop
