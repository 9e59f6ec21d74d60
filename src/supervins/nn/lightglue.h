#pragma once
// LightGlue (Lindenberger et al., ICCV 2023), the official architecture: an input projection,
// learnable Fourier positional encoding applied as a rotary embedding to normalised keypoints,
// N layers of self- and cross-attention (FFN: Linear-LayerNorm-GELU-Linear on [x, message]),
// and a log-assignment (dual log-softmax plus matchability) read out as mutual nearest
// neighbours above a filter threshold. Adaptive depth stops when enough tokens are confident;
// adaptive width prunes points that are confidently unmatchable. Dimensions, heads and layers
// are parameters, so XFeat's LighterGlue (64 -> 96, 1 head) is the same code.
//
// Weights: safetensors with the official module names (`transformers.{i}.self_attn.Wqkv.weight`,
// ...); training/convert_official.py converts superpoint_lightglue.pth. Only the tensors the
// configuration needs are required: `log_assignment.{i}` for i < N-1 only with pruning,
// `token_confidence.{i}` only with adaptive depth. Reference: training/supervins_models/
// lightglue.py; parity: tests/nn/test_lightglue_parity.cpp.

#include <filesystem>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "supervins/nn/features.h"
#include "supervins/nn/matmul.h"
#include "supervins/nn/row_softmax.h"
#include "supervins/nn/tensor.h"
#include "supervins/nn/weight_loading.h"

namespace supervins::nn {

struct LightGlueConfig {
  int input_dim = 256;       ///< descriptor size of the extractor (input_proj when != descriptor_dim)
  int descriptor_dim = 256;  ///< width of the transformer
  int num_heads = 4;
  int n_layers = 9;
  float filter_threshold = 0.1f;   ///< minimum match probability
  float depth_confidence = 0.95f;  ///< early exit when this share of points is confident; <= 0 disables
  float width_confidence = 0.99f;  ///< prune points with matchability below 1 - this; <= 0 disables
  int pruning_min_keypoints = -1;  ///< prune only while an image has more points than this (official CPU: -1)
  int threads = 1;                 ///< compute threads of one call (compute_threads.h)

  /// Dimensions, heads and layers read from a weights file, thresholds at their defaults;
  /// adaptive depth/width are switched off when the file lacks the heads they need.
  static LightGlueConfig fromWeights(const std::filesystem::path& weights);
};

struct Match {
  int index0 = 0;  ///< keypoint index in the first set
  int index1 = 0;
  float score = 0;  ///< match probability
};

struct MatchResult {
  std::vector<Match> matches;
  int stop_layer = 0;        ///< layers run (1-based), < n_layers when adaptive depth exited early
  int kept0 = 0, kept1 = 0;  ///< points left after pruning
};

class LightGlue {
 public:
  LightGlue(const std::filesystem::path& weights, const LightGlueConfig& config);

  /// Matches two keypoint sets: keypoints in pixels of images of the given (width, height),
  /// descriptors row-major n x input_dim.
  void match(std::span<const Eigen::Vector2f> keypoints0, const float* descriptors0, Eigen::Vector2i size0,
             std::span<const Eigen::Vector2f> keypoints1, const float* descriptors1, Eigen::Vector2i size1,
             MatchResult& out);
  MatchResult match(const Features& f0, const Features& f1);
  void match(const Features& f0, const Features& f1, MatchResult& out);

  const LightGlueConfig& config() const { return config_; }
  /// Log-assignment of the last call, (kept0 + 1) x (kept1 + 1) row-major, dustbins last.
  std::span<const float> logAssignment() const { return {log_assignment_.data(), log_assignment_.size()}; }
  /// Input indices of the points that survived pruning in the last call.
  std::span<const int> keptIndices(int image) const {
    return image == 0 ? std::span<const int>(index_[0]) : std::span<const int>(index_[1]);
  }
  /// GFLOP of the matrix products of the last call.
  double lastGflop() const { return last_flops_ * 1e-9; }
  std::size_t bufferAllocations() const;
  std::size_t cachedPrimitives() const { return gemm_.cachedPrimitives(); }

 private:
  struct LayerWeights {
    /// Wqkv with its output rows regrouped to [q | k | v], each head's channels contiguous
    /// (the official layout interleaves them per channel), so heads split by plain copies.
    LinearWeights wqkv;
    LinearWeights out_proj, self_ffn0, self_ffn3;
    LinearWeights cross_qkv;  ///< to_qk and to_v stacked: one product gives [qk | v]
    LinearWeights to_out, cross_ffn0, cross_ffn3;
    std::vector<float> self_ln_gamma, self_ln_beta, cross_ln_gamma, cross_ln_beta;
    bool has_assignment = false;
    LinearWeights final_proj, matchability;
    bool has_token = false;
    LinearWeights token;
  };
  struct ImageState {
    Tensor input;     ///< [rows, input_dim] staging of the input descriptors (padded rows)
    Tensor x;         ///< [rows, D] descriptors through the layers
    Tensor cos, sin;  ///< [rows, head_dim] rotary encoding
    Tensor cat;       ///< [rows, 2D] FFN input [x, message]
    Tensor hidden;    ///< [rows, 2D]
    Tensor qkv;       ///< [rows, 3D]; in cross attention [rows, 2D] for qk and v
    Tensor q, k, v;   ///< [heads, rows, head_dim], dense per head (q and k rotated in self attention)
    Tensor context;   ///< [heads, rows, head_dim] attention output per head
    Tensor merged;    ///< [rows, D] heads merged back, input of the output projection
    Tensor message;   ///< [rows, D] output projection, then the FFN's output
    Tensor token, matchability;
    Tensor key_mask;  ///< [rows] 0 for real points, a large negative score offset for padding
    int n = 0;
  };

  void linear(const float* x, std::int64_t rows, std::int64_t ldx, const LinearWeights& w, float* y, std::int64_t ldy);
  void selfBlock(const LayerWeights& lw, ImageState& s);
  void crossBlock(const LayerWeights& lw);
  void ffn(const LinearWeights& w0, const std::vector<float>& gamma, const std::vector<float>& beta,
           const LinearWeights& w3, ImageState& s);
  void reserve(int n0, int n1);
  void prune(int layer, ImageState& s, std::vector<int>& index, bool have_token);
  void assignment(const LayerWeights& lw);

  LightGlueConfig config_;
  int head_dim_ = 0;
  bool has_input_proj_ = false;
  LinearWeights input_proj_;
  std::vector<float> posenc_;  ///< [head_dim / 2, 2]
  std::vector<LayerWeights> layers_;
  std::vector<float> confidence_thresholds_;

  void updateKeyMask(ImageState& s);
  /// out[queries x hd] = softmax(scale * q k^T + key_mask) v for one head (dense operands).
  void attend(std::int64_t queries, const float* q, std::int64_t keys, const float* k, const float* v,
              const float* key_mask, float scale, float* out);

  Matmul gemm_;
  RowSoftmax softmax_;
  ImageState state_[2];
  std::vector<int> index_[2];
  Tensor sim_;            ///< attention scores of a query block; the assignment's scores
  Tensor column_scores_;  ///< the assignment's log-softmax over columns
  Tensor mdesc0_, mdesc1_, log_assignment_, z0_, z1_;
  std::vector<int> keep_;
  double last_flops_ = 0;
};

}  // namespace supervins::nn
