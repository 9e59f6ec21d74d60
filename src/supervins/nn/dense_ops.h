#pragma once
// Per-pixel operations on dense maps that follow the convolutional trunks: softmax over channels,
// max-pool non-maximum suppression, L2 normalisation, and PyTorch-compatible grid sampling (so
// that keypoints and descriptors match the reference implementations bit for bit in logic and to
// float rounding in value). Maps are row-major; channel-last maps are (H, W, C).

#include <cstdint>
#include <span>
#include <vector>

namespace supervins::nn {

/// Running maximum over a (2r+1)^2 window with -inf padding (max_pool2d, stride 1, padding r).
/// `tmp` must hold h*w floats.
void maxPoolSame(const float* in, float* out, float* tmp, int h, int w, int radius);

/// SuperPoint's max-pool NMS (two refinement rounds); `scores` h*w in, suppressed map out.
/// `work` must hold 5*h*w floats.
void simpleNms(const float* scores, float* out, float* work, int h, int w, int radius);

/// Softmax over the 65 channels of each cell of logits (hc, wc, 65) with the dustbin dropped and
/// the 8x8 cell shuffled to pixels: scores (8*hc, 8*wc).
void detectorScores(const float* logits, int hc, int wc, float* scores);

/// x / max(||x||, 1e-12) for each of `count` rows of `dim` floats (torch.nn.functional.normalize).
void l2NormalizeRows(float* rows, std::int64_t count, int dim);

/// grid_sample on a channel-last map (h, w, c) at one grid point (gx, gy) in [-1, 1], zero
/// padding; writes c floats to `out`.
void gridSampleBilinear(const float* map, int h, int w, int c, float gx, float gy, bool align_corners, float* out);
void gridSampleNearest(const float* map, int h, int w, int c, float gx, float gy, float* out);
/// Bicubic (A = -0.75) as PyTorch and ONNX Runtime, align_corners=False, zero padding.
void gridSampleBicubic(const float* map, int h, int w, int c, float gx, float gy, float* out);

}  // namespace supervins::nn
