#include "supervins/loop/vocabulary_trainer.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <opencv2/core/utility.hpp>

#include "supervins/common/error.h"
#include "supervins/loop/kmeans.h"
#include "supervins/loop/quantized_descriptor.h"

namespace supervins::loop {

namespace {

// Nodes with at least this many descriptors run k-means on both cores one after the other;
// smaller ones run one per core.
constexpr std::size_t kLargeNode = 16384;

std::uint64_t mixSeed(std::uint64_t seed, std::uint64_t node) {
  // splitmix64 finaliser: decorrelates the per-node streams.
  std::uint64_t z = seed + 0x9e3779b97f4a7c15ULL * (node + 1);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

struct PendingNode {
  NodeId node = 0;
  std::vector<std::uint32_t> rows;
};

// The children of one node: quantised centroids and the descriptors that fall in each.
struct Split {
  std::vector<std::int8_t> centroids;
  std::vector<float> scales;
  std::vector<float> squared_norms;
  std::vector<std::vector<std::uint32_t>> rows;
  std::size_t count() const { return rows.size(); }
};

class TreeBuilder {
 public:
  TreeBuilder(const TrainingSet& set, const VocabularyTrainingOptions& options)
      : data_(set.descriptors()), dim_(set.kind().dimension), options_(options) {
    const std::size_t n = set.descriptorCount();
    const auto d = static_cast<std::size_t>(dim_);
    quantized_.resize(n * d);
    scales_.resize(n);
    cv::parallel_for_(cv::Range(0, static_cast<int>((n + 4095) / 4096)), [&](const cv::Range& range) {
      for (int chunk = range.start; chunk < range.end; ++chunk) {
        const std::size_t end = std::min(n, static_cast<std::size_t>(chunk + 1) * 4096);
        for (std::size_t i = static_cast<std::size_t>(chunk) * 4096; i < end; ++i) {
          scales_[i] =
              quantizeDescriptor(data_.row(static_cast<Eigen::Index>(i)).data(), dim_, quantized_.data() + i * d);
        }
      }
    });
  }

  Split split(const PendingNode& pending, bool parallel) const {
    Split split;
    const auto& rows = pending.rows;
    if (rows.size() <= 1) return split;
    const auto d = static_cast<std::size_t>(dim_);
    DescriptorMatrix centers;
    if (rows.size() <= static_cast<std::size_t>(options_.branching)) {
      // As in DBoW: a node with at most k descriptors gets one child per descriptor.
      centers.resize(static_cast<Eigen::Index>(rows.size()), dim_);
      for (std::size_t i = 0; i < rows.size(); ++i) centers.row(static_cast<Eigen::Index>(i)) = data_.row(rows[i]);
    } else {
      KMeansOptions km;
      km.clusters = options_.branching;
      km.max_iterations = options_.max_iterations;
      km.seed = mixSeed(options_.seed, pending.node);
      km.parallel = parallel;
      centers = kMeansPlusPlus(data_, rows, km).centers;
    }
    const auto k = static_cast<std::size_t>(centers.rows());
    std::vector<std::int8_t> q(k * d);
    std::vector<float> scales(k);
    std::vector<float> norms(k);
    for (std::size_t c = 0; c < k; ++c) {
      scales[c] = quantizeDescriptor(centers.row(static_cast<Eigen::Index>(c)).data(), dim_, q.data() + c * d);
      norms[c] = quantizedSquaredNorm(q.data() + c * d, scales[c], dim_);
    }
    // Re-assign with the quantised test the vocabulary will use.
    std::vector<std::vector<std::uint32_t>> members(k);
    for (const std::uint32_t r : rows) {
      const int c = nearestQuantizedCentroid(quantized_.data() + static_cast<std::size_t>(r) * d, scales_[r], q.data(),
                                             scales.data(), norms.data(), static_cast<int>(k), dim_);
      members[static_cast<std::size_t>(c)].push_back(r);
    }
    for (std::size_t c = 0; c < k; ++c) {
      if (members[c].empty()) continue;  // a duplicate or starved centre: no word without support
      split.centroids.insert(split.centroids.end(), q.begin() + static_cast<std::ptrdiff_t>(c * d),
                             q.begin() + static_cast<std::ptrdiff_t>((c + 1) * d));
      split.scales.push_back(scales[c]);
      split.squared_norms.push_back(norms[c]);
      split.rows.push_back(std::move(members[c]));
    }
    return split;
  }

  std::vector<Split> splitLevel(const std::vector<PendingNode>& level) const {
    std::vector<Split> splits(level.size());
    std::vector<int> small;
    for (std::size_t i = 0; i < level.size(); ++i) {
      if (level[i].rows.size() >= kLargeNode) {
        splits[i] = split(level[i], true);
      } else {
        small.push_back(static_cast<int>(i));
      }
    }
    cv::parallel_for_(cv::Range(0, static_cast<int>(small.size())), [&](const cv::Range& range) {
      for (int j = range.start; j < range.end; ++j) {
        const auto i = static_cast<std::size_t>(small[static_cast<std::size_t>(j)]);
        splits[i] = split(level[i], false);
      }
    });
    return splits;
  }

 private:
  Eigen::Map<const DescriptorMatrix> data_;
  int dim_;
  VocabularyTrainingOptions options_;
  std::vector<std::int8_t> quantized_;
  std::vector<float> scales_;
};

}  // namespace

Vocabulary trainVocabulary(const TrainingSet& set, const VocabularyTrainingOptions& options,
                           const std::function<void(const TrainingProgress&)>& progress) {
  if (options.branching < 2 || options.branching > 255) {
    throw std::invalid_argument(fmt::format("branching must be in 2..255, got {}", options.branching));
  }
  if (options.levels < 1 || options.levels > 16) {
    throw std::invalid_argument(fmt::format("levels must be in 1..16, got {}", options.levels));
  }
  if (set.descriptorCount() == 0) throw InputError("no descriptors to train a vocabulary on");
  const auto d = static_cast<std::size_t>(set.kind().dimension);

  VocabularyTree t;
  t.kind = set.kind();
  t.branching = options.branching;
  t.levels = options.levels;
  t.training_images = set.imageCount();
  t.training_descriptors = set.descriptorCount();
  const auto addNode = [&](const std::int8_t* q, float scale, float squared_norm) {
    t.first_child.push_back(0);
    t.child_count.push_back(0);
    t.word_of_node.push_back(kNoWord);
    t.centroid_scale.push_back(scale);
    t.centroid_squared_norm.push_back(squared_norm);
    t.centroids.insert(t.centroids.end(), q, q + d);
  };
  const std::vector<std::int8_t> zero(d, 0);
  addNode(zero.data(), 0.0f, 0.0f);

  const TreeBuilder builder(set, options);
  std::vector<std::uint32_t> all_rows(set.descriptorCount());
  std::iota(all_rows.begin(), all_rows.end(), 0u);
  std::vector<PendingNode> level;
  level.push_back({0, std::move(all_rows)});
  std::vector<std::pair<NodeId, std::vector<std::uint32_t>>> leaves;
  std::size_t leaf_count = 0;
  for (int depth = 0; depth < options.levels && !level.empty(); ++depth) {
    std::vector<Split> splits = builder.splitLevel(level);
    std::vector<PendingNode> next;
    std::size_t nodes_split = 0;
    for (std::size_t i = 0; i < level.size(); ++i) {
      Split& s = splits[i];
      if (s.count() <= 1) {  // nothing to separate: this node is a word
        leaves.emplace_back(level[i].node, std::move(level[i].rows));
        ++leaf_count;
        continue;
      }
      ++nodes_split;
      t.first_child[level[i].node] = static_cast<std::uint32_t>(t.nodeCount());
      t.child_count[level[i].node] = static_cast<std::uint32_t>(s.count());
      for (std::size_t c = 0; c < s.count(); ++c) {
        const auto id = static_cast<NodeId>(t.nodeCount());
        addNode(s.centroids.data() + c * d, s.scales[c], s.squared_norms[c]);
        next.push_back({id, std::move(s.rows[c])});
      }
    }
    level = std::move(next);
    if (progress)
      progress({depth + 1, options.levels, nodes_split, leaf_count + (depth + 1 == options.levels ? level.size() : 0)});
  }
  for (auto& pending : level) leaves.emplace_back(pending.node, std::move(pending.rows));

  // Words in node order (the file format's invariant); every training descriptor knows its word.
  std::sort(leaves.begin(), leaves.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<WordId> word_of_descriptor(set.descriptorCount(), kNoWord);
  t.node_of_word.resize(leaves.size());
  for (std::size_t w = 0; w < leaves.size(); ++w) {
    t.word_of_node[leaves[w].first] = static_cast<WordId>(w);
    t.node_of_word[w] = leaves[w].first;
    for (const std::uint32_t r : leaves[w].second) word_of_descriptor[r] = static_cast<WordId>(w);
  }

  // IDF: log(N / n_w), n_w = number of training images in which word w occurs.
  std::vector<std::uint64_t> images_with_word(leaves.size(), 0);
  std::vector<std::uint64_t> last_image(leaves.size(), std::numeric_limits<std::uint64_t>::max());
  const auto begins = set.imageBegin();
  for (std::size_t image = 0; image < begins.size(); ++image) {
    const std::size_t end = image + 1 < begins.size() ? begins[image + 1] : set.descriptorCount();
    for (std::size_t r = begins[image]; r < end; ++r) {
      const WordId w = word_of_descriptor[r];
      if (last_image[w] != image) {
        last_image[w] = image;
        ++images_with_word[w];
      }
    }
  }
  t.word_weight.resize(leaves.size());
  const auto images = static_cast<double>(set.imageCount());
  for (std::size_t w = 0; w < leaves.size(); ++w) {
    t.word_weight[w] = static_cast<float>(std::log(images / static_cast<double>(images_with_word[w])));
  }
  return Vocabulary(std::move(t));
}

}  // namespace supervins::loop
