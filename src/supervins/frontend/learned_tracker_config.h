#pragma once
// Settings of the learned front end (LearnedFeatureTracker) that VINS-Fusion / SuperVINS files do
// not have. SuperVINS' own keys (max_cnt, min_dist, matche_score_threshold, ransacReprojThreshold,
// extractor_weight_path, matcher_weight_path, F_threshold) stay in FrontendConfig; these are ours,
// read from the same config file under the key written beside each field. Defaults are the
// real-time setting measured in docs/benchmarks.md ("Learned front end (end to end)").

#include <string>

namespace supervins {

class YamlFile;
template <typename Struct>
class OptionTable;

/// The two-view model of the matching enhancement's RANSAC.
enum class LearnedRansacModel {
  kHomography,   ///< homography on the normalised plane, as in the SuperVINS paper
  kFundamental,  ///< fundamental matrix (VINS' rejectWithF), exact for any rigid scene
  kNone,         ///< no RANSAC (for tests and ablations)
};

/// The robust estimator of the matching enhancement's RANSAC (OpenCV's findHomography /
/// findFundamentalMat method).
enum class LearnedRansacMethod {
  kRansac,  ///< cv::RANSAC, a fixed inlier threshold (SuperVINS)
  kMagsac,  ///< cv::USAC_MAGSAC (MAGSAC++): marginalises over thresholds up to ransacReprojThreshold
};

/// How the learned tracker finds its tracks in the right image.
enum class LearnedStereoMatcher {
  kLightGlue,  ///< SuperPoint on the right image + left-right LightGlue (the paper's stereo)
  kKlt,        ///< KLT left -> right from each track's left position, as VINS-Fusion (no 2nd network pass)
};

/// How the learned tracker carries its tracks from one frame to the next.
enum class LearnedTemporalMatcher {
  kLightGlue,  ///< LightGlue to the previous frame's keypoints (SuperVINS), KLT refinement optional
  kKlt,        ///< KLT from each track's position; the networks detect new tracks and recover lost ones
};

struct LearnedTrackerConfig {
  /// `learned_long_side` [px]: the image is resized so that its longer side has this many
  /// pixels before the networks see it; keypoints are mapped back to the original pixels.
  /// 0 keeps the full resolution. 376 halves EuRoC's 752x480: SuperPoint costs ~4x less.
  int long_side = 376;
  /// `learned_max_keypoints`: top-k keypoints per image (extractor output, LightGlue input).
  /// More than max_cnt so that new tracks can be chosen outside the masks.
  int max_keypoints = 400;
  /// `superpoint_keypoint_threshold`, `superpoint_nms_radius` [px of the network image]: the
  /// detector settings the shipped weights were evaluated with (config/models.yaml).
  double keypoint_threshold = 0.005;
  int nms_radius = 4;
  /// `superpoint_min_keypoints`, `superpoint_keypoint_threshold_min`: where fewer than this many
  /// keypoints pass superpoint_keypoint_threshold (a plain wall, a dark frame: the detector's
  /// scores fall with the image's contrast), the strongest below it, down to the second
  /// threshold, make up the number, as ORB-SLAM falls back to minThFAST and as Shi-Tomasi's
  /// relative quality level adapts KLT's corners; only where the image varies (a black or
  /// saturated frame gets none: nn::SuperPointConfig::min_keypoints). 0 turns it off. SuperPoint only.
  int min_keypoints = 0;
  double keypoint_threshold_min = 0.0005;
  /// `superpoint_subpixel`: "none", "quadratic" (maximum of a quadratic fitted to the score map)
  /// or "corner" (cv::cornerSubPix on the network image); `superpoint_subpixel_window` [px of
  /// the network image, odd, 3..15]: the window of either (nn::SuperPointConfig::subpixel).
  /// SuperPoint only. The default is what docs/benchmarks.md measured ("Sub-pixel keypoints and
  /// the features tool").
  std::string subpixel = "none";
  int subpixel_window = 5;
  /// `lightglue_depth_confidence`, `lightglue_width_confidence`: LightGlue's adaptive depth and
  /// width (<= 0 disables either), as the official defaults.
  double depth_confidence = 0.95;
  double width_confidence = 0.99;
  /// `learned_ransac_model`: "homography" (paper), "fundamental" or "none". The threshold is
  /// ransacReprojThreshold, in pixels of the virtual focal length (as F_threshold).
  LearnedRansacModel ransac_model = LearnedRansacModel::kHomography;
  /// `learned_ransac_method`: "ransac" (SuperVINS) or "magsac" (OpenCV's USAC_MAGSAC, MAGSAC++,
  /// with ransacReprojThreshold as its largest threshold).
  LearnedRansacMethod ransac_method = LearnedRansacMethod::kRansac;
  /// `recovery_frames`: a track that LightGlue missed is offered again, with its last descriptor
  /// and position, for this many following frames, so that a point lost for one frame keeps its
  /// id (SuperVINS loses it). 0 disables recovery.
  int recovery_frames = 2;
  /// `learned_stereo`: in stereo, match left tracks to the right image with LightGlue (+ the
  /// epipolar check, stereo_epipolar_threshold). 0 runs the learned tracker monocular even when
  /// a right image comes (halves the cost).
  bool stereo = true;
  /// `learned_stereo_matcher`: "lightglue" or "klt" (LearnedStereoMatcher). KLT skips the right
  /// image's extraction and the second LightGlue call; it also gives a right observation to
  /// tracks that have no descriptor this frame (learned_klt_continue). Both end with the
  /// epipolar check. The default is what docs/benchmarks.md measured better.
  LearnedStereoMatcher stereo_matcher = LearnedStereoMatcher::kKlt;
  /// `learned_klt_refine`: after LightGlue has associated a track with a keypoint, refine its
  /// position by KLT from the track's previous position, starting at the keypoint. Detections
  /// made independently in two frames (at half resolution) are ~1 px apart at best; the
  /// estimator's monocular initialisation takes 0.3 px inliers. A refinement that fails keeps
  /// the keypoint; one that lands farther than `learned_klt_max_px` from it drops the track
  /// (the two disagree, one of them is wrong), which also bounds KLT's drift.
  bool klt_refine = true;
  double klt_max_px = 3.0;
  /// `learned_klt_continue` (needs klt_refine): a track LightGlue did not match is followed by
  /// KLT from its previous position instead (the hybrid: KLT keeps tracks, the networks detect,
  /// match and recover). Such a track has no descriptor in this frame, so it is not matched to
  /// the right image and not remembered for recovery. Off by default until measured better.
  bool klt_continue = false;
  /// `learned_temporal_matcher`: "lightglue" (SuperVINS: every track is matched by LightGlue,
  /// then refined / continued by KLT as set above) or "klt" (the KLT-first hybrid, the `hybrid`
  /// front end): tracks follow pyramidal KLT from frame to frame, with VINS' backward check
  /// (klt_window, klt_levels, flow_back_max_error); each followed track takes the descriptor of
  /// the keypoint within learned_klt_max_px of it, if any; tracks KLT loses are offered for
  /// `recovery_frames` frames to LightGlue against this frame's unclaimed keypoints; new tracks
  /// are the strongest keypoints outside the masks. LightGlue then runs only on the lost tracks.
  LearnedTemporalMatcher temporal_matcher = LearnedTemporalMatcher::kLightGlue;
  /// `nn_precision`: "fp32" or "bf16" convolutions (bf16 only pays on CPUs with AVX512-BF16).
  std::string precision = "fp32";
  /// `xfeat_weight_path`, `lighterglue_weight_path`: the `xfeat` front end's networks
  /// (safetensors converted from ../shared/weights by training/onnx_to_safetensors.py),
  /// resolved against the config file's folder. Empty when the config does not name them.
  std::string xfeat_weight_path;
  std::string lighterglue_weight_path;

  /// Throws ConfigError(source, key, what) for the first out-of-range value.
  void validate(const std::string& source = "front end config") const;
};

/// The keys above, one row each (key, type, default, unit, bounds, meaning): what
/// readLearnedTrackerConfig and validate() use, and what `supervins run --print-config` lists.
const OptionTable<LearnedTrackerConfig>& learnedTrackerOptionTable();

/// Reads the keys above from `yaml` (missing keys keep `defaults`); relative weight paths are
/// resolved against the file's folder. Throws ConfigError naming the file and key.
LearnedTrackerConfig readLearnedTrackerConfig(const YamlFile& yaml, const LearnedTrackerConfig& defaults = {});

}  // namespace supervins
