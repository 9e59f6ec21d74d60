#pragma once
// The loop-closure stage: consumes keyframes from the estimator (the arrow Estimator -> Loop),
// finds revisited places (bag of words + temporal consistency), verifies them (descriptor or
// LightGlue matches + PnP RANSAC), and corrects the drift with the 4-DoF pose graph. Its
// output is a correction for the VIO poses (`correct`), the corrected keyframe trajectory and
// the list of loop events. A map (keyframes, database, pose graph) can be saved and loaded;
// a run that loads one relocalises into it on its first verified loop with the map.
//
// Threads: with `asynchronous` (the default), addKeyframe only queues the keyframe; one thread
// detects and verifies, another optimises the pose graph on a copy and merges the result, so
// the VIO never waits for either. With it off, addKeyframe does everything before it returns,
// deterministically (tests). Every public method is thread-safe.

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <exception>
#include <filesystem>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "supervins/common/pose.h"
#include "supervins/loop/geometric_verifier.h"
#include "supervins/loop/keyframe_database.h"
#include "supervins/loop/keyframe_matcher.h"
#include "supervins/loop/loop_detector.h"
#include "supervins/loop/loop_keyframe.h"
#include "supervins/loop/pose_graph.h"
#include "supervins/loop/vocabulary.h"

namespace supervins::loop {

struct LoopClosureConfig {
  /// Depth of the direct index used to match features (DBoW2 uses 4 levels up from the leaves
  /// of a 6-level tree, i.e. depth 2).
  int direct_index_level = 2;
  /// Keyframes of this run younger than this (relative to the query) are never candidates:
  /// they are the place the camera is still in.
  double exclude_recent_s = 20.0;
  LoopDetectorConfig detector;
  NearestNeighbourMatcherConfig matcher;  ///< used when no matcher is given
  GeometricVerifierConfig verifier;
  /// Verify a candidate in both directions too (the query's 3D points in the candidate image)
  /// and fuse the two poses (fuseDirections); the loop needs the forward direction to pass, the
  /// reverse one only refines it. A reverse pose that disagrees beyond this chi-square leaves
  /// the loop with its forward pose.
  bool both_directions = false;
  double max_direction_chi2 = 18.5;
  PoseGraphConfig pose_graph;
  /// How keyframes keep their descriptors: int8 (a quarter of the memory; the default) or float.
  DescriptorStorage descriptor_storage = DescriptorStorage::kInt8;
  /// Keep a LoopQueryRecord per keyframe (the recall benchmark; ~100 bytes each).
  bool record_queries = false;
  /// Detection and optimisation in their own threads (a run); off: synchronous (tests).
  bool asynchronous = true;
  /// Keyframes waiting for detection before addKeyframe blocks (it never should: keyframes
  /// come at a few Hz and detection takes milliseconds).
  std::size_t queue_capacity = 64;
  /// The pose-graph thread's CPU budget, as a share of one core (0, 1]: after an optimisation
  /// that took d of thread CPU time, the next one starts no earlier than d (1 / share - 1)
  /// later; the loops found meanwhile all go into it, and flush() does not wait. The whole
  /// graph is re-solved after loops, so on a path that keeps revisiting, back-to-back
  /// optimisations grow with the run (2.4 s each at 3,930 keyframes in the 30-minute run,
  /// docs/benchmarks.md): the budget caps what they add per frame (0.05 x 50 ms = 2.5 ms at
  /// 20 Hz) whatever the graph's size; a small graph's few-ms solves wait tens of ms. 1: back to
  /// back. Only with `asynchronous`.
  double optimisation_core_share = 0.05;
};

struct LoopEvent {
  enum class Kind { kLoop, kRelocalisation };
  Kind kind = Kind::kLoop;
  KeyframeIndex query = 0;
  KeyframeIndex candidate = 0;
  TimestampNs query_t = 0;
  TimestampNs candidate_t = 0;
  int candidate_session = 1;  ///< 0: a keyframe of the loaded map
  double score = 0.0;
  double normalised_score = 0.0;
  int matches = 0;
  int inliers = 0;
  Eigen::Isometry3d T_candidate_query = Eigen::Isometry3d::Identity();
  /// Of [position, yaw] of the loop edge, from PnP (VerifiedLoop::covariance).
  Eigen::Matrix4d covariance = Eigen::Matrix4d::Identity();
  double rms_reprojection_px = 0.0;
  int reverse_inliers = 0;  ///< of the reverse direction when both were fused, else 0
  /// The pose graph switched the loop edge off as inconsistent with the others (events()).
  bool rejected = false;
};

/// One keyframe's database query and what became of it (the recall benchmark reads these: every
/// query's best place and score, not only the accepted loops).
struct LoopQueryRecord {
  enum class Outcome {
    kNoCandidate,  ///< nothing passed the bag-of-words stage (or temporal consistency)
    kRejected,     ///< geometric verification refused the candidate
    kImplausible,  ///< verified, but more than drift can explain
    kAccepted,     ///< a loop edge
  };
  KeyframeIndex query = 0;
  TimestampNs query_t = 0;
  LoopQueryResult detection;  ///< the detector's best place (detection.keyframe) and score
  TimestampNs best_t = 0;     ///< time of detection.keyframe (when detection.has_winner)
  int best_session = 1;
  Outcome outcome = Outcome::kNoCandidate;
  int matches = 0;  ///< verification's putative matches with a 3D point (candidates only)
  int inliers = 0;
};

struct LoopClosureStats {
  std::size_t keyframes = 0;      ///< of this run
  std::size_t map_keyframes = 0;  ///< loaded from a map
  std::size_t candidates = 0;     ///< passed the bag-of-words stage
  std::size_t accepted = 0;       ///< passed geometric verification and became loop edges
  std::size_t implausible = 0;    ///< verified, but more than drift can explain (pose_graph.h)
  std::size_t optimisations = 0;
  double last_optimisation_ms = 0.0;  ///< wall
  double optimisation_cpu_ms_total = 0.0;  ///< the pose-graph solves' thread CPU time, all of them
  double detection_ms_total = 0.0;  ///< transform + query + verification, all keyframes
  /// Heap held by the keyframes (features, descriptors, 3D points), map keyframes included.
  std::size_t keyframe_bytes = 0;
};

class LoopClosure {
 public:
  /// `matcher` defaults to NearestNeighbourMatcher(config.matcher).
  LoopClosure(std::shared_ptr<const Vocabulary> vocabulary, LoopClosureConfig config,
              std::unique_ptr<KeyframeMatcher> matcher = nullptr);
  ~LoopClosure();
  LoopClosure(const LoopClosure&) = delete;
  LoopClosure& operator=(const LoopClosure&) = delete;

