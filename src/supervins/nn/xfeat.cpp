#include "supervins/nn/xfeat.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

#include "supervins/common/error.h"
#include "supervins/nn/compute_threads.h"
#include "supervins/nn/dense_ops.h"
#include "supervins/nn/safetensors.h"
#include "supervins/nn/weight_loading.h"

namespace supervins::nn {

namespace {

// The backbone's BasicLayers: (name, in, out, kernel, stride, padding), in file order.
struct LayerSpec {
  const char* name;
  int in, out, kernel, stride, padding;
};
constexpr LayerSpec kBasic[] = {
    {"block1.0", 1, 4, 3, 1, 1},          {"block1.1", 4, 8, 3, 2, 1},          {"block1.2", 8, 8, 3, 1, 1},
    {"block1.3", 8, 24, 3, 2, 1},         {"block2.0", 24, 24, 3, 1, 1},        {"block2.1", 24, 24, 3, 1, 1},
    {"block3.0", 24, 64, 3, 2, 1},        {"block3.1", 64, 64, 3, 1, 1},        {"block3.2", 64, 64, 1, 1, 0},
    {"block4.0", 64, 64, 3, 2, 1},        {"block4.1", 64, 64, 3, 1, 1},        {"block4.2", 64, 64, 3, 1, 1},
    {"block5.0", 64, 128, 3, 2, 1},       {"block5.1", 128, 128, 3, 1, 1},      {"block5.2", 128, 128, 3, 1, 1},
    {"block5.3", 128, 64, 1, 1, 0},       {"block_fusion.0", 64, 64, 3, 1, 1},  {"block_fusion.1", 64, 64, 3, 1, 1},
    {"heatmap_head.0", 64, 64, 1, 1, 0},  {"heatmap_head.1", 64, 64, 1, 1, 0},  {"keypoint_head.0", 64, 64, 1, 1, 0},
    {"keypoint_head.1", 64, 64, 1, 1, 0}, {"keypoint_head.2", 64, 64, 1, 1, 0},
};
constexpr int kBasicCount = static_cast<int>(sizeof(kBasic) / sizeof(kBasic[0]));
// Plain convs after the BasicLayers: skip1.1, block_fusion.2, heatmap_head.2, keypoint_head.3.
enum Plain { kSkip = kBasicCount, kFusionOut, kHeatmapOut, kKeypointOut, kLayerCount };

}  // namespace

XFeat::XFeat(const std::filesystem::path& weights, const XFeatConfig& config)
    : config_(config), graph_(config.precision) {
  const auto file = SafetensorsFile::open(weights);
  layers_.resize(kLayerCount);
  for (int i = 0; i < kBasicCount; ++i) {
    const auto& s = kBasic[i];
    layers_[static_cast<std::size_t>(i)] = loadConvBatchNorm(file, std::string(s.name) + ".layer.0",
                                                             std::string(s.name) + ".layer.1", s.out, s.in, s.kernel);
  }
  layers_[kSkip] = loadConv(file, "skip1.1", 24, 1, 1);
  layers_[kFusionOut] = loadConv(file, "block_fusion.2", 64, 64, 1);
  layers_[kHeatmapOut] = loadConv(file, "heatmap_head.2", 1, 64, 1);
  layers_[kKeypointOut] = loadConv(file, "keypoint_head.3", 65, 64, 1);
}

std::size_t XFeat::bufferAllocations() const {
  return graph_builds_ + scores_.allocations() + pooled_.allocations() + pool_tmp_.allocations();
}

void XFeat::prepare(int height, int width) {
  if (graph_.built() && height == graph_height_ && width == graph_width_) return;
  graph_.reset();
  const auto basic = [&](ConvGraph::Value x, int i) {
    const auto& s = kBasic[i];
    return graph_.conv(x, layers_[static_cast<std::size_t>(i)], s.stride, s.padding, Activation::kRelu);
  };
  image_in_ = graph_.input(1, height, width);
  unfolded_in_ = graph_.input(64, height / 8, width / 8);
  auto x1 = image_in_;
  for (int i = 0; i < 4; ++i) x1 = basic(x1, i);
  const auto skip = graph_.conv(graph_.avgPool(image_in_, 4, 4), layers_[kSkip], 1, 0, Activation::kNone);
  auto x2 = graph_.add(x1, skip);
  for (int i = 4; i < 6; ++i) x2 = basic(x2, i);
  auto x3 = x2;
  for (int i = 6; i < 9; ++i) x3 = basic(x3, i);
  auto x4 = x3;
  for (int i = 9; i < 12; ++i) x4 = basic(x4, i);
  auto x5 = x4;
  for (int i = 12; i < 16; ++i) x5 = basic(x5, i);
  const int h8 = graph_.height(x3), w8 = graph_.width(x3);
  auto fused = graph_.add(graph_.add(x3, graph_.resizeBilinear(x4, h8, w8)), graph_.resizeBilinear(x5, h8, w8));
  fused = basic(basic(fused, 16), 17);
  feats_ = graph_.conv(fused, layers_[kFusionOut], 1, 0, Activation::kNone);
  auto heat = basic(basic(feats_, 18), 19);
  heatmap_ = graph_.conv(heat, layers_[kHeatmapOut], 1, 0, Activation::kSigmoid);
  auto kp = basic(basic(basic(unfolded_in_, 20), 21), 22);
  logits_ = graph_.conv(kp, layers_[kKeypointOut], 1, 0, Activation::kNone);
  graph_.output(feats_);
  graph_.output(heatmap_);
  graph_.output(logits_);
  graph_.build();
  ++graph_builds_;
  graph_height_ = height;
  graph_width_ = width;
  scores_.resize({height, width});
  pooled_.resize({height, width});
  pool_tmp_.resize({height, width});
}

Features XFeat::detectAndDescribe(const cv::Mat& gray) {
  Features out;
  detectAndDescribe(gray, out);
  return out;
}

void XFeat::detectAndDescribe(const cv::Mat& gray, Features& out) {
  if (gray.empty() || gray.channels() != 1 || (gray.depth() != CV_8U && gray.depth() != CV_32F))
    throw InputError("XFeat: expected a non-empty 8-bit or float single-channel image");
  const ComputeThreads threads(config_.threads);
  const int H = gray.rows, W = gray.cols;
  const int h = H / 32 * 32, w = W / 32 * 32;
  if (h == 0 || w == 0) throw InputError(fmt::format("XFeat: image {}x{} is smaller than 32x32", W, H));
  prepare(h, w);

  // [0, 1] float, resized (bilinear, half-pixel centres) to a multiple of 32, instance-normalised.
  cv::Mat input(h, w, CV_32F, graph_.inputData(image_in_));
  if (gray.depth() == CV_8U) {
    if (h == H && w == W) {
      gray.convertTo(input, CV_32F, 1.0 / 255.0);
    } else {
      gray.convertTo(resized_, CV_32F, 1.0 / 255.0);
      cv::resize(resized_, input, input.size(), 0, 0, cv::INTER_LINEAR);
    }
  } else if (h == H && w == W) {
    gray.copyTo(input);
  } else {
    cv::resize(gray, input, input.size(), 0, 0, cv::INTER_LINEAR);
  }
  double sum = 0, sum2 = 0;
  const float* px = graph_.inputData(image_in_);
  const std::size_t n = static_cast<std::size_t>(h) * w;
  for (std::size_t i = 0; i < n; ++i) sum += px[i];
  const double mean = sum / static_cast<double>(n);
  for (std::size_t i = 0; i < n; ++i) sum2 += (px[i] - mean) * (px[i] - mean);
  const float inv_std = static_cast<float>(1.0 / std::sqrt(sum2 / static_cast<double>(n) + 1e-5));
  float* norm = graph_.inputData(image_in_);
  for (std::size_t i = 0; i < n; ++i) norm[i] = (norm[i] - static_cast<float>(mean)) * inv_std;
  // 8x8 unfold of the normalised image: channel dy*8+dx of cell (y, x) is pixel (8y+dy, 8x+dx).
  float* unfolded = graph_.inputData(unfolded_in_);
  const int hc = h / 8, wc = w / 8;
  for (int dy = 0; dy < 8; ++dy)
    for (int dx = 0; dx < 8; ++dx)
      for (int y = 0; y < hc; ++y)
        for (int x = 0; x < wc; ++x)
          unfolded[(static_cast<std::ptrdiff_t>(dy * 8 + dx) * hc + y) * wc + x] =
              norm[static_cast<std::ptrdiff_t>(8 * y + dy) * w + 8 * x + dx];
  graph_.run();

  // Keypoint probabilities at full resolution, 5x5 local maxima above the threshold.
  detectorScores(graph_.outputData(logits_), hc, wc, scores_.data());
  maxPoolSame(scores_.data(), pooled_.data(), pool_tmp_.data(), h, w, 2);
  candidates_.clear();
  for (std::size_t i = 0; i < n; ++i)
    if (scores_[i] == pooled_[i] && scores_[i] > config_.detection_threshold)
      candidates_.push_back(static_cast<std::int64_t>(i));
  // Score = probability (nearest) x reliability (bilinear), both sampled the official way.
  const float* heat = graph_.outputData(heatmap_);
  candidate_scores_.resize(candidates_.size());
  const float nx = static_cast<float>(w - 1), ny = static_cast<float>(h - 1);
  for (std::size_t i = 0; i < candidates_.size(); ++i) {
    const int y = static_cast<int>(candidates_[i] / w), x = static_cast<int>(candidates_[i] % w);
    const float gx = 2.f * (static_cast<float>(x) / nx) - 1.f, gy = 2.f * (static_cast<float>(y) / ny) - 1.f;
    float k = 0, r = 0;
    gridSampleNearest(scores_.data(), h, w, 1, gx, gy, &k);
    gridSampleBilinear(heat, hc, wc, 1, gx, gy, false, &r);
    candidate_scores_[i] = (x == 0 && y == 0) ? -1.f : k * r;
  }
  order_.resize(candidates_.size());
  std::iota(order_.begin(), order_.end(), 0);
  std::stable_sort(order_.begin(), order_.end(), [&](std::int64_t a, std::int64_t b) {
    return candidate_scores_[static_cast<std::size_t>(a)] > candidate_scores_[static_cast<std::size_t>(b)];
  });
  std::size_t count = std::min(order_.size(), static_cast<std::size_t>(std::max(0, config_.max_keypoints)));
  while (count > 0 && !(candidate_scores_[static_cast<std::size_t>(order_[count - 1])] > 0.f)) --count;

  // Descriptors: normalised map, bicubic sampling, normalised again.
  auto* feats = const_cast<float*>(graph_.outputData(feats_));
  l2NormalizeRows(feats, static_cast<std::int64_t>(hc) * wc, 64);
  out.descriptor_dim = 64;
  out.image_width = W;
  out.image_height = H;
  out.keypoints.resize(count);
  out.scores.resize(count);
  out.descriptors.resize(count * 64);
  const float rw = static_cast<float>(W) / static_cast<float>(w), rh = static_cast<float>(H) / static_cast<float>(h);
  for (std::size_t i = 0; i < count; ++i) {
    const auto c = static_cast<std::size_t>(order_[i]);
    const int y = static_cast<int>(candidates_[c] / w), x = static_cast<int>(candidates_[c] % w);
    const float gx = 2.f * (static_cast<float>(x) / nx) - 1.f, gy = 2.f * (static_cast<float>(y) / ny) - 1.f;
    gridSampleBicubic(feats, hc, wc, 64, gx, gy, out.descriptors.data() + i * 64);
    out.keypoints[i] = Eigen::Vector2f(static_cast<float>(x) * rw, static_cast<float>(y) * rh);
    out.scores[i] = candidate_scores_[c];
  }
  l2NormalizeRows(out.descriptors.data(), static_cast<std::int64_t>(count), 64);
}

}  // namespace supervins::nn
