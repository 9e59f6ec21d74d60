// ComputeThreads limits OpenMP (oneDNN's runtime) for the calling thread only and restores the
// previous limit on scope exit; the networks rely on both (compute_threads.h).

#include <thread>

#include <gtest/gtest.h>
#include <omp.h>

#include "supervins/nn/compute_threads.h"

namespace supervins::nn {
namespace {

TEST(ComputeThreads, LimitsTheCallingThreadAndRestores) {
  omp_set_num_threads(3);
  {
    const ComputeThreads scope(1);
    EXPECT_EQ(omp_get_max_threads(), 1);
    {
      const ComputeThreads nested(2);
      EXPECT_EQ(omp_get_max_threads(), 2);
    }
    EXPECT_EQ(omp_get_max_threads(), 1);
  }
  EXPECT_EQ(omp_get_max_threads(), 3);
}

TEST(ComputeThreads, NonPositiveLeavesTheDefault) {
  omp_set_num_threads(3);
  {
    const ComputeThreads scope(0);
    EXPECT_EQ(omp_get_max_threads(), 3);
  }
  EXPECT_EQ(omp_get_max_threads(), 3);
}

TEST(ComputeThreads, OtherThreadsKeepTheirLimit) {
  int baseline = 0;  // what a fresh thread sees: the process default
  std::thread([&] { baseline = omp_get_max_threads(); }).join();
  omp_set_num_threads(3);
  const int limit = baseline == 5 ? 6 : 5;  // differs from both the default and this thread's 3
  int inside = 0, other = 0;
  std::thread worker([&] {
    const ComputeThreads scope(limit);
    inside = omp_get_max_threads();
    std::thread([&] { other = omp_get_max_threads(); }).join();
  });
  worker.join();
  EXPECT_EQ(inside, limit);
  EXPECT_EQ(other, baseline);           // a thread started meanwhile is not limited
  EXPECT_EQ(omp_get_max_threads(), 3);  // nor is this one
}

}  // namespace
}  // namespace supervins::nn
