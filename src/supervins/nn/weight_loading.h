#pragma once
// Reading layer weights out of a safetensors file with the PyTorch names and shapes, so that a
// mismatch names the tensor and both shapes.

#include <string>

#include "supervins/nn/conv_graph.h"
#include "supervins/nn/safetensors.h"

namespace supervins::nn {

/// `<prefix>.weight` [out, in, k, k] and, when `with_bias`, `<prefix>.bias` [out].
ConvWeights loadConv(const SafetensorsFile& file, const std::string& prefix, int out, int in, int kernel,
                     bool with_bias = true);

/// A conv followed by BatchNorm without affine parameters (XFeat's BasicLayer), folded into one
/// conv: either `<conv>.bias` exists (already folded, as exported to ONNX) or the BatchNorm's
/// `<bn>.running_mean` / `<bn>.running_var` are folded here with eps 1e-5.
ConvWeights loadConvBatchNorm(const SafetensorsFile& file, const std::string& conv, const std::string& bn, int out,
                              int in, int kernel);

/// A torch Linear layer: weight [out, in] (row-major, as stored) and bias [out] (zeros if absent
/// and `with_bias` is false).
struct LinearWeights {
  int out = 0;
  int in = 0;
  std::vector<float> weight;
  std::vector<float> bias;
};
LinearWeights loadLinear(const SafetensorsFile& file, const std::string& prefix, int out, int in,
                         bool with_bias = true);

}  // namespace supervins::nn
