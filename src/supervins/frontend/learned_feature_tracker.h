#pragma once
// The SuperVINS front end: a learned extractor (SuperPoint, or XFeat) on every frame, LightGlue
// matching to the previous frame, track ids carried through the matches, and the paper's
// matching enhancement:
//   - LightGlue's match-probability threshold (`matche_score_threshold`);
//   - RANSAC with a strict threshold (`ransacReprojThreshold`): a homography on the normalised
//     plane as in the paper, or a fundamental matrix (`learned_ransac_model`);
//   - a mask of radius r (`min_dist`): no two tracks closer than r (longer tracks win), new
//     points only outside the masks, topped up to `max_cnt`.
// Beyond SuperVINS:
//   - the networks may see a downscaled image (`learned_long_side`); keypoints are mapped back
//     to original pixels, and LightGlue normalises positions with the size the network saw;
//   - recovery: a track LightGlue misses in one frame is offered again, with its last descriptor
//     and position, to the next `recovery_frames` frames in the same LightGlue call, so that a
//     point missed once keeps its id (SuperVINS starts a new track). The tracker cannot know the
//     estimator's keyframes (the data flow goes one way), so this memory of recently lost
//     tracks is what stands in for "the last keyframe"; being one call, it costs only the few
//     extra points;
//   - the KLT-first hybrid (`learned_temporal_matcher: klt`, the `hybrid` front end): KLT carries
//     the tracks between frames, as the classical tracker does, and the networks do what KLT
//     cannot: detect where new tracks should start, and recover tracks KLT lost (LightGlue on the
//     lost tracks' last descriptors against this frame's unclaimed keypoints, each recovered
//     position then refined by KLT from where the track was last seen);
//   - stereo: left tracks found in the right image by KLT (`learned_stereo_matcher: klt`, the
//     default: no second network pass), or matched to the right image's keypoints by LightGlue
//     (`lightglue`, the paper's), then the calibrated epipolar check (`stereo_epipolar_threshold`).
// All per-frame buffers are members and are reused; the networks reuse theirs.

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "supervins/features/fundamental_ransac.h"
#include "supervins/features/homography_ransac.h"
#include "supervins/features/image_pyramid.h"
#include "supervins/features/pyramidal_klt.h"
#include "supervins/features/spread_mask.h"
#include "supervins/features/stereo_epipolar_check.h"
#include "supervins/frontend/anchored_tracks.h"
#include "supervins/frontend/feature_tracker.h"
#include "supervins/frontend/frontend_config.h"
#include "supervins/frontend/learned_extractor.h"
#include "supervins/nn/lightglue.h"

namespace supervins {

/// Which networks a learned tracker runs.
struct LearnedNetworks {
  std::string name = "superpoint";  ///< the tracker's name()
  LearnedExtractorKind extractor = LearnedExtractorKind::kSuperPoint;
  std::filesystem::path extractor_weights;
  std::filesystem::path matcher_weights;
};

/// LightGlue's settings in the learned tracker: the weights' architecture, the filter threshold
/// `matche_score_threshold`, and the adaptive depth / width of the config (`lightglue_*`).
nn::LightGlueConfig learnedMatcherConfig(const FrontendConfig& config, const std::filesystem::path& weights);

/// What the learned parts of the last track() call did, beyond TrackingStats.
struct LearnedTrackingStats {
  int keypoints = 0;          ///< extracted in the left image
  int matches = 0;            ///< LightGlue matches above the score threshold (previous frame + recovery)
  int recovered = 0;          ///< of the tracked, ids recovered after being missed
  int recovered_dropped = 0;  ///< recovered matches dropped because KLT from the last sighting disagreed
  int klt_refined = 0;        ///< tracked positions refined by KLT
  int klt_dropped = 0;        ///< tracks dropped because KLT and LightGlue disagreed
  int klt_continued = 0;      ///< tracks LightGlue missed that KLT followed (learned_klt_continue)
  int klt_tracked = 0;        ///< hybrid: tracks KLT followed from the previous frame
  int snapped = 0;            ///< hybrid: of those, given the descriptor of a keypoint beside them
  // Wall-clock milliseconds of the stages of the last call (they run one after the other, so
  // they add up to nearly the whole call; the networks may use the compute threads inside).
  double extract_ms = 0.0;         ///< left extraction
  double match_ms = 0.0;           ///< temporal LightGlue (previous frame + recovery; hybrid: recovery)
  double refine_ms = 0.0;          ///< KLT refinement / continuation (hybrid: tracking), with the pyramid
  double ransac_ms = 0.0;          ///< the matching enhancement's RANSAC
  double mask_detect_ms = 0.0;     ///< spread mask, lost-track memory, new tracks
  double stereo_extract_ms = 0.0;  ///< right extraction (LightGlue stereo) or pyramid (KLT stereo)
  double stereo_ms = 0.0;          ///< left-right matching (LightGlue or KLT) and the epipolar check
};

class LearnedFeatureTracker final : public FeatureTracker {
 public:
  /// Loads the networks. Throws ConfigError for an invalid config or networks that do not fit
  /// together (descriptor sizes), InputError for missing or malformed weight files,
  /// std::invalid_argument for a missing cam0.
  LearnedFeatureTracker(const FrontendConfig& config, TrackerCameras cameras, const LearnedNetworks& networks);

