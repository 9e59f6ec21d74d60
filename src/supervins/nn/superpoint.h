#pragma once
// SuperPoint (DeTone et al., 2018), the official architecture: a VGG-style encoder (four stages
// of two 3x3 conv + ReLU, max-pool between them), a detector head (3x3 conv, 1x1 conv to 65
// channels: 64 pixels of an 8x8 cell plus a "no keypoint" dustbin) and a descriptor head (3x3
// conv, 1x1 conv to D channels). Weights: safetensors with the state-dict names of Magic Leap's
// superpoint_v1.pth (`conv1a.weight` ... `convDb.bias`); training/convert_official.py converts
// the official file, and the project's own weights use the same names.
//
// Post-processing follows the LightGlue repository's SuperPoint: softmax over 65 channels, dustbin
// dropped, pixel shuffle to full resolution, max-pool NMS, border removal, threshold, top-k, and
// bilinear descriptor sampling with L2 normalisation. Images whose sides are not multiples of 8
// are padded on the bottom/right by edge replication (keypoints stay inside the real image).
// Optionally (SuperPointConfig::subpixel, off by default as in the official code) each keypoint
// is refined to sub-pixel after NMS and its descriptor sampled at the refined position.
// Reference: training/supervins_models/superpoint.py; parity: tests/nn/test_superpoint_parity.cpp.

#include <array>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "supervins/nn/conv_graph.h"
#include "supervins/nn/features.h"
#include "supervins/nn/tensor.h"

namespace supervins::nn {

/// How keypoints get sub-pixel positions after NMS (issue 15; measured in docs/benchmarks.md,
/// "Sub-pixel keypoints and the features tool").
enum class SubpixelRefinement {
  kNone,       ///< integer pixels of the score map (official SuperPoint)
  kQuadratic,  ///< maximum of a least-squares quadratic fitted to the dense probabilities in the window
  kCorner,     ///< cv::cornerSubPix on the network's input image in the window (gradients orthogonal to the offset)
};
/// "none", "quadratic" or "corner"; parseSubpixelRefinement throws std::invalid_argument otherwise.
SubpixelRefinement parseSubpixelRefinement(const std::string& text);
const char* subpixelRefinementName(SubpixelRefinement method);

/// Offset (dx, dy) from the integer peak (x, y) to the maximum of the least-squares quadratic
/// a + b x + c y + d x^2 + e xy + g y^2 fitted to `scores` (height x width, row-major) in the
/// (2 radius + 1)^2 window around it; pixels outside the image repeat the edge. On a symmetric grid
/// the monomials separate, so each coefficient is one weighted sum (b = sum(x f) / sum(x^2),
/// e = sum(xy f) / sum(x^2 y^2), d = sum((x^2 - m) f) / sum((x^2 - m)^2), m the mean of x^2);
/// training/supervins_models/superpoint.py refine_subpixel is the same closed form. Zero when the
/// fit has no maximum (Hessian not negative definite); otherwise clamped to +-radius.
Eigen::Vector2d quadraticPeakOffset(const float* scores, int height, int width, int x, int y, int radius);

struct SuperPointConfig {
  /// Widths (c1, c2, c3, c4, c5): encoder stages 1-4 and both heads' 3x3 conv. Official
  /// SuperPoint is {64, 64, 128, 128, 256}; a lighter variant only changes these.
  std::array<int, 5> widths{64, 64, 128, 128, 256};
  int descriptor_dim = 256;
  int nms_radius = 4;                  ///< suppression window is (2r+1)^2 pixels
  float keypoint_threshold = 0.0005f;  ///< minimum detector probability
  /// A second, lower threshold for images where the first finds too few keypoints, as ORB-SLAM
  /// falls back from iniThFAST to minThFAST: when fewer than `min_keypoints` NMS peaks lie above
  /// keypoint_threshold, the strongest peaks above keypoint_threshold_min make up the number
  /// (never more than max_keypoints), each where the image varies by at least 2 grey levels in
  /// its 9x9 neighbourhood (a constant black, saturated or blank patch has no point to find,
  /// whatever the network scores there). 0 turns it off; with enough peaks the output is unchanged.
  int min_keypoints = 0;
  float keypoint_threshold_min = 0.0005f;
  int remove_borders = 4;  ///< drop keypoints closer than this (px) to the border
  int max_keypoints = -1;  ///< keep the best k by score; -1 keeps all
  /// Sub-pixel refinement of each NMS peak in a subpixel_window x subpixel_window neighbourhood
  /// (odd, 3..15): the offset never leaves the window (quadratic: clamped; corner: OpenCV
  /// resets a point that leaves it). Scores stay the peak's; descriptors are sampled at the
  /// refined position. Reference: refine_subpixel / corner_subpixel in training/supervins_models.
  SubpixelRefinement subpixel = SubpixelRefinement::kNone;
  int subpixel_window = 5;
  Precision precision = Precision::kFp32;
  int threads = 1;  ///< compute threads of one call (compute_threads.h: 1 is fastest on a shared 2-core machine)

