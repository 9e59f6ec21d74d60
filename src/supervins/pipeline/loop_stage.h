#pragma once
// Loop closure in a run: the arrow Estimator -> Loop. It watches the estimator's window after
// every frame; a keyframe that has left the window (marginalised: its pose is as final as the
// VIO gets) is described and handed to loop::LoopClosure: keypoints with descriptors, plus
// descriptors sampled at the estimator's triangulated features, which carry the 3D points PnP
// verification needs. Where they come from:
//  - the learned front end's own network output for that frame (FrameFeatures, kept in
//    frameFeatures() by the pipeline until the keyframe gets here), when it is in the
//    vocabulary's descriptor space (same extractor, dimension and weights file): no second
//    network pass; the landmarks are sampled in its dense descriptor map;
//  - otherwise (KLT, another network, a frame without them) the loop extractor run on the
//    keyframe's cam0 image, re-read from the dataset.
//
// Threads: in a normal run the estimator thread only copies the window (observe()); one
// worker thread loads the image and extracts, and LoopClosure detects and optimises in its own
// threads, so VIO never waits for loop closure. Deterministic: all of it in the caller's
// thread, in order.
//
// At the end, the loop-corrected trajectory is the VIO trajectory with each pose moved by the
// 4-DoF correction of the latest keyframe at or before it (the first keyframe's before it),
// taken from the final, fully optimised pose graph.

#include <atomic>
#include <cstddef>
#include <exception>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "supervins/camera/camera_model.h"
#include "supervins/common/pose.h"
#include "supervins/config/vins_config.h"
#include "supervins/estimator/estimator_update.h"
#include "supervins/io/euroc_dataset.h"
#include "supervins/loop/descriptor_extractor.h"
#include "supervins/loop/keyframe_thinning.h"
#include "supervins/loop/loop_closure.h"
#include "supervins/nn/features.h"
#include "supervins/pipeline/bounded_queue.h"
#include "supervins/pipeline/frame_feature_ring.h"

namespace supervins {

struct LoopStageOptions {
  /// Bag-of-words vocabulary (binary or text); its descriptor kind must be the extractor's.
  std::filesystem::path vocabulary;
  /// The descriptor source (name, weights, keypoints per keyframe).
  loop::DescriptorExtractorOptions extractor;
  /// A map to relocalise into (empty: none), loaded before the first keyframe.
  std::filesystem::path load_map;
  /// Everything in the caller's thread, in order (the run's --deterministic).
  bool deterministic = false;
  /// Extracted keypoints closer than this to a triangulated feature are dropped: the feature
  /// (with its 3D point) stands for that spot. SuperPoint's descriptors are interpolated from
  /// an 8-px grid, so a keypoint a few pixels from a feature has nearly its descriptor, and the
  /// ratio test would then reject the feature's matches (best and second best alike): one
  /// cell's width keeps the two apart. [px]
  double duplicate_radius_px = 8.0;
  /// Keyframes waiting for (or in) extraction at most; observe() skips keyframes beyond that
  /// rather than make the VIO wait (the summary counts them). Extraction takes tens of ms and
  /// keyframes come at a few Hz; the queue only absorbs bursts.
  std::size_t queue_capacity = 16;
  /// Describe keyframes with the learned front end's features where they are in the
  /// vocabulary's descriptor space (frameFeatures()); off: always run the loop extractor.
  /// docs/benchmarks.md, "Keyframes described by the learned front end", measures both.
  bool use_frontend_features = true;
  /// Keyframe thinning (loop/keyframe_thinning.h): the pose graph sees a few keyframes per
  /// second while moving, none while hovering. All zero: every keyframe.
  loop::KeyframeThinningConfig thinning;
  loop::LoopClosureConfig loop;
};

class LoopStage {
 public:
  /// Loads the vocabulary (and the map), builds the extractor; throws InputError/ConfigError
  /// for a bad file or a vocabulary made with other descriptors.
  LoopStage(const DatasetSource& dataset, const VinsConfig& config, LoopStageOptions options);
  ~LoopStage();
  LoopStage(const LoopStage&) = delete;
  LoopStage& operator=(const LoopStage&) = delete;

  /// After each estimator update (estimator thread): hands on the keyframes that left the
  /// window since the previous update.
  void observe(const EstimatorUpdate& update);
  /// The stream has ended: the keyframes still in the window are final too. Waits until every
  /// keyframe is processed and the pose graph is optimised. Rethrows a worker error.
  void finish();

  /// `vio` moved by the final pose graph's corrections (see the file comment); `vio` itself if
  /// no keyframe reached loop closure.
  Trajectory correctedTrajectory(const Trajectory& vio) const;
  std::vector<loop::LoopEvent> events() const { return loop_->events(); }
  loop::LoopClosureStats stats() const { return loop_->stats(); }
  bool relocalised() const { return loop_->relocalised(); }
  void saveMap(const std::filesystem::path& path) { loop_->saveMap(path); }
  std::vector<loop::LoopQueryRecord> queryRecords() const { return loop_->queryRecords(); }
  /// Keyframes skipped because extraction was a full queue behind (0 when it keeps up).
  std::size_t skippedKeyframes() const { return dropped_; }
  /// Keyframes left out by the thinning (options.thinning), not a failure.
  std::size_t thinnedKeyframes() const { return thinned_; }
  /// One line: keyframes, candidates, accepted loops, optimisations, time per keyframe.
  std::string summary() const;
  const loop::DescriptorKind& kind() const { return extractor_->kind(); }

