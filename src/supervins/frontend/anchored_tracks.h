#pragma once
// The anchor patches of a tracker's live tracks, keyed by track id (features/anchor_patch_refiner.h):
// what both trackers use to refine the positions KLT carries from frame to frame against the patch
// each track had where it was first seen (`klt_anchor_refine`).

#include <cstdint>
#include <unordered_map>
#include <vector>

#include <opencv2/core.hpp>

#include "supervins/features/anchor_patch_refiner.h"
#include "supervins/frontend/frontend_config.h"
#include "supervins/types/feature_frame.h"

namespace supervins::frontend_detail {

class AnchoredTracks {
 public:
  /// The refiner's options from the config's klt_anchor_* keys.
  explicit AnchoredTracks(const FrontendConfig& config);

  /// Refines `points[i]` (track `ids[i]`, in `image`) against the track's anchor where it has
  /// one; sets `keep[i]` to 0 (and leaves the rest as they are) for a track whose patch no longer
  /// matches its anchor, and takes a new anchor where the refinement could not be trusted.
  /// Anchors of tracks not in `ids` are released (those whose `keep` is 0 on entry are skipped
  /// and keep theirs until a later call). Returns how many points were moved; `moved`, when
  /// given, is set to 1 for each of them and 0 for the rest.
  int refine(const cv::Mat& image, const std::vector<FeatureId>& ids, std::vector<cv::Point2f>& points,
             std::vector<std::uint8_t>& keep, std::vector<std::uint8_t>* moved = nullptr);

  /// Takes an anchor in `image` for every track in `ids` that has none (new and recovered ones).
  void addMissing(const cv::Mat& image, const std::vector<FeatureId>& ids, const std::vector<cv::Point2f>& points);

  std::size_t size() const { return slot_of_.size(); }

 private:
  features::AnchorPatchRefiner refiner_;
  std::unordered_map<FeatureId, std::size_t> slot_of_;
  std::vector<features::AnchorPatch> slots_;
  std::vector<std::size_t> free_slots_;
  std::vector<std::uint8_t> seen_;  // per slot, scratch of refine()
};

}  // namespace supervins::frontend_detail
