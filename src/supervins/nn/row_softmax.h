#pragma once
// Softmax over the rows of dense row-major float matrices, in place, on oneDNN's softmax
// primitive (JIT AVX-512 kernels): the attention softmax of LightGlue. As an Eigen row loop
// (AVX2, four passes per row) it was 23 % of the project's matcher's CPU profile at 1024 points;
// oneDNN's is 1.6x faster on the dev machine (bench_nn BM_AttentionSoftmax). Primitives are
// cached per shape like Matmul's; an execution allocates no scratch memory. Rows must be dense
// (leading dimension = cols): padded columns are masked instead, by a large negative offset added
// in the product that produced the scores (Matmul's `column_offsets`), so that their weight
// underflows to zero.

#include <cstdint>
#include <memory>
#include <unordered_map>
#include <vector>

#include <oneapi/dnnl/dnnl.hpp>

namespace supervins::nn {

class RowSoftmax {
 public:
  RowSoftmax();
  ~RowSoftmax();
  RowSoftmax(const RowSoftmax&) = delete;
  RowSoftmax& operator=(const RowSoftmax&) = delete;

  /// x[r, :] = softmax(x[r, :]) for r < rows, over all `cols` entries.
  void run(float* x, std::int64_t rows, std::int64_t cols);

  std::size_t cachedPrimitives() const { return cache_.size(); }

 private:
  struct Entry {
    dnnl::softmax_forward primitive;
    dnnl::memory data;
    std::vector<dnnl_exec_arg_t> args;
  };
  struct PairHash {
    std::size_t operator()(const std::pair<std::int64_t, std::int64_t>& p) const;
  };

  dnnl::engine engine_;
  dnnl::stream stream_;
  std::unordered_map<std::pair<std::int64_t, std::int64_t>, std::unique_ptr<Entry>, PairHash> cache_;
};

}  // namespace supervins::nn
