#pragma once
// XFeat (Potje et al., CVPR 2024) as a learned extractor: the official backbone (a light CNN with
// a fused multi-scale descriptor map, a reliability heatmap and a 65-channel keypoint head on the
// 8x8-unfolded image) and the official sparse post-processing (5x5 max-pool NMS on the keypoint
// probabilities, score = keypoint probability x reliability, top-k, bicubic descriptor sampling).
// The image is resized to a multiple of 32 first and keypoints are mapped back to its pixels.
//
// Weights: safetensors with verlab/accelerated_features names (`block1.0.layer.0.weight`, ...);
// BatchNorm layers are folded at load time, or come folded (a conv bias) from the ONNX exports,
// see training/onnx_to_safetensors.py. Parity: tests/nn/test_onnx_parity.cpp (ONNX Runtime).

#include <array>
#include <filesystem>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "supervins/nn/conv_graph.h"
#include "supervins/nn/features.h"
#include "supervins/nn/tensor.h"

namespace supervins::nn {

struct XFeatConfig {
  int max_keypoints = 4096;           ///< official default top_k
  float detection_threshold = 0.05f;  ///< official default
  Precision precision = Precision::kFp32;
  int threads = 1;  ///< compute threads of one call (compute_threads.h)
};

class XFeat {
 public:
  XFeat(const std::filesystem::path& weights, const XFeatConfig& config);

  /// Keypoints (pixels of `gray`), scores and 64-d descriptors of an 8-bit or float [0,1] image.
  Features detectAndDescribe(const cv::Mat& gray);
  void detectAndDescribe(const cv::Mat& gray, Features& out);

  const XFeatConfig& config() const { return config_; }
  double convGflop() const { return graph_.convFlops() * 1e-9; }
  std::size_t bufferAllocations() const;

 private:
  void prepare(int height, int width);

  XFeatConfig config_;
  std::vector<ConvWeights> layers_;
  ConvGraph graph_;
  int graph_height_ = -1, graph_width_ = -1;
  ConvGraph::Value image_in_ = -1, unfolded_in_ = -1, feats_ = -1, logits_ = -1, heatmap_ = -1;
  cv::Mat resized_;
  Tensor scores_, pooled_, pool_tmp_;
  std::vector<std::int64_t> candidates_;
  std::vector<float> candidate_scores_;
  std::vector<std::int64_t> order_;
  std::size_t graph_builds_ = 0;
};

}  // namespace supervins::nn
