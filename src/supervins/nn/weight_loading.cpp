#include "supervins/nn/weight_loading.h"

#include <cmath>

namespace supervins::nn {

ConvWeights loadConv(const SafetensorsFile& file, const std::string& prefix, int out, int in, int kernel,
                     bool with_bias) {
  ConvWeights w;
  w.out_channels = out;
  w.in_channels = in;
  w.kernel = kernel;
  w.weight = file.floats(prefix + ".weight", {out, in, kernel, kernel});
  w.bias = with_bias ? file.floats(prefix + ".bias", {out}) : std::vector<float>(static_cast<std::size_t>(out), 0.f);
  return w;
}

ConvWeights loadConvBatchNorm(const SafetensorsFile& file, const std::string& conv, const std::string& bn, int out,
                              int in, int kernel) {
  if (file.has(conv + ".bias")) return loadConv(file, conv, out, in, kernel, true);
  ConvWeights w = loadConv(file, conv, out, in, kernel, false);
  const auto mean = file.floats(bn + ".running_mean", {out});
  const auto var = file.floats(bn + ".running_var", {out});
  const std::size_t per_out = static_cast<std::size_t>(in) * kernel * kernel;
  for (int o = 0; o < out; ++o) {
    const float scale = 1.f / std::sqrt(var[static_cast<std::size_t>(o)] + 1e-5f);
    for (std::size_t k = 0; k < per_out; ++k) w.weight[static_cast<std::size_t>(o) * per_out + k] *= scale;
    w.bias[static_cast<std::size_t>(o)] = -mean[static_cast<std::size_t>(o)] * scale;
  }
  return w;
}

LinearWeights loadLinear(const SafetensorsFile& file, const std::string& prefix, int out, int in, bool with_bias) {
  LinearWeights w;
  w.out = out;
  w.in = in;
  w.weight = file.floats(prefix + ".weight", {out, in});
  w.bias = with_bias ? file.floats(prefix + ".bias", {out}) : std::vector<float>(static_cast<std::size_t>(out), 0.f);
  return w;
}

}  // namespace supervins::nn
