#include "supervins/loop/vocabulary.h"

#include <algorithm>
#include <cmath>
#include <ostream>
#include <utility>

#include <fmt/format.h>

#include "supervins/common/error.h"
#include "supervins/loop/quantized_descriptor.h"

namespace supervins::loop {

namespace {

constexpr int kMaxDimension = 4096;

void validate(const VocabularyTree& t, const std::string& source) {
  const auto fail = [&](const std::string& what) { throw InputError(source, 0, "garbled vocabulary: " + what); };
  if (t.kind.extractor.empty()) fail("no extractor name");
  if (t.kind.dimension < 1 || t.kind.dimension > kMaxDimension) {
    fail(fmt::format("descriptor dimension {} outside 1..{}", t.kind.dimension, kMaxDimension));
  }
  if (t.branching < 2 || t.levels < 1) fail(fmt::format("branching {} / levels {}", t.branching, t.levels));
  const std::size_t n = t.nodeCount();
  const std::size_t words = t.wordCount();
  const auto dim = static_cast<std::size_t>(t.kind.dimension);
  if (n == 0) fail("no nodes");
  if (t.child_count.size() != n || t.word_of_node.size() != n || t.centroid_scale.size() != n ||
      t.centroid_squared_norm.size() != n || t.centroids.size() != n * dim) {
    fail("per-node arrays differ in length");
  }
  if (t.node_of_word.size() != words) fail("per-word arrays differ in length");
  if (words == 0) fail("no words");

  // Breadth-first numbering: the children of successive inner nodes are successive ranges
  // starting at node 1, each after its parent. Together with the word numbering this makes the
  // tree a tree (every node but the root has exactly one parent, no cycles).
  std::vector<std::uint8_t> depth(n, 0);
  std::uint64_t next_child = 1;
  std::uint32_t next_word = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t count = t.child_count[i];
    if (!(std::isfinite(t.centroid_scale[i]) && t.centroid_scale[i] >= 0.0f &&
          std::isfinite(t.centroid_squared_norm[i]) && t.centroid_squared_norm[i] >= 0.0f)) {
      fail(fmt::format("node {} has a bad centroid scale", i));
    }
    if (count == 0) {
      if (i == 0 && n > 1) fail("the root has no children");
      if (t.word_of_node[i] != next_word)
        fail(fmt::format("leaf {} has word {}, expected {}", i, t.word_of_node[i], next_word));
      if (t.first_child[i] != 0) fail(fmt::format("leaf {} has a first child", i));
      if (next_word >= words || t.node_of_word[next_word] != i)
        fail(fmt::format("word {} does not point back at node {}", next_word, i));
      ++next_word;
      continue;
    }
    if (t.word_of_node[i] != kNoWord) fail(fmt::format("inner node {} has a word", i));
    if (count > static_cast<std::uint32_t>(t.branching))
      fail(fmt::format("node {} has {} children (branching {})", i, count, t.branching));
    if (t.first_child[i] != next_child || t.first_child[i] <= i || next_child + count > n) {
      fail(fmt::format("node {} has children at {}..{} (expected from {})", i, t.first_child[i],
                       std::uint64_t{t.first_child[i]} + count, next_child));
    }
    for (std::uint32_t c = 0; c < count; ++c) {
      const std::size_t child = t.first_child[i] + c;
      depth[child] = static_cast<std::uint8_t>(depth[i] + 1);
      if (depth[child] > t.levels) fail(fmt::format("node {} is deeper than {} levels", child, t.levels));
    }
    next_child += count;
  }
  if (next_child != n) fail(fmt::format("{} nodes are nobody's child", n - next_child));
  if (next_word != words) fail(fmt::format("{} leaves for {} words", next_word, words));
  for (std::size_t w = 0; w < words; ++w) {
    if (!(std::isfinite(t.word_weight[w]) && t.word_weight[w] >= 0.0f))
      fail(fmt::format("word {} has weight {}", w, t.word_weight[w]));
  }
}

}  // namespace

Vocabulary::Vocabulary(VocabularyTree tree, std::string source) : tree_(std::move(tree)), source_(std::move(source)) {
  validate(tree_, source_);
  fingerprint_ = vocabularyFingerprint(tree_);
}

Vocabulary::Vocabulary(VocabularyTree tree, std::string source, std::uint32_t fingerprint)
    : tree_(std::move(tree)), source_(std::move(source)), fingerprint_(fingerprint) {
  validate(tree_, source_);
}

