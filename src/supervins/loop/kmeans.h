#pragma once
// k-means++ (D^2 seeding, then Lloyd iterations) on a subset of the rows of a descriptor
// matrix: the step that splits one node of the vocabulary tree.
//
// Deterministic by construction: the random draws come from the seed alone, and the parallel
// assignment step works on fixed chunks of points whose partial sums are added in chunk order,
// so the result is bit-identical whatever the number of threads. (cv::kmeans is not used: its
// seeding draws from OpenCV's shared random state, and it cannot work on a subset of rows
// without copying them.)

#include <cstdint>
#include <span>
#include <vector>

#include "supervins/loop/descriptor_kind.h"

namespace supervins::loop {

struct KMeansOptions {
  /// Number of clusters wanted; fewer come out when there are fewer distinct points.
  int clusters = 10;
  /// Lloyd iterations at most; it stops earlier when no point changes cluster.
  int max_iterations = 30;
  std::uint64_t seed = 1;
  /// Split the work over OpenCV's thread pool (switch off when the caller already runs nodes
  /// in parallel).
  bool parallel = true;
};

struct KMeansResult {
  /// One centre per row.
  DescriptorMatrix centers;
  /// Cluster of each input point, in the order of `rows`.
  std::vector<int> assignment;
  /// Sum of squared distances to the assigned centre after each assignment step; Lloyd's
  /// algorithm never increases it.
  std::vector<double> objective;
  int iterations = 0;
  /// True when the last iteration moved no point.
  bool converged = false;
};

/// Clusters data.row(rows[i]) for all i. `rows` must not be empty.
KMeansResult kMeansPlusPlus(const Eigen::Ref<const DescriptorMatrix>& data, std::span<const std::uint32_t> rows,
                            const KMeansOptions& options);

}  // namespace supervins::loop
