#pragma once
// A bag-of-words vocabulary for float descriptors: a tree from hierarchical k-means (branching
// k, depth L), TF-IDF word weights, DBoW2/DBoW3-style L1 scoring.
//
// Node 0 is the root; nodes are numbered breadth-first, so the children of a node are
// contiguous and come after it (the loader relies on this to reject a garbled tree). Leaves are
// the words, numbered in node order; a leaf may sit above depth L where a node ran out of
// distinct descriptors. Centroids are int8 with a scale per node (quantized_descriptor.h says
// why).

#include <cstdint>
#include <filesystem>
#include <limits>
#include <string>

#include "supervins/loop/bow_vector.h"
#include "supervins/loop/descriptor_kind.h"
#include "supervins/loop/huge_page_allocator.h"

namespace supervins::loop {

inline constexpr std::uint32_t kNoWord = std::numeric_limits<std::uint32_t>::max();

/// The plain arrays of a vocabulary, as the trainer builds them and the files store them.
struct VocabularyTree {
  DescriptorKind kind;
  int branching = 0;  ///< k used for training
  int levels = 0;     ///< L used for training (maximum depth of a leaf)
  std::uint64_t training_images = 0;
  std::uint64_t training_descriptors = 0;

  // Per node.
  HugePageVector<std::uint32_t> first_child;   ///< 0 for a leaf (the root is nobody's child)
  HugePageVector<std::uint32_t> child_count;   ///< 0 for a leaf
  HugePageVector<std::uint32_t> word_of_node;  ///< kNoWord for an inner node
  HugePageVector<float> centroid_scale;
  HugePageVector<float> centroid_squared_norm;  ///< |scale * q|^2, kept so loading needs no pass
  HugePageVector<std::int8_t> centroids;        ///< node_count x dimension
  // Per word.
  HugePageVector<float> word_weight;  ///< IDF: log(training images / images containing the word)
  HugePageVector<std::uint32_t> node_of_word;

  std::size_t nodeCount() const { return first_child.size(); }
  std::size_t wordCount() const { return word_weight.size(); }
  bool operator==(const VocabularyTree&) const = default;
};

class Vocabulary {
 public:
  /// Validates the tree; throws InputError naming `source` (a file, or "<trained>") when it is
  /// inconsistent.
  explicit Vocabulary(VocabularyTree tree, std::string source = "<trained>");

  /// Reads the binary format, or the text format when the file starts with its header line.
  /// Throws InputError for a missing, truncated, garbled or corrupted file.
  static Vocabulary load(const std::filesystem::path& path);
  /// Binary format (fast); written atomically.
  void save(const std::filesystem::path& path) const;
  /// The readable text format (same content, exact round trip); written atomically.
  void saveText(const std::filesystem::path& path) const;

  const VocabularyTree& tree() const { return tree_; }
  const DescriptorKind& kind() const { return tree_.kind; }
  int dimension() const { return tree_.kind.dimension; }
  std::size_t wordCount() const { return tree_.wordCount(); }
  std::size_t nodeCount() const { return tree_.nodeCount(); }
  float wordWeight(WordId word) const { return tree_.word_weight[word]; }
  /// Where it came from (a path, or "<trained>"), for messages.
  const std::string& source() const { return source_; }
  /// CRC-32 of the content: a map records it to know which vocabulary indexed its keyframes.
  std::uint32_t fingerprint() const { return fingerprint_; }
  /// Bytes held by the arrays.
  std::size_t memoryBytes() const;

  /// Throws InputError naming the vocabulary unless it was made for `used` descriptors.
  void requireKind(const DescriptorKind& used) const;

  /// The word of one descriptor (dimension() floats); also the node it passes at depth
  /// `direct_level` (the leaf when the branch is shorter).
  WordId word(const float* descriptor, int direct_level = 0, NodeId* node_at_level = nullptr) const;

  /// Bag of words (TF-IDF, L1-normalised) of a set of descriptors and, when `direct` is given,
  /// their direct index at depth `direct_level`. Descriptors must be finite; their number of
  /// columns must be dimension().
  void transform(const DescriptorMatrix& descriptors, BowVector& bow, FeatureVector* direct = nullptr,
                 int direct_level = 0) const;

 private:
  /// For the loader, which has just verified the file's CRC: no second pass over the arrays.
  Vocabulary(VocabularyTree tree, std::string source, std::uint32_t fingerprint);
  WordId descend(const std::int8_t* q, float scale, int direct_level, NodeId* node_at_level) const;

  VocabularyTree tree_;
  std::string source_;
  std::uint32_t fingerprint_ = 0;
};

/// The CRC-32 the binary file stores over its content (also the fingerprint).
std::uint32_t vocabularyFingerprint(const VocabularyTree& tree);

}  // namespace supervins::loop