  std::string name() const override { return name_; }
  FeatureFrame track(const StereoImages& images) override;
  const TrackingStats& lastStats() const override { return stats_; }
  const LearnedTrackingStats& lastLearnedStats() const { return learned_stats_; }
  /// From the next frame on, keeps the left image's keypoints, descriptors and (SuperPoint)
  /// dense descriptor map in original-image pixels (frameFeatures()); costs a copy per frame.
  bool keepFrameFeatures(int max_keypoints) override {
    keep_frame_features_ = true;
    frame_feature_keypoints_ = std::max(max_keypoints, 0);
    return true;
  }
  const FrameFeatures* frameFeatures() const override { return frame_features_valid_ ? &frame_features_ : nullptr; }

 private:
  /// Copies the left extraction into frame_features_ (before the right image's extraction
  /// reuses the network's buffers).
  void copyFrameFeatures(TimestampNs t, cv::Size image_size);
  void checkImage(const cv::Mat& image, const camera::CameraModel& camera, const char* which) const;
  const cv::Mat& prepare(const cv::Mat& image, cv::Mat& buffer) const;
  /// Empties the current tracks and marks every previous and lost track unmatched.
  void clearTracks();
  /// `recovered_from`: 0, or how many frames ago a recovered track was last seen; `from_uv`: its
  /// pixel there (the previous frame for a tracked one).
  void appendTrack(FeatureId id, int length, int keypoint, cv::Point2f uv, const Eigen::Vector2d& previous_xy,
                   int recovered_from, cv::Point2f from_uv);
  void matchToReference();
  /// The hybrid's temporal step: KLT, the keypoints' descriptors for the tracks, recovery.
  void trackWithKlt(const cv::Mat& left);
  void snapToKeypoints();
  void recoverLostTracks();
  /// Hybrid: recovered tracks take KLT's position from where they were last seen (in that frame's
  /// pyramid) instead of the keypoint's, so that all its tracks have KLT's precision; those KLT
  /// cannot follow there, or that land farther than learned_klt_max_px from their keypoint, are
  /// dropped.
  void refineRecoveredWithKlt();
  /// Keeps the left pyramids of the last recovery_frames frames before the previous one.
  void keepPyramidHistory();
  void refineWithKlt(const cv::Mat& left);
  void refineAgainstAnchors(const cv::Mat& left);
  void rejectWithRansac();
  void applySpreadMask();
  void rememberLostTracks();
  void detectNewFeatures(cv::Size image_size);
  void matchRight(const cv::Mat& right_image);
  void matchRightToKeypoints();
  void matchRightWithKlt(const cv::Mat& left_image, const cv::Mat& right_image);
  /// Pyramid levels of the left image: one for the refinement, klt_levels for the hybrid's
  /// tracking or the stereo KLT.
  int leftPyramidLevels() const;
  /// Whether this frame's left pyramid is built before stereo (by the refinement or the hybrid).
  bool temporalStepBuildsPyramid() const;
  FeatureFrame makeFrame(TimestampNs t, double dt);
  void becomeReference();

  /// Keeps the tracks whose flag is set, in order.
  void keepTracks(const std::vector<std::uint8_t>& keep);

  FrontendConfig config_;
  LearnedTrackerConfig learned_;
  TrackerCameras cameras_;
  std::string name_;
  LearnedExtractor extractor_;
  nn::LightGlue matcher_;
  features::SpreadMask spread_mask_;
  features::HomographyRansac homography_ransac_;
  features::FundamentalRansac fundamental_ransac_;
  std::optional<features::StereoEpipolarCheck> epipolar_check_;
  std::optional<frontend_detail::AnchoredTracks> anchors_;  // set when klt_anchor_refine
  features::PyramidalKlt refine_klt_;
  features::PyramidalKlt temporal_klt_;  // learned_temporal_matcher: klt
  features::PyramidalKlt stereo_klt_;    // learned_stereo_matcher: klt
  features::ImagePyramid previous_pyramid_, current_pyramid_, right_pyramid_;
  /// Hybrid: left pyramids of 2, 3, ... frames ago (recovery_frames of them), where recovered
  /// tracks were last seen.
  std::vector<features::ImagePyramid> older_pyramids_;
  cv::Ptr<cv::CLAHE> clahe_;  // null unless config.equalize

