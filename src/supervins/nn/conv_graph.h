#pragma once
// A small static graph of oneDNN primitives for the convolutional networks (SuperPoint, XFeat).
// A network describes its layers once per input size; `build()` lets oneDNN choose the fastest
// memory layouts (blocked nChw16c and friends), creates every primitive and every buffer, and
// reorders the weights into the chosen layouts. `run()` then executes with no allocation, which
// is what makes the per-frame cost flat. Outputs come back as plain float NHWC, the layout the
// per-pixel post-processing (softmax over channels, descriptor sampling) wants.

#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include <oneapi/dnnl/dnnl.hpp>

namespace supervins::nn {

/// Arithmetic of the heavy kernels. bf16 keeps activations and weights in bfloat16 (fp32
/// accumulation) for roughly twice the throughput on AVX-512-BF16 CPUs; fp32 is exact.
enum class Precision { kFp32, kBf16 };
Precision parsePrecision(const std::string& text);  ///< "fp32" or "bf16"; throws std::invalid_argument
std::string toString(Precision precision);

/// True when oneDNN has bf16 convolution kernels for this CPU (AVX512 with BF16 or AMX, or
/// AVX512 cores it emulates them on). Found once by creating a small bf16 convolution.
bool bf16ConvolutionsSupported();

/// Weights of one 2-D convolution, OIHW, with bias (BatchNorm already folded in when present).
struct ConvWeights {
  int out_channels = 0;
  int in_channels = 0;
  int kernel = 1;
  std::vector<float> weight;  ///< out * in * kernel * kernel
  std::vector<float> bias;    ///< out (zeros when the layer had none)
};

enum class Activation { kNone, kRelu, kSigmoid };

class ConvGraph {
 public:
  using Value = int;  ///< handle of an activation tensor in the graph

  /// bf16 on a CPU without bf16 convolutions (bf16ConvolutionsSupported) runs fp32, with a
  /// warning: the same network, slower, rather than a failure deep inside oneDNN.
  explicit ConvGraph(Precision precision = Precision::kFp32);
  /// The precision it runs at (fp32 where bf16 was asked for and is unsupported).
  Precision precision() const { return precision_; }
  ~ConvGraph();
  ConvGraph(const ConvGraph&) = delete;
  ConvGraph& operator=(const ConvGraph&) = delete;

  /// Clears the graph (primitives and buffers are released) to describe a new input size.
  void reset();

  /// A float NCHW input of the given size (batch 1).
  Value input(int channels, int height, int width);
  /// `fp32` forces full precision for this layer on the bf16 path (accuracy-critical heads).
  Value conv(Value in, const ConvWeights& weights, int stride, int padding, Activation activation, bool fp32 = false);
  Value maxPool(Value in, int kernel, int stride);
  Value avgPool(Value in, int kernel, int stride);
  Value add(Value a, Value b);
  /// Bilinear resize with half-pixel centres (PyTorch's align_corners=False).
  Value resizeBilinear(Value in, int height, int width);
  /// Marks `v` as an output, delivered as float NHWC after run().
  void output(Value v);

  /// Creates primitives and buffers; call once after describing the graph.
  void build();
  void run();

  /// Input buffer (NCHW float) of `v`, valid after build().
  float* inputData(Value v);
  /// Output buffer (NHWC float) of `v`, valid after run().
  const float* outputData(Value v) const;
  int channels(Value v) const { return nodes_[static_cast<std::size_t>(v)].c; }
  int height(Value v) const { return nodes_[static_cast<std::size_t>(v)].h; }
  int width(Value v) const { return nodes_[static_cast<std::size_t>(v)].w; }
  bool built() const { return built_; }
  /// Multiply-adds x2 of all convolutions, for GFLOP/s figures.
  double convFlops() const { return conv_flops_; }

 private:
  enum class Op { kInput, kConv, kMaxPool, kAvgPool, kAdd, kResize };
  struct Node {
    Op op = Op::kInput;
    int c = 0, h = 0, w = 0;
    Value a = -1, b = -1;
    const ConvWeights* weights = nullptr;
    int kernel = 1, stride = 1, padding = 0;
    Activation activation = Activation::kNone;
    bool is_output = false;
    bool fp32 = false;
  };
  struct Step {
    dnnl::primitive primitive;
    std::unordered_map<int, dnnl::memory> args;
  };

  Value add(Node node);

  Precision precision_;
  dnnl::engine engine_;
  dnnl::stream stream_;
  std::vector<Node> nodes_;
  std::vector<dnnl::memory> values_;        ///< per node, in the layout its producer chose
  std::vector<dnnl::memory> user_inputs_;   ///< per input node: plain NCHW f32
  std::vector<dnnl::memory> user_outputs_;  ///< per output node: plain NHWC f32
  std::vector<Step> steps_;
  bool built_ = false;
  double conv_flops_ = 0;
};

}  // namespace supervins::nn