std::size_t Vocabulary::memoryBytes() const {
  const auto& t = tree_;
  return sizeof(std::uint32_t) *
             (t.first_child.size() + t.child_count.size() + t.word_of_node.size() + t.node_of_word.size()) +
         sizeof(float) * (t.centroid_scale.size() + t.centroid_squared_norm.size() + t.word_weight.size()) +
         t.centroids.size();
}

void Vocabulary::requireKind(const DescriptorKind& used) const {
  if (used == tree_.kind) return;
  throw InputError(source_, 0,
                   fmt::format("this vocabulary was made for {} descriptors, but {} descriptors are in use; train one "
                               "for them with `supervins vocab train --extractor {}`",
                               tree_.kind.describe(), used.describe(), used.extractor));
}

WordId Vocabulary::word(const float* descriptor, int direct_level, NodeId* node_at_level) const {
  std::vector<std::int8_t> q(static_cast<std::size_t>(dimension()));
  const float scale = quantizeDescriptor(descriptor, dimension(), q.data());
  return descend(q.data(), scale, direct_level, node_at_level);
}

WordId Vocabulary::descend(const std::int8_t* q, float scale, int direct_level, NodeId* node_at_level) const {
  const auto& t = tree_;
  const auto dim = static_cast<std::size_t>(dimension());
  NodeId node = 0;
  NodeId at_level = 0;
  int depth = 0;
  while (t.child_count[node] > 0) {
    const NodeId first = t.first_child[node];
    const int c = nearestQuantizedCentroid(q, scale, t.centroids.data() + first * dim, t.centroid_scale.data() + first,
                                           t.centroid_squared_norm.data() + first,
                                           static_cast<int>(t.child_count[node]), dimension());
    node = first + static_cast<NodeId>(c);
    if (++depth == direct_level) at_level = node;
  }
  if (depth < direct_level) at_level = node;
  if (node_at_level != nullptr) *node_at_level = at_level;
  return t.word_of_node[node];
}

void Vocabulary::transform(const DescriptorMatrix& descriptors, BowVector& bow, FeatureVector* direct,
                           int direct_level) const {
  if (descriptors.rows() > 0 && descriptors.cols() != dimension()) {
    throw InputError(
        source_, 0,
        fmt::format("descriptors have {} values, the vocabulary expects {}", descriptors.cols(), dimension()));
  }
  if (!descriptors.allFinite()) throw InputError("descriptors contain NaN or infinite values");
  bow.clear();
  const auto n = static_cast<std::size_t>(descriptors.rows());
  std::vector<std::pair<WordId, NodeId>> words(n);
  std::vector<std::int8_t> q(static_cast<std::size_t>(dimension()));
  for (std::size_t i = 0; i < n; ++i) {
    const float scale = quantizeDescriptor(descriptors.row(static_cast<Eigen::Index>(i)).data(), dimension(), q.data());
    NodeId node = 0;
    words[i].first = descend(q.data(), scale, direct_level, &node);
    words[i].second = node;
  }

  // TF-IDF: every occurrence adds the word's IDF; L1 normalisation turns counts into
  // frequencies, so the result is tf * idf up to the common factor.
  std::vector<WordId> sorted(n);
  for (std::size_t i = 0; i < n; ++i) sorted[i] = words[i].first;
  std::sort(sorted.begin(), sorted.end());
  double total = 0.0;
  for (std::size_t i = 0; i < n;) {
    std::size_t j = i;
    while (j < n && sorted[j] == sorted[i]) ++j;
    const float weight = static_cast<float>(j - i) * tree_.word_weight[sorted[i]];
    if (weight > 0.0f) {
      bow.push_back({sorted[i], weight});
      total += weight;
    }
    i = j;
  }
  if (total > 0.0) {
    for (auto& entry : bow) entry.weight = static_cast<float>(entry.weight / total);
  }

  if (direct == nullptr) return;
  std::vector<std::pair<NodeId, std::uint32_t>> by_node(n);
  for (std::size_t i = 0; i < n; ++i) by_node[i] = {words[i].second, static_cast<std::uint32_t>(i)};
  std::sort(by_node.begin(), by_node.end());
  direct->nodes.clear();
  direct->begin.clear();
  direct->features.clear();
  for (std::size_t i = 0; i < n; ++i) {
    if (i == 0 || by_node[i].first != by_node[i - 1].first) {
      direct->nodes.push_back(by_node[i].first);
      direct->begin.push_back(static_cast<std::uint32_t>(i));
    }
    direct->features.push_back(by_node[i].second);
  }
  direct->begin.push_back(static_cast<std::uint32_t>(n));
}

}  // namespace supervins::loop