  std::string extractor_weights_;
  bool keep_frame_features_ = false;
  int frame_feature_keypoints_ = 0;  ///< 0: the tracker's own keypoints
  nn::Features more_keypoints_;      ///< scratch: the exported keypoints in network pixels
  bool frame_features_valid_ = false;
  FrameFeatures frame_features_;

  FeatureId next_id_ = 0;
  std::optional<TimestampNs> previous_t_;
  TrackingStats stats_;
  LearnedTrackingStats learned_stats_;

  cv::Mat equalized_left_, equalized_right_;
  LearnedKeypoints current_;  // this frame's left keypoints
  LearnedKeypoints right_;

  // The reference LightGlue matches against: the previous frame's keypoints (with the track each
  // one carries, or -1), then the recently lost tracks.
  std::vector<Eigen::Vector2f> reference_keypoints_;
  std::vector<float> reference_descriptors_;
  std::vector<int> reference_track_;
  Eigen::Vector2i reference_size_ = Eigen::Vector2i::Zero();
  std::size_t reference_frame_points_ = 0;  ///< how many of the reference points are the previous frame's

  // The current tracks, in parallel arrays (unsorted; sorted by id only in the output).
  std::vector<FeatureId> ids_;
  std::vector<int> track_lengths_;
  std::vector<int> keypoint_index_;  ///< index into current_ (this frame's keypoints)
  std::vector<cv::Point2f> uv_;
  std::vector<Eigen::Vector2d> xy_;
  std::vector<Eigen::Vector2d> previous_xy_;  ///< where it was last seen (normalised plane)
  /// 0, or for a recovered track how many frames ago it was last seen (2 or more).
  std::vector<std::uint8_t> recovered_;
  std::vector<cv::Point2f> from_uv_;  ///< previous-frame pixel of each tracked one (KLT refinement)

  // The previous frame's tracks (the source of this frame's matches).
  std::vector<FeatureId> previous_ids_;
  std::vector<int> previous_lengths_;
  std::vector<int> previous_keypoint_index_;
  std::vector<Eigen::Vector2d> previous_track_xy_;
  std::vector<cv::Point2f> previous_track_uv_;
  std::vector<std::uint8_t> previous_matched_;

  // Recently lost tracks: last descriptor (in network pixels) and how many frames ago.
  struct LostTracks {
    std::vector<FeatureId> ids;
    std::vector<int> lengths;
    std::vector<Eigen::Vector2f> keypoints;
    std::vector<float> descriptors;
    std::vector<Eigen::Vector2d> xy;
    std::vector<cv::Point2f> uv;  ///< last pixel (the refinement starts there)
    std::vector<int> age;
    std::vector<std::uint8_t> matched;
    void clear();
  };
  LostTracks lost_, next_lost_;

  // Right-image matches of the current tracks (parallel to ids_), and the previous frame's right
  // observations sorted by id, for their velocities.
  std::vector<std::uint8_t> right_status_;
  std::vector<cv::Point2f> right_uv_;
  std::vector<Eigen::Vector2d> right_xy_;
  std::vector<std::pair<FeatureId, Eigen::Vector2d>> previous_right_;
  std::vector<std::pair<FeatureId, Eigen::Vector2d>> current_right_;

  // Scratch.
  nn::MatchResult match_result_;
  std::vector<cv::Point2f> refine_from_, refine_to_;
  std::vector<std::size_t> refine_index_;
  std::vector<Eigen::Vector2f> subset_keypoints_;
  std::vector<float> subset_descriptors_;
  std::vector<std::size_t> subset_track_;        ///< track of each subset point
  std::vector<std::size_t> candidate_keypoint_;  ///< hybrid recovery: keypoint of each subset point
  std::vector<std::uint8_t> status_;
  std::vector<std::uint8_t> used_;
  std::vector<std::uint8_t> anchor_moved_;  ///< refineAgainstAnchors: the tracks it moved
  std::vector<std::size_t> order_;
  cv::Mat free_mask_;
};

/// Builds the learned tracker named `name` ("superpoint": extractor_weight_path +
/// matcher_weight_path; "hybrid": the same networks with learned_temporal_matcher forced to klt;
/// "xfeat": xfeat_weight_path + lighterglue_weight_path) from `config`.
/// Throws ConfigError naming the key when a weight path is not set or the file is absent.
std::unique_ptr<FeatureTracker> makeLearnedFeatureTracker(const std::string& name, const FrontendConfig& config,
                                                          const TrackerCameras& cameras);

}  // namespace supervins
