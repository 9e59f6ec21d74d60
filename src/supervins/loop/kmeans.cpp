#include "supervins/loop/kmeans.h"

#include <algorithm>
#include <limits>
#include <random>
#include <stdexcept>

#include <opencv2/core/utility.hpp>

namespace supervins::loop {

namespace {

// Points per chunk of the parallel steps: large enough to amortise scheduling, small enough to
// balance two cores on the small nodes deep in the tree.
constexpr std::size_t kChunk = 1024;

// A uniform double in [0, 1) from the top 53 bits: the same sequence on every standard library
// (std::uniform_real_distribution is implementation-defined).
double uniform01(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

template <typename Body>
void forEachChunk(std::size_t n, bool parallel, const Body& body) {
  const auto chunks = static_cast<int>((n + kChunk - 1) / kChunk);
  const auto run = [&](const cv::Range& range) {
    for (int c = range.start; c < range.end; ++c) {
      const std::size_t begin = static_cast<std::size_t>(c) * kChunk;
      body(c, begin, std::min(n, begin + kChunk));
    }
  };
  if (parallel && chunks > 1) {
    cv::parallel_for_(cv::Range(0, chunks), run);
  } else {
    run(cv::Range(0, chunks));
  }
}

}  // namespace

KMeansResult kMeansPlusPlus(const Eigen::Ref<const DescriptorMatrix>& data, std::span<const std::uint32_t> rows,
                            const KMeansOptions& options) {
  if (rows.empty()) throw std::invalid_argument("kMeansPlusPlus: no points");
  if (options.clusters < 1) throw std::invalid_argument("kMeansPlusPlus: clusters must be >= 1");
  const std::size_t n = rows.size();
  const auto dim = data.cols();
  const std::size_t num_chunks = (n + kChunk - 1) / kChunk;
  const auto point = [&](std::size_t i) { return data.row(rows[i]); };

  // --- k-means++ seeding: each new centre is drawn with probability proportional to the
  // squared distance to the nearest centre chosen so far.
  std::mt19937_64 rng(options.seed);
  std::vector<std::size_t> seeds;
  seeds.push_back(static_cast<std::size_t>(rng() % n));
  std::vector<double> min_d2(n);
  std::vector<double> chunk_sum(num_chunks);
  const auto updateMinDistances = [&](std::size_t center, bool first) {
    const Eigen::RowVectorXf c = point(center);
    forEachChunk(n, options.parallel, [&](int chunk, std::size_t begin, std::size_t end) {
      double sum = 0.0;
      for (std::size_t i = begin; i < end; ++i) {
        const double d2 = (point(i) - c).squaredNorm();
        min_d2[i] = first ? d2 : std::min(min_d2[i], d2);
        sum += min_d2[i];
      }
      chunk_sum[static_cast<std::size_t>(chunk)] = sum;
    });
    double total = 0.0;
    for (const double s : chunk_sum) total += s;
    return total;
  };
  double total = updateMinDistances(seeds[0], true);
  const auto wanted = static_cast<std::size_t>(std::min<std::size_t>(static_cast<std::size_t>(options.clusters), n));
  while (seeds.size() < wanted && total > 0.0) {
    const double target = uniform01(rng) * total;
    double cumulative = 0.0;
    std::size_t chosen = n;
    for (std::size_t i = 0; i < n; ++i) {
      cumulative += min_d2[i];
      if (cumulative > target && min_d2[i] > 0.0) {
        chosen = i;
        break;
      }
    }
    if (chosen == n) {  // rounding left the target beyond the last positive point: take it
      for (std::size_t i = n; i-- > 0;) {
        if (min_d2[i] > 0.0) {
          chosen = i;
          break;
        }
      }
    }
    seeds.push_back(chosen);
    total = updateMinDistances(chosen, false);
  }

  const auto k = static_cast<int>(seeds.size());
  KMeansResult result;
  result.centers.resize(k, dim);
  for (int c = 0; c < k; ++c) result.centers.row(c) = point(seeds[static_cast<std::size_t>(c)]);
  result.assignment.assign(n, -1);
  if (k == 1) {
    // One distinct point (or one wanted cluster): the mean is the only centre.
    Eigen::RowVectorXd sum = Eigen::RowVectorXd::Zero(dim);
    for (std::size_t i = 0; i < n; ++i) sum += point(i).cast<double>();
    result.centers.row(0) = (sum / static_cast<double>(n)).cast<float>();
    std::fill(result.assignment.begin(), result.assignment.end(), 0);
    double objective = 0.0;
    for (std::size_t i = 0; i < n; ++i) objective += (point(i) - result.centers.row(0)).squaredNorm();
    result.objective.push_back(objective);
    result.converged = true;
    return result;
  }

  // --- Lloyd iterations. Partial sums per chunk, added in chunk order (determinism).
  std::vector<Eigen::MatrixXd> chunk_sums(num_chunks, Eigen::MatrixXd::Zero(k, dim));
  std::vector<std::vector<std::size_t>> chunk_counts(num_chunks, std::vector<std::size_t>(static_cast<std::size_t>(k)));
  std::vector<std::size_t> chunk_changes(num_chunks);
  std::vector<double> chunk_objective(num_chunks);
  std::vector<double> d2(n);
  for (int iteration = 0; iteration < options.max_iterations; ++iteration) {
    forEachChunk(n, options.parallel, [&](int chunk, std::size_t begin, std::size_t end) {
      const auto ci = static_cast<std::size_t>(chunk);
      auto& sums = chunk_sums[ci];
      auto& counts = chunk_counts[ci];
      sums.setZero();
      std::fill(counts.begin(), counts.end(), 0);
      std::size_t changes = 0;
      double objective = 0.0;
      for (std::size_t i = begin; i < end; ++i) {
        int best = 0;
        float best_d2 = std::numeric_limits<float>::infinity();
        for (int c = 0; c < k; ++c) {
          const float dc = (point(i) - result.centers.row(c)).squaredNorm();
          if (dc < best_d2) {
            best_d2 = dc;
            best = c;
          }
        }
        if (result.assignment[i] != best) ++changes;
        result.assignment[i] = best;
        d2[i] = best_d2;
        objective += best_d2;
        sums.row(best) += point(i).cast<double>();
        ++counts[static_cast<std::size_t>(best)];
      }
      chunk_changes[ci] = changes;
      chunk_objective[ci] = objective;
    });
    std::size_t changes = 0;
    double objective = 0.0;
    Eigen::MatrixXd sums = Eigen::MatrixXd::Zero(k, dim);
    std::vector<std::size_t> counts(static_cast<std::size_t>(k), 0);
    for (std::size_t ci = 0; ci < num_chunks; ++ci) {
      changes += chunk_changes[ci];
      objective += chunk_objective[ci];
      sums += chunk_sums[ci];
      for (int c = 0; c < k; ++c) counts[static_cast<std::size_t>(c)] += chunk_counts[ci][static_cast<std::size_t>(c)];
    }
    result.objective.push_back(objective);
    result.iterations = iteration + 1;
    if (changes == 0) {
      result.converged = true;
      break;
    }
    for (int c = 0; c < k; ++c) {
      const auto count = counts[static_cast<std::size_t>(c)];
      if (count > 0) {
        result.centers.row(c) = (sums.row(c) / static_cast<double>(count)).cast<float>();
        continue;
      }
      // An empty cluster restarts at the point worst served by its centre (lowest index on a
      // tie); that point then sits on its own centre, so the objective still decreases.
      std::size_t worst = 0;
      for (std::size_t i = 1; i < n; ++i) {
        if (d2[i] > d2[worst]) worst = i;
      }
      result.centers.row(c) = point(worst);
      d2[worst] = 0.0;
    }
  }
  return result;
}

}  // namespace supervins::loop
