#pragma once
// Matrix products on oneDNN's matmul primitive, for the transformer (LightGlue). A primitive is
// specialised to its shapes and strides, and creating one costs about a millisecond, so every
// shape seen is cached together with its memory objects and argument list; a call only swaps
// data pointers and executes. The scratchpad is user-managed: one buffer shared by all cached
// primitives (calls are sequential), grown only when a new primitive needs more, so that an
// execution allocates no scratch memory. Callers keep the number of distinct shapes small by
// rounding point counts up (LightGlue pads them to a multiple of 64).
//
// Keep operands dense (leading dimension = row length): oneDNN 2.6 then runs every LightGlue
// product on its brgemm kernels (ONEDNN_VERBOSE=1 shows brg:avx512_core), where strided or
// transposed operands were dispatched to the older jit-gemm path.

#include <cstdint>
#include <memory>
#include <unordered_map>
#include <vector>

#include <oneapi/dnnl/dnnl.hpp>

#include "supervins/nn/tensor.h"

namespace supervins::nn {

class Matmul {
 public:
  Matmul();
  ~Matmul();
  Matmul(const Matmul&) = delete;
  Matmul& operator=(const Matmul&) = delete;

  /// C[M x N] = alpha * op(A) * op(B) (+ bias[N]), all float, row-major with leading dimensions.
  /// op(A) = A stored [M x K] (or [K x M] when `a_transposed`); op(B) = B stored [K x N] (or
  /// [N x K], a torch Linear weight, when `b_transposed`). `column_offsets` (N floats), when
  /// given, is added to every row after the scaling (a fused post-op: attention masks).
  void run(std::int64_t m, std::int64_t n, std::int64_t k, const float* a, std::int64_t lda, bool a_transposed,
           const float* b, std::int64_t ldb, bool b_transposed, float* c, std::int64_t ldc, const float* bias = nullptr,
           float alpha = 1.f, const float* column_offsets = nullptr);

  std::size_t cachedPrimitives() const { return cache_.size(); }
  /// Times the shared scratchpad grew (only when a new primitive needed more).
  std::size_t scratchpadAllocations() const { return scratchpad_.allocations(); }

 private:
  struct Key {
    std::int64_t m, n, k, lda, ldb, ldc;
    bool a_t, b_t, bias, offsets;
    float alpha;
    bool operator==(const Key&) const = default;
  };
  struct KeyHash {
    std::size_t operator()(const Key& k) const;
  };
  struct Entry {
    dnnl::matmul primitive;
    dnnl::memory a, b, c, bias, offsets, scratchpad;
    std::vector<dnnl_exec_arg_t> args;
  };

  dnnl::engine engine_;
  dnnl::stream stream_;
  std::unordered_map<Key, std::unique_ptr<Entry>, KeyHash> cache_;
  Tensor scratchpad_;  ///< shared by all entries, as floats (64-byte aligned storage)
};

}  // namespace supervins::nn