  /// Throws InputError for an inconsistent keyframe (and rethrows an error of the worker
  /// threads). Keyframes must come in time order.
  void addKeyframe(const LoopKeyframeInput& keyframe);
  /// Waits until every queued keyframe is processed and no optimisation is pending.
  void flush();

  /// The correction for this run's VIO poses now: T_corrected = correction().apply(T_vio).
  FourDofTransform correction() const;
  Eigen::Isometry3d correct(const Eigen::Isometry3d& T_world_body_vio) const {
    return correction().apply(T_world_body_vio);
  }
  /// Corrected poses of this run's keyframes.
  Trajectory keyframeTrajectory() const;
  std::vector<LoopEvent> events() const;
  /// Every keyframe's query record, in order (query_records_ kept only when record_queries).
  std::vector<LoopQueryRecord> queryRecords() const;
  LoopClosureStats stats() const;
  /// Whether this run has been placed in the loaded map.
  bool relocalised() const;
  /// A copy of the pose graph (tests, diagnostics).
  PoseGraph poseGraph() const;

  /// Loads a map before the first keyframe. Throws InputError for a bad file or a map made
  /// with other descriptors.
  void loadMap(const std::filesystem::path& path);
  /// Flushes, then writes the map (atomically).
  void saveMap(const std::filesystem::path& path);

 private:
  void process(const LoopKeyframeInput& input);
  void detectionLoop();
  void optimisationLoop();
  void requestOptimisation();
  /// Returns the thread CPU time its solves took [s].
  double optimiseNow();
  void rethrowWorkerError();
  KeyframeIndex eligibleBefore(TimestampNs t) const;

  std::shared_ptr<const Vocabulary> vocabulary_;
  LoopClosureConfig config_;
  std::unique_ptr<KeyframeMatcher> matcher_;
  LoopDetector detector_;
  GeometricVerifier verifier_;

  // Detection state: only the detection thread (or the caller, synchronously) touches it,
  // under data_mutex_ (held across one keyframe; saveMap takes it too).
  mutable std::mutex data_mutex_;
  KeyframeDatabase database_;
  std::vector<LoopKeyframe> keyframes_;
  KeyframeIndex session_start_ = 0;  ///< first keyframe of this run
  std::vector<KeyframeMatch> matches_;
  std::vector<KeyframeMatch> reverse_matches_;

  // Shared with the VIO thread (short critical sections only).
  mutable std::mutex graph_mutex_;
  PoseGraph graph_;
  std::uint64_t graph_generation_ = 0;  ///< bumped by relocalisation: stale optimisations are dropped
  std::vector<LoopEvent> events_;
  std::vector<LoopQueryRecord> query_records_;
  LoopClosureStats stats_;

  // Queue and worker coordination.
  std::mutex state_mutex_;
  std::condition_variable work_cv_;
  std::condition_variable idle_cv_;
  std::deque<LoopKeyframeInput> queue_;
  bool detecting_ = false;
  bool optimise_requested_ = false;
  bool optimising_ = false;
  int flushing_ = 0;  ///< flush() calls waiting: the optimisation thread skips its budget pause
  bool stop_ = false;
  std::exception_ptr worker_error_;
  std::thread detection_thread_;
  std::thread optimisation_thread_;
};

}  // namespace supervins::loop
