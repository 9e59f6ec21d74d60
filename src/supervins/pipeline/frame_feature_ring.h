#pragma once
// The learned front end's per-frame network output (FrameFeatures), kept from the moment the
// front end computes it until the estimator's keyframe for that time reaches loop closure, so
// that the loop stage describes the keyframe with it instead of running a network again.
//
// Keyed by time stamp. The front-end thread puts every frame; after each estimator update the
// loop stage keeps only the frames still in the estimator's window and those the front end is
// ahead with (retain()), so the ring holds about a window's worth of frames however long a
// keyframe stays in the window (hovering). A frame handed to the loop stage's worker is a
// shared_ptr: its slot is reused once the worker lets go of it. Slots keep their buffers, so in
// steady state no frame touches fresh memory (a page costs ~13 us here; a SuperPoint dense map
// at 376x240 is ~0.7 MB). Thread-safe.

#include <cstddef>
#include <memory>
#include <mutex>
#include <vector>

#include "supervins/common/time.h"
#include "supervins/types/frame_features.h"

namespace supervins {

class FrameFeatureRing {
 public:
  /// At most `capacity` frames are held; beyond that the oldest goes (counted in evicted()):
  /// a bound for a consumer that never calls retain(), not the normal way out.
  explicit FrameFeatureRing(std::size_t capacity = 64);

  /// A copy of `features` joins the ring, in a free slot's buffers. Frames come in time order;
  /// one not after the newest replaces nothing and is ignored.
  void put(const FrameFeatures& features);
  /// The frame at exactly `t`, or null.
  std::shared_ptr<const FrameFeatures> find(TimestampNs t) const;
  /// Keeps the frames whose time is in `keep` (any order) or after `after`; drops the rest.
  void retain(const std::vector<TimestampNs>& keep, TimestampNs after);
  /// Keeps the newest `count` frames.
  void retainNewest(std::size_t count);

  std::size_t size() const;
  /// Slots ever allocated (constant once the ring and the loop stage's queue are in steady state).
  std::size_t slots() const;
  std::size_t evicted() const;

 private:
  std::size_t capacity_;
  mutable std::mutex mutex_;
  std::vector<std::shared_ptr<FrameFeatures>> pool_;     ///< every slot
  std::vector<std::shared_ptr<FrameFeatures>> entries_;  ///< the ring, oldest first
  std::size_t evicted_ = 0;
};

}  // namespace supervins
