// k-means++: recovers well-separated clusters, never increases its objective, converges, and
// gives bit-identical results with and without threads.

#include <numeric>
#include <random>
#include <set>

#include <gtest/gtest.h>

#include "supervins/loop/kmeans.h"
#include "synthetic_descriptors.h"

namespace supervins::loop {
namespace {

std::vector<std::uint32_t> allRows(Eigen::Index n) {
  std::vector<std::uint32_t> rows(static_cast<std::size_t>(n));
  std::iota(rows.begin(), rows.end(), 0u);
  return rows;
}

TEST(KMeans, RecoversWellSeparatedClustersForEverySeed) {
  // 6 random unit centres in 32-d are ~sqrt(2) apart; noise sigma 0.01 per component puts a
  // point ~0.06 from its centre, so the right partition is the only sensible local optimum and
  // D^2 seeding lands two seeds in one cluster with probability < 1e-3 per draw.
  std::mt19937_64 rng(7);
  const int clusters = 6;
  const int per_cluster = 150;
  const DescriptorMatrix centres = synthetic::randomDescriptors(clusters, 32, rng);
  DescriptorMatrix points(clusters * per_cluster, 32);
  for (int c = 0; c < clusters; ++c) {
    DescriptorMatrix copies = centres.row(c).replicate(per_cluster, 1);
    points.middleRows(c * per_cluster, per_cluster) = synthetic::perturbed(copies, 0.01f, rng);
  }
  const auto rows = allRows(points.rows());
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    KMeansOptions options;
    options.clusters = clusters;
    options.seed = seed;
    const KMeansResult result = kMeansPlusPlus(points, rows, options);
    ASSERT_TRUE(result.converged) << "seed " << seed;
    ASSERT_EQ(result.centers.rows(), clusters);
    std::set<int> labels;
    for (int c = 0; c < clusters; ++c) {
      const int label = result.assignment[static_cast<std::size_t>(c * per_cluster)];
      labels.insert(label);
      Eigen::RowVectorXd mean = Eigen::RowVectorXd::Zero(32);
      for (int i = 0; i < per_cluster; ++i) {
        EXPECT_EQ(result.assignment[static_cast<std::size_t>(c * per_cluster + i)], label) << "seed " << seed;
        mean += points.row(c * per_cluster + i).cast<double>();
      }
      mean /= per_cluster;
      // A converged centre is the mean of its points (computed in double, stored as float).
      EXPECT_LT((result.centers.row(label).cast<double>() - mean).norm(), 1e-6) << "seed " << seed;
    }
    EXPECT_EQ(labels.size(), static_cast<std::size_t>(clusters)) << "seed " << seed;
  }
}

TEST(KMeans, ObjectiveNeverIncreasesAndConverges) {
  std::mt19937_64 rng(3);
  const DescriptorMatrix points = synthetic::randomDescriptors(3000, 16, rng);
  KMeansOptions options;
  options.clusters = 10;
  options.max_iterations = 300;
  const KMeansResult result = kMeansPlusPlus(points, allRows(points.rows()), options);
  ASSERT_TRUE(result.converged) << "no convergence in " << options.max_iterations << " iterations";
  ASSERT_GE(result.objective.size(), 2u);
  for (std::size_t i = 1; i < result.objective.size(); ++i) {
    // Lloyd's steps cannot increase the objective; the slack covers float rounding of 3000
    // squared distances (relative 1e-6).
    EXPECT_LE(result.objective[i], result.objective[i - 1] * (1.0 + 1e-6)) << "iteration " << i;
  }
  EXPECT_LT(result.objective.back(), result.objective.front());
}

TEST(KMeans, ThreadsDoNotChangeTheResult) {
  std::mt19937_64 rng(11);
  // 5000 points = 5 chunks, so the parallel path really splits the work.
  const DescriptorMatrix points = synthetic::randomDescriptors(5000, 24, rng);
  const auto rows = allRows(points.rows());
  KMeansOptions options;
  options.parallel = true;
  const KMeansResult parallel = kMeansPlusPlus(points, rows, options);
  options.parallel = false;
  const KMeansResult serial = kMeansPlusPlus(points, rows, options);
  EXPECT_EQ(parallel.assignment, serial.assignment);
  EXPECT_EQ(parallel.objective, serial.objective);
  EXPECT_TRUE(parallel.centers == serial.centers);
}

TEST(KMeans, FewerDistinctPointsThanClustersGiveFewerCentres) {
  std::mt19937_64 rng(5);
  const DescriptorMatrix distinct = synthetic::randomDescriptors(3, 8, rng);
  DescriptorMatrix points = distinct.replicate(20, 1);
  KMeansOptions options;
  options.clusters = 10;
  const KMeansResult result = kMeansPlusPlus(points, allRows(points.rows()), options);
  ASSERT_EQ(result.centers.rows(), 3);
  EXPECT_TRUE(result.converged);
  EXPECT_NEAR(result.objective.back(), 0.0, 1e-9);
}

TEST(KMeans, WorksOnASubsetOfRows) {
  std::mt19937_64 rng(9);
  const DescriptorMatrix points = synthetic::randomDescriptors(100, 8, rng);
  const std::vector<std::uint32_t> rows = {5, 17, 42};
  KMeansOptions options;
  options.clusters = 3;
  const KMeansResult result = kMeansPlusPlus(points, rows, options);
  ASSERT_EQ(result.centers.rows(), 3);
  // Three points, three clusters: every centre is one of the points.
  for (int c = 0; c < 3; ++c) {
    double nearest = 1e9;
    for (const auto r : rows)
      nearest = std::min(nearest, static_cast<double>((points.row(r) - result.centers.row(c)).norm()));
    EXPECT_LT(nearest, 1e-7);
  }
}

}  // namespace
}  // namespace supervins::loop
