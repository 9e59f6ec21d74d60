#include "supervins/nn/matmul.h"

#include <bit>
#include <functional>
#include <stdexcept>

#include <fmt/format.h>

namespace supervins::nn {

namespace {
using dnnl::memory;
using dt = dnnl::memory::data_type;
}  // namespace

std::size_t Matmul::KeyHash::operator()(const Key& k) const {
  std::size_t h = 0;
  const auto mix = [&h](std::uint64_t v) {
    h ^= std::hash<std::uint64_t>{}(v) + 0x9e3779b97f4a7c15ULL + (h << 6) + (h >> 2);
  };
  mix(static_cast<std::uint64_t>(k.m));
  mix(static_cast<std::uint64_t>(k.n));
  mix(static_cast<std::uint64_t>(k.k));
  mix(static_cast<std::uint64_t>(k.lda));
  mix(static_cast<std::uint64_t>(k.ldb));
  mix(static_cast<std::uint64_t>(k.ldc));
  mix((k.a_t ? 1u : 0u) | (k.b_t ? 2u : 0u) | (k.bias ? 4u : 0u) | (k.offsets ? 8u : 0u));
  mix(std::bit_cast<std::uint32_t>(k.alpha));
  return h;
}

Matmul::Matmul() : engine_(dnnl::engine::kind::cpu, 0), stream_(engine_) {}
Matmul::~Matmul() = default;

void Matmul::run(std::int64_t m, std::int64_t n, std::int64_t k, const float* a, std::int64_t lda, bool a_transposed,
                 const float* b, std::int64_t ldb, bool b_transposed, float* c, std::int64_t ldc, const float* bias,
                 float alpha, const float* column_offsets) {
  const Key key{m, n, k, lda, ldb, ldc, a_transposed, b_transposed, bias != nullptr, column_offsets != nullptr, alpha};
  auto it = cache_.find(key);
  if (it == cache_.end()) {
    auto entry = std::make_unique<Entry>();
    const memory::desc a_desc({m, k}, dt::f32, a_transposed ? memory::dims{1, lda} : memory::dims{lda, 1});
    const memory::desc b_desc({k, n}, dt::f32, b_transposed ? memory::dims{1, ldb} : memory::dims{ldb, 1});
    const memory::desc c_desc({m, n}, dt::f32, memory::dims{ldc, 1});
    const memory::desc bias_desc({1, n}, dt::f32, memory::dims{n, 1});
    dnnl::primitive_attr attr;
    attr.set_scratchpad_mode(dnnl::scratchpad_mode::user);
    if (alpha != 1.f) attr.set_output_scales(0, {alpha});
    const memory::desc offsets_desc({1, n}, dt::f32, memory::dims{n, 1});
    if (column_offsets != nullptr) {
      dnnl::post_ops ops;
      ops.append_binary(dnnl::algorithm::binary_add, offsets_desc);
      attr.set_post_ops(ops);
    }
    const auto desc = bias != nullptr ? dnnl::matmul::desc(a_desc, b_desc, bias_desc, c_desc)
                                      : dnnl::matmul::desc(a_desc, b_desc, c_desc);
    const dnnl::matmul::primitive_desc pd(desc, attr, engine_);
    entry->primitive = dnnl::matmul(pd);
    entry->a = memory(a_desc, engine_, DNNL_MEMORY_NONE);
    entry->b = memory(b_desc, engine_, DNNL_MEMORY_NONE);
    entry->c = memory(c_desc, engine_, DNNL_MEMORY_NONE);
    entry->args = {{DNNL_ARG_SRC, entry->a.get()}, {DNNL_ARG_WEIGHTS, entry->b.get()}, {DNNL_ARG_DST, entry->c.get()}};
    if (bias != nullptr) {
      entry->bias = memory(bias_desc, engine_, DNNL_MEMORY_NONE);
      entry->args.push_back({DNNL_ARG_BIAS, entry->bias.get()});
    }
    if (column_offsets != nullptr) {
      entry->offsets = memory(offsets_desc, engine_, DNNL_MEMORY_NONE);
      entry->args.push_back({DNNL_ARG_ATTR_MULTIPLE_POST_OP(0) | DNNL_ARG_SRC_1, entry->offsets.get()});
    }
    const memory::desc scratch_desc = pd.scratchpad_desc();
    if (scratch_desc.get_size() > 0) {
      const std::size_t floats = (scratch_desc.get_size() + sizeof(float) - 1) / sizeof(float);
      if (floats > scratchpad_.capacity()) scratchpad_.reserve(floats);
      entry->scratchpad = memory(scratch_desc, engine_, DNNL_MEMORY_NONE);
      entry->args.push_back({DNNL_ARG_SCRATCHPAD, entry->scratchpad.get()});
    }
    it = cache_.emplace(key, std::move(entry)).first;
  }
  Entry& e = *it->second;
  e.a.set_data_handle(const_cast<float*>(a));
  e.b.set_data_handle(const_cast<float*>(b));
  e.c.set_data_handle(c);
  if (bias != nullptr) e.bias.set_data_handle(const_cast<float*>(bias));
  if (column_offsets != nullptr) e.offsets.set_data_handle(const_cast<float*>(column_offsets));
  // The shared scratchpad may have moved when a later primitive grew it.
  if (e.scratchpad) e.scratchpad.set_data_handle(scratchpad_.data());
  // The C API with the prepared argument array: the C++ overload builds a vector per call.
  const dnnl_status_t status =
      dnnl_primitive_execute(e.primitive.get(), stream_.get(), static_cast<int>(e.args.size()), e.args.data());
  if (status != dnnl_success)
    throw std::runtime_error(fmt::format("Matmul: oneDNN execution failed ({})", static_cast<int>(status)));
}

}  // namespace supervins::nn
