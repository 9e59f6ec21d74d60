#include "supervins/nn/conv_graph.h"

#include <mutex>
#include <stdexcept>

#include <spdlog/spdlog.h>

namespace supervins::nn {

namespace {
using dnnl::memory;
using tag = dnnl::memory::format_tag;
using dt = dnnl::memory::data_type;
}  // namespace

Precision parsePrecision(const std::string& text) {
  if (text == "fp32") return Precision::kFp32;
  if (text == "bf16") return Precision::kBf16;
  throw std::invalid_argument("precision must be fp32 or bf16, not '" + text + "'");
}

std::string toString(Precision precision) {
  return precision == Precision::kBf16 ? "bf16" : "fp32";
}

bool bf16ConvolutionsSupported() {
  // Immutable once computed: whether the machine has the kernels does not change.
  static const bool supported = [] {
    try {
      const dnnl::engine engine(dnnl::engine::kind::cpu, 0);
      const memory::desc src({1, 16, 8, 8}, dt::bf16, tag::any);
      const memory::desc weights({16, 16, 3, 3}, dt::bf16, tag::any);
      const memory::desc bias({16}, dt::f32, tag::x);
      const memory::desc dst({1, 16, 8, 8}, dt::bf16, tag::any);
      const dnnl::convolution_forward::desc desc(dnnl::prop_kind::forward_inference,
                                                 dnnl::algorithm::convolution_direct, src, weights, bias, dst, {1, 1},
                                                 {1, 1}, {1, 1});
      const dnnl::convolution_forward::primitive_desc pd(desc, engine);
      return true;
    } catch (const dnnl::error&) {
      return false;
    }
  }();
  return supported;
}

namespace {

Precision runnablePrecision(Precision requested) {
  if (requested != Precision::kBf16 || bf16ConvolutionsSupported()) return requested;
  static std::once_flag warned;
  std::call_once(warned, [] {
    spdlog::warn(
        "nn: this CPU has no bf16 convolution kernels (oneDNN needs AVX512-BF16, AMX or AVX512); "
        "running the networks in fp32 instead of the configured bf16 (nn_precision)");
  });
  return Precision::kFp32;
}

}  // namespace

ConvGraph::ConvGraph(Precision precision)
    : precision_(runnablePrecision(precision)), engine_(dnnl::engine::kind::cpu, 0), stream_(engine_) {}

ConvGraph::~ConvGraph() = default;

void ConvGraph::reset() {
  nodes_.clear();
  values_.clear();
  user_inputs_.clear();
  user_outputs_.clear();
  steps_.clear();
  built_ = false;
  conv_flops_ = 0;
}

ConvGraph::Value ConvGraph::add(Node node) {
  if (built_) throw std::logic_error("ConvGraph: graph already built; reset() first");
  nodes_.push_back(node);
  return static_cast<Value>(nodes_.size() - 1);
}

ConvGraph::Value ConvGraph::input(int channels, int height, int width) {
  Node n;
  n.op = Op::kInput;
  n.c = channels;
  n.h = height;
  n.w = width;
  return add(n);
}

ConvGraph::Value ConvGraph::conv(Value in, const ConvWeights& weights, int stride, int padding, Activation activation,
                                 bool fp32) {
  const Node& src = nodes_.at(static_cast<std::size_t>(in));
  if (weights.in_channels != src.c) throw std::invalid_argument("ConvGraph::conv: channel mismatch");
  Node n;
  n.op = Op::kConv;
  n.a = in;
  n.weights = &weights;
  n.kernel = weights.kernel;
  n.stride = stride;
  n.padding = padding;
  n.activation = activation;
  n.fp32 = fp32;
  n.c = weights.out_channels;
  n.h = (src.h + 2 * padding - weights.kernel) / stride + 1;
  n.w = (src.w + 2 * padding - weights.kernel) / stride + 1;
  conv_flops_ += 2.0 * weights.out_channels * weights.in_channels * weights.kernel * weights.kernel * n.h * n.w;
  return add(n);
}

ConvGraph::Value ConvGraph::maxPool(Value in, int kernel, int stride) {
  const Node& src = nodes_.at(static_cast<std::size_t>(in));
  Node n;
  n.op = Op::kMaxPool;
  n.a = in;
  n.kernel = kernel;
  n.stride = stride;
  n.c = src.c;
  n.h = (src.h - kernel) / stride + 1;
  n.w = (src.w - kernel) / stride + 1;
  return add(n);
}

ConvGraph::Value ConvGraph::avgPool(Value in, int kernel, int stride) {
  Value v = maxPool(in, kernel, stride);
  nodes_.back().op = Op::kAvgPool;
  return v;
}

ConvGraph::Value ConvGraph::add(Value a, Value b) {
  const Node& na = nodes_.at(static_cast<std::size_t>(a));
  const Node& nb = nodes_.at(static_cast<std::size_t>(b));
  if (na.c != nb.c || na.h != nb.h || na.w != nb.w) throw std::invalid_argument("ConvGraph::add: shape mismatch");
  Node n;
  n.op = Op::kAdd;
  n.a = a;
  n.b = b;
  n.c = na.c;
  n.h = na.h;
  n.w = na.w;
  return add(n);
}

ConvGraph::Value ConvGraph::resizeBilinear(Value in, int height, int width) {
  Node n;
  n.op = Op::kResize;
  n.a = in;
  n.c = nodes_.at(static_cast<std::size_t>(in)).c;
  n.h = height;
  n.w = width;
  return add(n);
}

void ConvGraph::output(Value v) {
  nodes_.at(static_cast<std::size_t>(v)).is_output = true;
}

void ConvGraph::build() {
  const dt act = precision_ == Precision::kBf16 ? dt::bf16 : dt::f32;
  values_.assign(nodes_.size(), memory());
  user_inputs_.assign(nodes_.size(), memory());
  user_outputs_.assign(nodes_.size(), memory());
  steps_.clear();
  std::vector<Step> weight_reorders;

  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    Node& n = nodes_[i];
    const memory::dims dims = {1, n.c, n.h, n.w};
    switch (n.op) {
      case Op::kInput: {
        user_inputs_[i] = memory({dims, dt::f32, tag::nchw}, engine_);
        if (act == dt::f32) {
          values_[i] = user_inputs_[i];
        } else {
          values_[i] = memory({dims, act, tag::nchw}, engine_);
          dnnl::reorder::primitive_desc pd(user_inputs_[i], values_[i]);
          steps_.push_back({dnnl::reorder(pd), {{DNNL_ARG_FROM, user_inputs_[i]}, {DNNL_ARG_TO, values_[i]}}});
        }
        break;
      }
      case Op::kConv: {
        const ConvWeights& w = *n.weights;
        const memory& src = values_[static_cast<std::size_t>(n.a)];
        const dt type = n.fp32 ? dt::f32 : act;
        const memory::desc wdesc({w.out_channels, w.in_channels, w.kernel, w.kernel}, type, tag::any);
        const memory::desc bdesc({w.out_channels}, dt::f32, tag::x);
        // Outputs are written in f32 even on the bf16 path: the heads' results are not rounded
        // to 8 mantissa bits (consumers of an output get a reorder back to bf16).
        const memory::desc ddesc(dims, n.is_output ? dt::f32 : type, tag::any);
        dnnl::primitive_attr attr;
        if (n.activation != Activation::kNone) {
          dnnl::post_ops ops;
          ops.append_eltwise(
              1.f,
              n.activation == Activation::kRelu ? dnnl::algorithm::eltwise_relu : dnnl::algorithm::eltwise_logistic,
              0.f, 0.f);
          attr.set_post_ops(ops);
        }
        // The source layout is the convolution's choice too (the 1-channel first layer prefers
        // plain NCHW, the others a blocked layout); a reorder bridges when the producer differs.
        const memory::desc sdesc = src.get_desc();
        const memory::desc any_src(sdesc.dims(), type, tag::any);
        dnnl::convolution_forward::desc desc(dnnl::prop_kind::forward_inference, dnnl::algorithm::convolution_direct,
                                             any_src, wdesc, bdesc, ddesc, {n.stride, n.stride}, {n.padding, n.padding},
                                             {n.padding, n.padding});
        dnnl::convolution_forward::primitive_desc pd(desc, attr, engine_);
        memory conv_src = src;
        if (pd.src_desc() != sdesc) {
          conv_src = memory(pd.src_desc(), engine_);
          steps_.push_back({dnnl::reorder(dnnl::reorder::primitive_desc(src, conv_src)),
                            {{DNNL_ARG_FROM, src}, {DNNL_ARG_TO, conv_src}}});
        }
        memory user_w({{w.out_channels, w.in_channels, w.kernel, w.kernel}, dt::f32, tag::oihw}, engine_,
                      const_cast<float*>(w.weight.data()));
        memory wmem(pd.weights_desc(), engine_);
        weight_reorders.push_back({dnnl::reorder(dnnl::reorder::primitive_desc(user_w, wmem)),
                                   {{DNNL_ARG_FROM, user_w}, {DNNL_ARG_TO, wmem}}});
        memory bmem(bdesc, engine_, const_cast<float*>(w.bias.data()));
        values_[i] = memory(pd.dst_desc(), engine_);
        steps_.push_back(
            {dnnl::convolution_forward(pd),
             {{DNNL_ARG_SRC, conv_src}, {DNNL_ARG_WEIGHTS, wmem}, {DNNL_ARG_BIAS, bmem}, {DNNL_ARG_DST, values_[i]}}});
        break;
      }
      case Op::kMaxPool:
      case Op::kAvgPool: {
        const memory& src = values_[static_cast<std::size_t>(n.a)];
        const memory::desc ddesc(dims, act, tag::any);
        const auto alg =
            n.op == Op::kMaxPool ? dnnl::algorithm::pooling_max : dnnl::algorithm::pooling_avg_include_padding;
        dnnl::pooling_v2_forward::desc desc(dnnl::prop_kind::forward_inference, alg, src.get_desc(), ddesc,
                                            {n.stride, n.stride}, {n.kernel, n.kernel}, {0, 0}, {0, 0}, {0, 0});
        dnnl::pooling_v2_forward::primitive_desc pd(desc, engine_);
        values_[i] = memory(pd.dst_desc(), engine_);
        steps_.push_back({dnnl::pooling_v2_forward(pd), {{DNNL_ARG_SRC, src}, {DNNL_ARG_DST, values_[i]}}});
        break;
      }
      case Op::kAdd: {
        const memory& a = values_[static_cast<std::size_t>(n.a)];
        memory b = values_[static_cast<std::size_t>(n.b)];
        if (b.get_desc() != a.get_desc()) {
          memory converted(a.get_desc(), engine_);
          steps_.push_back({dnnl::reorder(dnnl::reorder::primitive_desc(b, converted)),
                            {{DNNL_ARG_FROM, b}, {DNNL_ARG_TO, converted}}});
          b = converted;
        }
        dnnl::binary::desc desc(dnnl::algorithm::binary_add, a.get_desc(), b.get_desc(), a.get_desc());
        dnnl::binary::primitive_desc pd(desc, engine_);
        values_[i] = memory(pd.dst_desc(), engine_);
        steps_.push_back({dnnl::binary(pd), {{DNNL_ARG_SRC_0, a}, {DNNL_ARG_SRC_1, b}, {DNNL_ARG_DST, values_[i]}}});
        break;
      }
      case Op::kResize: {
        const memory& src = values_[static_cast<std::size_t>(n.a)];
        const memory::desc ddesc(dims, act, tag::any);
        dnnl::resampling_forward::desc desc(dnnl::prop_kind::forward_inference, dnnl::algorithm::resampling_linear,
                                            src.get_desc(), ddesc);
        dnnl::resampling_forward::primitive_desc pd(desc, engine_);
        values_[i] = memory(pd.dst_desc(), engine_);
        steps_.push_back({dnnl::resampling_forward(pd), {{DNNL_ARG_SRC, src}, {DNNL_ARG_DST, values_[i]}}});
        break;
      }
    }
    if (n.is_output) {
      const memory::desc user_desc(dims, dt::f32, tag::nhwc);
      if (values_[i].get_desc() == user_desc) {
        // Already float NHWC (the heads' convolutions choose it): read in place, no copy.
        user_outputs_[i] = values_[i];
      } else {
        user_outputs_[i] = memory(user_desc, engine_);
        steps_.push_back({dnnl::reorder(dnnl::reorder::primitive_desc(values_[i], user_outputs_[i])),
                          {{DNNL_ARG_FROM, values_[i]}, {DNNL_ARG_TO, user_outputs_[i]}}});
      }
    }
  }
  for (auto& step : weight_reorders) step.primitive.execute(stream_, step.args);
  stream_.wait();
  built_ = true;
}

void ConvGraph::run() {
  if (!built_) throw std::logic_error("ConvGraph::run before build");
  for (auto& step : steps_) step.primitive.execute(stream_, step.args);
  stream_.wait();
}

float* ConvGraph::inputData(Value v) {
  auto& m = user_inputs_.at(static_cast<std::size_t>(v));
  if (!m) throw std::logic_error("ConvGraph::inputData: not an input");
  return static_cast<float*>(m.get_data_handle());
}

const float* ConvGraph::outputData(Value v) const {
  const auto& m = user_outputs_.at(static_cast<std::size_t>(v));
  if (!m) throw std::logic_error("ConvGraph::outputData: not an output");
  return static_cast<const float*>(m.get_data_handle());
}

}  // namespace supervins::nn