  /// The official configuration with widths and descriptor size read from a weights file, and the
  /// detector settings the weights were evaluated with (metadata `keypoint_threshold`,
  /// `nms_radius`) where the file records them.
  static SuperPointConfig fromWeights(const std::filesystem::path& weights);
};

/// The name of the descriptor space of a SuperPoint network, as the loop's DescriptorKind spells
/// it: "superpoint" for the official widths, "superpoint-16-32-64-64-128" for a lighter variant
/// (its own space even where the descriptor lengths agree).
std::string descriptorSpaceName(const SuperPointConfig& config);

/// Descriptors at arbitrary pixels (x, y) of an image of image_width x image_height from the
/// dense descriptor map SuperPoint computed on it ((cells_high, cells_wide, dim) row-major, as
/// SuperPoint::denseDescriptors()): the same bilinear sampling detectAndDescribe applies at its
/// own keypoints, so both kinds of point share one space. Pixels are clamped into the image;
/// `out` gets n x dim floats, each row L2-normalised.
void sampleDenseDescriptors(const float* dense, int cells_high, int cells_wide, int dim, int image_width,
                            int image_height, const Eigen::Vector2f* pixels, std::size_t n, float* out);

class SuperPoint {
 public:
  /// Loads and checks the weights (InputError naming the tensor on a missing tensor, wrong shape
  /// or dtype, or a truncated file).
  SuperPoint(const std::filesystem::path& weights, const SuperPointConfig& config);

  /// Keypoints and descriptors of an 8-bit (CV_8UC1) or float [0,1] (CV_32FC1) grayscale image.
  Features detectAndDescribe(const cv::Mat& gray);
  /// Same, reusing `out`'s storage.
  void detectAndDescribe(const cv::Mat& gray, Features& out);

  const SuperPointConfig& config() const { return config_; }
  /// Up to `max_keypoints` keypoints of the last call without running the network again: the
  /// ones it returned (`last`, refined as configured), then the next strongest NMS peaks above
  /// keypoint_threshold that max_keypoints cut off (integer pixels; the fallback threshold never
  /// adds to these), their descriptors sampled the
  /// same way. For a consumer that wants more keypoints than tracking does (loop closure's
  /// keyframes). `out` reuses its storage; `last` must be the last call's output.
  void moreKeypoints(const Features& last, std::size_t max_keypoints, Features& out) const;
  /// Detector probabilities before NMS, image size (H x W, row-major), of the last call.
  const float* denseScores() const { return dense_scores_.data(); }
  /// L2-normalised descriptor map of the last call, (H/8, W/8, D) of the padded image.
  const float* denseDescriptors() const { return graph_.outputData(desc_out_); }
  int cellsHigh() const { return graph_.height(desc_out_); }
  int cellsWide() const { return graph_.width(desc_out_); }
  /// Convolution GFLOP of one frame at the current size.
  double convGflop() const { return graph_.convFlops() * 1e-9; }
  /// Wall time of the last call: the convolutional network, and the rest (NMS, sampling).
  double lastNetworkMs() const { return network_ms_; }
  double lastPostprocessMs() const { return postprocess_ms_; }
  /// Storage (re)allocations so far; constant in steady state.
  std::size_t bufferAllocations() const;

 private:
  void prepare(int height, int width);
  void refineSubpixel(Features& out);

  SuperPointConfig config_;
  std::array<ConvWeights, 12> layers_;
  ConvGraph graph_;
  int graph_height_ = -1, graph_width_ = -1;
  ConvGraph::Value input_ = -1, logits_out_ = -1, desc_out_ = -1;
  Tensor dense_scores_;  ///< cropped, before NMS
  Tensor padded_scores_;
  Tensor nms_;
  Tensor nms_work_;
  Tensor sampled_;
  cv::Mat input_image_;                   ///< the network's input (h x w, [0, 1]) for corner refinement
  std::vector<cv::Point2f> corner_work_;  ///< keypoints handed to cv::cornerSubPix
  std::vector<std::int64_t> candidates_;  ///< every NMS peak of the last call, strongest first
  std::size_t returned_ = 0;              ///< how many of them it returned
  std::size_t above_threshold_ = 0;       ///< how many lie above keypoint_threshold (the rest: above the fallback)
  std::size_t graph_builds_ = 0;
  double network_ms_ = 0, postprocess_ms_ = 0;
};

}  // namespace supervins::nn
