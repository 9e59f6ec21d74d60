#include "supervins/nn/row_softmax.h"

#include <functional>
#include <stdexcept>

#include <fmt/format.h>

namespace supervins::nn {

std::size_t RowSoftmax::PairHash::operator()(const std::pair<std::int64_t, std::int64_t>& p) const {
  return std::hash<std::int64_t>{}(p.first) * 0x9e3779b97f4a7c15ULL ^ std::hash<std::int64_t>{}(p.second);
}

RowSoftmax::RowSoftmax() : engine_(dnnl::engine::kind::cpu, 0), stream_(engine_) {}
RowSoftmax::~RowSoftmax() = default;

void RowSoftmax::run(float* x, std::int64_t rows, std::int64_t cols) {
  const auto key = std::make_pair(rows, cols);
  auto it = cache_.find(key);
  if (it == cache_.end()) {
    auto entry = std::make_unique<Entry>();
    const dnnl::memory::desc desc({rows, cols}, dnnl::memory::data_type::f32, dnnl::memory::format_tag::ab);
    dnnl::primitive_attr attr;
    attr.set_scratchpad_mode(dnnl::scratchpad_mode::user);
    const dnnl::softmax_forward::primitive_desc pd(
        dnnl::softmax_forward::desc(dnnl::prop_kind::forward_inference, desc, 1), attr, engine_);
    if (pd.scratchpad_desc().get_size() > 0)
      throw std::logic_error("RowSoftmax: oneDNN asks for a scratchpad, which this wrapper does not provide");
    entry->primitive = dnnl::softmax_forward(pd);
    entry->data = dnnl::memory(desc, engine_, DNNL_MEMORY_NONE);
    entry->args = {{DNNL_ARG_SRC, entry->data.get()}, {DNNL_ARG_DST, entry->data.get()}};  // in place
    it = cache_.emplace(key, std::move(entry)).first;
  }
  Entry& e = *it->second;
  e.data.set_data_handle(x);
  const dnnl_status_t status =
      dnnl_primitive_execute(e.primitive.get(), stream_.get(), static_cast<int>(e.args.size()), e.args.data());
  if (status != dnnl_success)
    throw std::runtime_error(fmt::format("RowSoftmax: oneDNN execution failed ({})", static_cast<int>(status)));
}

}  // namespace supervins::nn
