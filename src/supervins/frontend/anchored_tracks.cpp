#include "supervins/frontend/anchored_tracks.h"

namespace supervins::frontend_detail {

namespace {

features::AnchorRefinerOptions refinerOptions(const FrontendConfig& config) {
  features::AnchorRefinerOptions o;
  o.window = config.klt_anchor_window;
  o.min_correlation = config.klt_anchor_min_correlation;
  o.max_shift_px = config.klt_anchor_max_shift_px;
  return o;
}

}  // namespace

AnchoredTracks::AnchoredTracks(const FrontendConfig& config) : refiner_(refinerOptions(config)) {}

int AnchoredTracks::refine(const cv::Mat& image, const std::vector<FeatureId>& ids, std::vector<cv::Point2f>& points,
                           std::vector<std::uint8_t>& keep, std::vector<std::uint8_t>* moved_flags) {
  seen_.assign(slots_.size(), 0);
  if (moved_flags) moved_flags->assign(ids.size(), 0);
  int moved = 0;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    const auto it = slot_of_.find(ids[i]);
    if (it == slot_of_.end()) continue;
    seen_[it->second] = 1;
    if (!keep[i]) continue;
    features::AnchorPatch& anchor = slots_[it->second];
    cv::Point2f p = points[i];
    switch (refiner_.refine(anchor, image, p)) {
      case features::AnchorOutcome::kRefined:
        points[i] = p;
        ++moved;
        if (moved_flags) (*moved_flags)[i] = 1;
        break;
      case features::AnchorOutcome::kReanchor:
        refiner_.makeAnchor(image, points[i], anchor);
        break;
      case features::AnchorOutcome::kDrop:
        keep[i] = 0;
        break;
    }
  }
  // Release the anchors of tracks that ended (their patches stay allocated for new ones).
  for (auto it = slot_of_.begin(); it != slot_of_.end();) {
    if (seen_[it->second]) {
      ++it;
      continue;
    }
    free_slots_.push_back(it->second);
    it = slot_of_.erase(it);
  }
  return moved;
}

void AnchoredTracks::addMissing(const cv::Mat& image, const std::vector<FeatureId>& ids,
                                const std::vector<cv::Point2f>& points) {
  for (std::size_t i = 0; i < ids.size(); ++i) {
    if (slot_of_.count(ids[i])) continue;
    std::size_t slot;
    if (!free_slots_.empty()) {
      slot = free_slots_.back();
      free_slots_.pop_back();
    } else {
      slot = slots_.size();
      slots_.emplace_back();
    }
    refiner_.makeAnchor(image, points[i], slots_[slot]);
    slot_of_.emplace(ids[i], slot);
  }
}

}  // namespace supervins::frontend_detail
