#include "supervins/nn/superpoint.h"

#include <algorithm>
#include <chrono>
#include <numeric>

#include <fmt/format.h>
#include <opencv2/core.hpp>

#include "supervins/common/error.h"
#include "supervins/nn/compute_threads.h"
#include "supervins/nn/dense_ops.h"
#include "supervins/nn/safetensors.h"
#include "supervins/nn/weight_loading.h"

namespace supervins::nn {

namespace {
constexpr const char* kLayerNames[12] = {"conv1a", "conv1b", "conv2a", "conv2b", "conv3a", "conv3b",
                                         "conv4a", "conv4b", "convPa", "convPb", "convDa", "convDb"};
}

SuperPointConfig SuperPointConfig::fromWeights(const std::filesystem::path& weights) {
  const auto file = SafetensorsFile::open(weights);
  SuperPointConfig config;
  const char* stage[5] = {"conv1a", "conv2a", "conv3a", "conv4a", "convPa"};
  for (int i = 0; i < 5; ++i) {
    const auto& e = file.entry(std::string(stage[i]) + ".weight");
    if (e.shape.size() != 4)
      throw InputError(weights.string(), 0, fmt::format("tensor '{}.weight' is not a 4-d conv weight", stage[i]));
    config.widths[static_cast<std::size_t>(i)] = static_cast<int>(e.shape[0]);
  }
  const auto& db = file.entry("convDb.weight");
  if (db.shape.size() != 4) throw InputError(weights.string(), 0, "tensor 'convDb.weight' is not a 4-d conv weight");
  config.descriptor_dim = static_cast<int>(db.shape[0]);
  return config;
}

SuperPoint::SuperPoint(const std::filesystem::path& weights, const SuperPointConfig& config)
    : config_(config), graph_(config.precision) {
  const auto file = SafetensorsFile::open(weights);
  const auto [c1, c2, c3, c4, c5] = config.widths;
  const int in[12] = {1, c1, c1, c2, c2, c3, c3, c4, c4, c5, c4, c5};
  const int out[12] = {c1, c1, c2, c2, c3, c3, c4, c4, c5, 65, c5, config.descriptor_dim};
  for (int i = 0; i < 12; ++i) {
    const int kernel = (i == 9 || i == 11) ? 1 : 3;
    layers_[static_cast<std::size_t>(i)] = loadConv(file, kLayerNames[i], out[i], in[i], kernel);
  }
  if (config.nms_radius < 0) throw std::invalid_argument("SuperPoint: nms_radius must be >= 0");
}

std::size_t SuperPoint::bufferAllocations() const {
  return graph_builds_ + dense_scores_.allocations() + padded_scores_.allocations() + nms_.allocations() +
         nms_work_.allocations() + sampled_.allocations();
}

void SuperPoint::prepare(int height, int width) {
  const int hp = (height + 7) / 8 * 8, wp = (width + 7) / 8 * 8;
  if (graph_.built() && hp == graph_height_ && wp == graph_width_) return;
  graph_.reset();
  const auto L = [&](int i) -> const ConvWeights& { return layers_[static_cast<std::size_t>(i)]; };
  input_ = graph_.input(1, hp, wp);
  auto x = graph_.conv(input_, L(0), 1, 1, Activation::kRelu);
  x = graph_.conv(x, L(1), 1, 1, Activation::kRelu);
  x = graph_.maxPool(x, 2, 2);
  x = graph_.conv(x, L(2), 1, 1, Activation::kRelu);
  x = graph_.conv(x, L(3), 1, 1, Activation::kRelu);
  x = graph_.maxPool(x, 2, 2);
  x = graph_.conv(x, L(4), 1, 1, Activation::kRelu);
  x = graph_.conv(x, L(5), 1, 1, Activation::kRelu);
  x = graph_.maxPool(x, 2, 2);
  x = graph_.conv(x, L(6), 1, 1, Activation::kRelu);
  x = graph_.conv(x, L(7), 1, 1, Activation::kRelu);
  logits_out_ = graph_.conv(graph_.conv(x, L(8), 1, 1, Activation::kRelu), L(9), 1, 0, Activation::kNone);
  // The descriptor head (5 % of the FLOPs) stays fp32 on the bf16 path: 256-d unit vectors
  // compared by dot products are where 8-bit mantissas show (max relative error 1.8e-2 in bf16,
  // against 1e-2 allowed; tests/nn/test_superpoint_parity.cpp).
  desc_out_ = graph_.conv(graph_.conv(x, L(10), 1, 1, Activation::kRelu, true), L(11), 1, 0, Activation::kNone, true);
  graph_.output(logits_out_);
  graph_.output(desc_out_);
  graph_.build();
  ++graph_builds_;
  graph_height_ = hp;
  graph_width_ = wp;
  padded_scores_.resize({hp, wp});
  nms_.resize({hp, wp});
  nms_work_.resize({5, hp, wp});
  sampled_.resize({config_.descriptor_dim});
}

Features SuperPoint::detectAndDescribe(const cv::Mat& gray) {
  Features out;
  detectAndDescribe(gray, out);
  return out;
}

void SuperPoint::detectAndDescribe(const cv::Mat& gray, Features& out) {
  if (gray.empty() || gray.channels() != 1 || (gray.depth() != CV_8U && gray.depth() != CV_32F))
    throw InputError("SuperPoint: expected a non-empty 8-bit or float single-channel image");
  const ComputeThreads threads(config_.threads);
  const int h = gray.rows, w = gray.cols;
  prepare(h, w);
  const int hp = graph_height_, wp = graph_width_;

  // Input in [0, 1], padded to a multiple of 8 by edge replication.
  float* in = graph_.inputData(input_);
  for (int y = 0; y < hp; ++y) {
    const int sy = std::min(y, h - 1);
    float* dst = in + static_cast<std::ptrdiff_t>(y) * wp;
    if (gray.depth() == CV_8U) {
      const auto* src = gray.ptr<unsigned char>(sy);
      for (int x = 0; x < w; ++x) dst[x] = static_cast<float>(src[x]) / 255.f;
    } else {
      const auto* src = gray.ptr<float>(sy);
      std::copy(src, src + w, dst);
    }
    std::fill(dst + w, dst + wp, dst[w - 1]);
  }
  const auto t0 = std::chrono::steady_clock::now();
  graph_.run();
  const auto t1 = std::chrono::steady_clock::now();
  network_ms_ = std::chrono::duration<double, std::milli>(t1 - t0).count();

  // Dense detector probabilities and their suppression.
  const int hc = hp / 8, wc = wp / 8;
  detectorScores(graph_.outputData(logits_out_), hc, wc, padded_scores_.data());
  simpleNms(padded_scores_.data(), nms_.data(), nms_work_.data(), hp, wp, config_.nms_radius);
  dense_scores_.resize({h, w});
  for (int y = 0; y < h; ++y)
    std::copy_n(padded_scores_.data() + static_cast<std::ptrdiff_t>(y) * wp, w,
                dense_scores_.data() + static_cast<std::ptrdiff_t>(y) * w);

  // Candidates inside the image, away from the border, above threshold; best first (ties: raster).
  candidates_.clear();
  const int b = config_.remove_borders;
  for (int y = b; y < h - b; ++y) {
    const float* row = nms_.data() + static_cast<std::ptrdiff_t>(y) * wp;
    for (int x = b; x < w - b; ++x)
      if (row[x] > config_.keypoint_threshold) candidates_.push_back(static_cast<std::int64_t>(y) * wp + x);
  }
  const float* s = nms_.data();
  std::stable_sort(candidates_.begin(), candidates_.end(), [s](std::int64_t a, std::int64_t c) { return s[a] > s[c]; });
  if (config_.max_keypoints >= 0 && candidates_.size() > static_cast<std::size_t>(config_.max_keypoints))
    candidates_.resize(static_cast<std::size_t>(config_.max_keypoints));

  // Descriptors: normalise the map, sample bilinearly at the keypoints, normalise again.
  const int dim = config_.descriptor_dim;
  auto* desc_map = const_cast<float*>(graph_.outputData(desc_out_));
  l2NormalizeRows(desc_map, static_cast<std::int64_t>(hc) * wc, dim);
  const std::size_t n = candidates_.size();
  out.descriptor_dim = dim;
  out.image_width = w;
  out.image_height = h;
  out.keypoints.resize(n);
  out.scores.resize(n);
  out.descriptors.resize(n * static_cast<std::size_t>(dim));
  constexpr float kCell = 8.f;
  const float sx = static_cast<float>(wc) * kCell - kCell / 2 - 0.5f;
  const float sy = static_cast<float>(hc) * kCell - kCell / 2 - 0.5f;
  for (std::size_t i = 0; i < n; ++i) {
    const int y = static_cast<int>(candidates_[i] / wp), x = static_cast<int>(candidates_[i] % wp);
    out.keypoints[i] = Eigen::Vector2f(static_cast<float>(x), static_cast<float>(y));
    out.scores[i] = s[candidates_[i]];
    const float gx = ((static_cast<float>(x) - kCell / 2 + 0.5f) / sx) * 2.f - 1.f;
    const float gy = ((static_cast<float>(y) - kCell / 2 + 0.5f) / sy) * 2.f - 1.f;
    float* d = out.descriptors.data() + i * static_cast<std::size_t>(dim);
    gridSampleBilinear(desc_map, hc, wc, dim, gx, gy, true, d);
  }
  l2NormalizeRows(out.descriptors.data(), static_cast<std::int64_t>(n), dim);
  postprocess_ms_ = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t1).count();
}

}  // namespace supervins::nn