  /// Where the pipeline puts the front end's per-frame features (PipelineOptions::
  /// frame_features); null when options.use_frontend_features is off.
  std::shared_ptr<FrameFeatureRing> frameFeatures() const { return frame_features_; }
  /// Keyframes described from the front end's features / by running the loop extractor.
  std::size_t describedFromFrontend() const { return from_frontend_; }
  std::size_t extracted() const { return extracted_; }
  /// Mean wall time of describing one keyframe each way [ms] (0 when none).
  double frontendMsPerKeyframe() const;
  double extractionMsPerKeyframe() const;

 private:
  struct PendingKeyframe {
    WindowKeyframe keyframe;
    Eigen::Isometry3d T_body_cam = Eigen::Isometry3d::Identity();
    /// The front end's features of this frame, or null: extract.
    std::shared_ptr<const FrameFeatures> features;
  };

  void emitLeaving(const std::vector<WindowKeyframe>& previous, TimestampNs oldest_now);
  /// Drops the front end's features no keyframe can need any more (EstimatorUpdate::window_times).
  void retainFrontendFeatures(const EstimatorUpdate& update);
  void submit(const WindowKeyframe& keyframe, bool may_drop);
  void describe(const PendingKeyframe& pending);
  /// Whether `features` are in the vocabulary's descriptor space (checked once per weights file).
  bool usable(const FrameFeatures& features);
  /// The loop input from `keypoints` (original pixels) with `descriptors` (row-major) and the
  /// landmarks' descriptors (landmark_descriptors_ when `sampled`, else the nearest keypoint's).
  void buildInput(const PendingKeyframe& pending, Eigen::Vector2i image_size,
                  const std::vector<Eigen::Vector2f>& keypoints, const float* descriptors, bool sampled,
                  double duplicate_radius_px);
  void workerLoop();
  void rethrowWorkerError();
  const CameraFrameRef& frameAt(TimestampNs t) const;

  const DatasetSource& dataset_;
  CameraCalibration cam0_calibration_;
  std::unique_ptr<camera::CameraModel> cam0_;
  LoopStageOptions options_;
  std::unique_ptr<loop::DescriptorExtractor> extractor_;
  std::unique_ptr<loop::LoopClosure> loop_;
  std::shared_ptr<FrameFeatureRing> frame_features_;
  /// The weights file of the last features checked by usable(), and the verdict.
  std::string checked_weights_;
  bool checked_usable_ = false;
  std::size_t not_usable_ = 0;  ///< keyframes whose front-end features were of another space

  // Estimator-thread state.
  std::vector<WindowKeyframe> previous_window_;
  std::size_t window_frames_ = 11;  ///< frames the estimator's window holds (window_size + 1)
  /// Frames the front end may be ahead of the estimator (PipelineOptions::queue_capacity and
  /// the frame being tracked), with room to spare.
  static constexpr std::size_t kFrontendLead = 8;
  Eigen::Isometry3d T_body_cam_ = Eigen::Isometry3d::Identity();
  TimestampNs last_submitted_t_ = 0;
  std::size_t dropped_ = 0;  ///< keyframes skipped because extraction was a full queue behind
  std::size_t thinned_ = 0;  ///< keyframes the thinning left out
  loop::KeyframeThinning thinning_;
  bool finished_ = false;

  // Worker state (touched by the worker only, or by the caller when deterministic).
  cv::Mat image_;
  nn::Features features_;
  std::vector<Eigen::Vector2f> landmark_pixels_;
  std::vector<float> landmark_descriptors_;
  std::vector<int> nearest_;  ///< per landmark: the extracted keypoint within the radius, or -1
  std::vector<char> taken_;   ///< per keypoint: a landmark stands for it
  std::vector<float> rows_;   ///< the keyframe's descriptors, row-major
  loop::LoopKeyframeInput input_;
  std::vector<Eigen::Vector2f> network_pixels_;  ///< landmark pixels in the front end's network image
  /// Wall time of describing keyframes from the front end's features / by extraction (loading,
  /// extraction or sampling, building the input), and how many each way.
  double frontend_ms_total_ = 0.0, extraction_ms_total_ = 0.0;
  std::atomic<std::size_t> from_frontend_{0}, extracted_{0};
  /// VIO body poses of the keyframes handed on, in time order (for correctedTrajectory).
  Trajectory keyframe_vio_;

  std::optional<BoundedQueue<PendingKeyframe>> queue_;
  std::thread worker_;
  std::exception_ptr worker_error_;
  std::atomic<bool> worker_failed_{false};  ///< set after worker_error_ is stored
  std::atomic<std::size_t> in_flight_{0};   ///< queued or being described
};

}  // namespace supervins
