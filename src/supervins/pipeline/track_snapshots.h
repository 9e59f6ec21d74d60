#pragma once
// A few frames of a run picked for the report, with their tracks: evenly spaced ones and the
// worst moments (fewest features, fewest landmarks while tracking, highest latency, the first
// tracking loss). Chosen on the fly, from what the estimator stage already has, at no image
// cost: only the tracks are kept (the left-image pixels of each feature in this and the last
// few estimated frames); the report reads the images again from the dataset by time stamp.
// Why not keep the images: the worst frame is only known at the end, so every candidate's image
// would have to be copied when it became the worst so far, in the front end's thread, while the
// dataset keeps them all on disk for free.
//
// Cost per frame: the newest frame's left observations are copied into a ring of reused buffers
// (no allocation once warm); a frame that takes a slot copies its tracks into that slot's
// reused buffer.

#include <array>
#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "supervins/types/feature_frame.h"
#include "supervins/pipeline/frame_record.h"

namespace supervins {

/// Why a snapshot was taken (one frame can stand for several).
enum class SnapshotReason {
  kOneThird,           ///< the frame a third of the way through the run
  kTwoThirds,          ///< two thirds of the way
  kFewestFeatures,     ///< fewest front-end features once initialised
  kFewestLandmarks,    ///< fewest triangulated landmarks while tracking
  kHighestLatency,     ///< longest time from image to estimate
  kFirstTrackingLoss,  ///< the first frame the estimator lost tracking on
};
inline constexpr std::size_t kSnapshotReasons = 6;

const char* toString(SnapshotReason reason);

/// One feature: its left-image pixel in the snapshot frame (uv[0]) and in the estimated frames
/// before it, newest first, as far as the ring reaches (`length` points valid).
struct SnapshotTrack {
  static constexpr int kHistory = 8;
  FeatureId id = 0;
  int length = 0;
  std::array<Eigen::Vector2f, kHistory> uv;
};

struct TrackSnapshot {
  TimestampNs t = 0;
  std::vector<SnapshotReason> reasons;
  FrameRecord record;
  std::vector<SnapshotTrack> tracks;
};

class TrackSnapshotSelector {
 public:
  /// `total_frames`: camera frames the run will track (places the evenly spaced samples).
  explicit TrackSnapshotSelector(std::size_t total_frames);

  /// After the estimator processed `frame`; `record` is its filled record and `index` its
  /// position among the run's tracked frames.
  void observe(const FeatureFrame& frame, const FrameRecord& record, std::size_t index);

  /// The chosen frames in time order, each once (with all its reasons).
  std::vector<TrackSnapshot> snapshots() const;

 private:
  struct Slot {
    bool taken = false;
    double score = 0.0;  ///< the criterion's value (lower is worse for counts, higher for latency)
    TrackSnapshot snapshot;
  };
  using Observations = std::vector<std::pair<FeatureId, Eigen::Vector2f>>;

  void take(SnapshotReason reason, double score, const FeatureFrame& frame, const FrameRecord& record);

  std::size_t total_frames_;
  std::array<Slot, kSnapshotReasons> slots_;
  /// Left observations of the last kHistory - 1 estimated frames, each sorted by id; the next
  /// frame goes to ring_[next_].
  std::array<Observations, SnapshotTrack::kHistory - 1> ring_;
  std::size_t ring_size_ = 0;
  std::size_t next_ = 0;
};

}  // namespace supervins
