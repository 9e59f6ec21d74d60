#include "supervins/pipeline/track_snapshots.h"

#include <algorithm>

namespace supervins {

const char* toString(SnapshotReason reason) {
  switch (reason) {
    case SnapshotReason::kOneThird:
      return "a third of the way";
    case SnapshotReason::kTwoThirds:
      return "two thirds of the way";
    case SnapshotReason::kFewestFeatures:
      return "fewest features";
    case SnapshotReason::kFewestLandmarks:
      return "fewest landmarks while tracking";
    case SnapshotReason::kHighestLatency:
      return "highest latency";
    case SnapshotReason::kFirstTrackingLoss:
      return "first tracking loss";
  }
  return "?";
}

TrackSnapshotSelector::TrackSnapshotSelector(std::size_t total_frames) : total_frames_(total_frames) {}

void TrackSnapshotSelector::observe(const FeatureFrame& frame, const FrameRecord& record, std::size_t index) {
  const auto slot = [&](SnapshotReason r) -> Slot& { return slots_[static_cast<std::size_t>(r)]; };
  // Counts while initialising say little (the first frame is still filling up its tracks).
  const double features = record.features;
  const bool initialising = record.status == EstimatorStatus::kInitialising;
  if (!initialising &&
      (!slot(SnapshotReason::kFewestFeatures).taken || features < slot(SnapshotReason::kFewestFeatures).score))
    take(SnapshotReason::kFewestFeatures, features, frame, record);
  if (record.status == EstimatorStatus::kTracking && record.has_pose) {
    const double landmarks = record.landmarks;
    if (!slot(SnapshotReason::kFewestLandmarks).taken || landmarks < slot(SnapshotReason::kFewestLandmarks).score)
      take(SnapshotReason::kFewestLandmarks, landmarks, frame, record);
  }
  if (!slot(SnapshotReason::kHighestLatency).taken || record.latency_ms > slot(SnapshotReason::kHighestLatency).score)
    take(SnapshotReason::kHighestLatency, record.latency_ms, frame, record);
  if (record.status == EstimatorStatus::kReinitialising && !slot(SnapshotReason::kFirstTrackingLoss).taken)
    take(SnapshotReason::kFirstTrackingLoss, 0.0, frame, record);
  if (total_frames_ > 0) {
    if (!slot(SnapshotReason::kOneThird).taken && 3 * index >= total_frames_)
      take(SnapshotReason::kOneThird, 0.0, frame, record);
    if (!slot(SnapshotReason::kTwoThirds).taken && 3 * index >= 2 * total_frames_)
      take(SnapshotReason::kTwoThirds, 0.0, frame, record);
  }

  Observations& newest = ring_[next_];
  newest.clear();
  for (const FeatureObservation& o : frame.observations)
    if (o.camera == 0) newest.emplace_back(o.id, o.uv.cast<float>());
  next_ = (next_ + 1) % ring_.size();
  ring_size_ = std::min(ring_size_ + 1, ring_.size());
}

void TrackSnapshotSelector::take(SnapshotReason reason, double score, const FeatureFrame& frame,
                                 const FrameRecord& record) {
  Slot& slot = slots_[static_cast<std::size_t>(reason)];
  slot.taken = true;
  slot.score = score;
  TrackSnapshot& s = slot.snapshot;
  s.t = frame.t;
  s.record = record;
  s.reasons.assign(1, reason);
  s.tracks.clear();
  const auto by_id = [](const std::pair<FeatureId, Eigen::Vector2f>& a, FeatureId id) { return a.first < id; };
  for (const FeatureObservation& o : frame.observations) {
    if (o.camera != 0) continue;
    SnapshotTrack track;
    track.id = o.id;
    track.uv[0] = o.uv.cast<float>();
    track.length = 1;
    // Back through the ring, newest first, while the feature was seen.
    for (std::size_t k = 0; k < ring_size_ && track.length < SnapshotTrack::kHistory; ++k) {
      const Observations& previous = ring_[(next_ + ring_.size() - 1 - k) % ring_.size()];
      const auto it = std::lower_bound(previous.begin(), previous.end(), o.id, by_id);
      if (it == previous.end() || it->first != o.id) break;
      track.uv[static_cast<std::size_t>(track.length++)] = it->second;
    }
    s.tracks.push_back(track);
  }
}

std::vector<TrackSnapshot> TrackSnapshotSelector::snapshots() const {
  std::vector<TrackSnapshot> out;
  for (const Slot& slot : slots_) {
    if (!slot.taken) continue;
    const auto same =
        std::find_if(out.begin(), out.end(), [&](const TrackSnapshot& s) { return s.t == slot.snapshot.t; });
    if (same != out.end()) {
      same->reasons.push_back(slot.snapshot.reasons.front());
    } else {
      out.push_back(slot.snapshot);
    }
  }
  std::sort(out.begin(), out.end(), [](const TrackSnapshot& a, const TrackSnapshot& b) { return a.t < b.t; });
  return out;
}

}  // namespace supervins
