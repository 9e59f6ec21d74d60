#pragma once
// A learned keypoint extractor as the learned tracker uses it: SuperPoint or XFeat run on the
// image resized to a configured long side. Keypoints come out twice: in the pixels of the image
// the network saw (what LightGlue must be given, with that image's size, so that its positional
// encoding is normalised as in training) and mapped back to the original image's pixels (what
// the estimator needs). SuperVINS normalises with the original size instead, which shifts the
// positional encoding whenever the network input is resized.

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "supervins/frontend/learned_tracker_config.h"
#include "supervins/nn/features.h"
#include "supervins/nn/superpoint.h"
#include "supervins/nn/xfeat.h"

namespace supervins {

enum class LearnedExtractorKind { kSuperPoint, kXFeat };

struct LearnedExtractorOptions {
  LearnedExtractorKind kind = LearnedExtractorKind::kSuperPoint;
  std::filesystem::path weights;
  int long_side = 0;  ///< 0 = full size
  int max_keypoints = 400;
  float keypoint_threshold = 0.005f;       ///< SuperPoint only (XFeat keeps its official 0.05)
  int min_keypoints = 0;                   ///< SuperPoint only: the fallback threshold's count (0: off)
  float keypoint_threshold_min = 0.0005f;  ///< SuperPoint only: the fallback threshold
  int nms_radius = 4;                      ///< SuperPoint only
  nn::SubpixelRefinement subpixel = nn::SubpixelRefinement::kNone;  ///< SuperPoint only
  int subpixel_window = 5;                                          ///< SuperPoint only
  nn::Precision precision = nn::Precision::kFp32;
};

/// The extractor settings of the learned tracker's config (the `learned_*` / `superpoint_*` keys).
LearnedExtractorOptions learnedExtractorOptions(const LearnedTrackerConfig& config, LearnedExtractorKind kind,
                                                const std::filesystem::path& weights);

/// One image's keypoints: `net` in network pixels (sorted by descending score, as the networks
/// return them), `uv` the same points in original pixels.
struct LearnedKeypoints {
  nn::Features net;
  std::vector<Eigen::Vector2d> uv;
  Eigen::Vector2i net_size = Eigen::Vector2i::Zero();  ///< (width, height) the network saw

  std::size_t size() const { return uv.size(); }
};

class LearnedExtractor {
 public:
  /// Loads the weights (InputError naming the file or tensor when they are absent or wrong).
  explicit LearnedExtractor(const LearnedExtractorOptions& options);

  /// Extracts from an 8-bit grey image into `out`, reusing its storage.
  void extract(const cv::Mat& gray, LearnedKeypoints& out);

  int descriptorDim() const;
  const LearnedExtractorOptions& options() const { return options_; }

  /// The size the network sees for an image of `size` (the long side scaled to long_side).
  cv::Size networkSize(cv::Size size) const;

  /// The descriptor space's name as the loop's DescriptorKind spells it ("superpoint",
  /// "superpoint-16-32-64-64-128", "xfeat").
  std::string descriptorSpace() const;
  /// Up to `max_keypoints` keypoints of the last extract() (its own, then SuperPoint's next
  /// strongest peaks; XFeat: its own only) in network pixels, without a second network pass.
  void moreKeypoints(const LearnedKeypoints& last, std::size_t max_keypoints, nn::Features& out) const;
  /// SuperPoint's dense descriptor map of the last extract() ((cellsHigh, cellsWide, dim)), null
  /// for XFeat; overwritten by the next extract().
  const float* denseDescriptors() const;
  int cellsHigh() const;
  int cellsWide() const;

 private:
  LearnedExtractorOptions options_;
  std::unique_ptr<nn::SuperPoint> superpoint_;
  std::unique_ptr<nn::XFeat> xfeat_;
  cv::Mat resized_;  // reused across frames
};

}  // namespace supervins
