#include "supervins/nn/compute_threads.h"

#include <omp.h>

namespace supervins::nn {

ComputeThreads::ComputeThreads(int threads) : previous_(omp_get_max_threads()) {
  if (threads > 0 && threads != previous_) {
    omp_set_num_threads(threads);
    changed_ = true;
  }
}

ComputeThreads::~ComputeThreads() {
  if (changed_) omp_set_num_threads(previous_);
}

}  // namespace supervins::nn
