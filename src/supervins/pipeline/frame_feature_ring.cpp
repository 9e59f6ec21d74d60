#include "supervins/pipeline/frame_feature_ring.h"

#include <algorithm>
#include <stdexcept>

namespace supervins {

FrameFeatureRing::FrameFeatureRing(std::size_t capacity) : capacity_(capacity) {
  if (capacity_ == 0) throw std::invalid_argument("FrameFeatureRing: capacity must be >= 1");
}

void FrameFeatureRing::put(const FrameFeatures& features) {
  std::lock_guard lock(mutex_);
  if (!entries_.empty() && features.t <= entries_.back()->t) return;
  if (entries_.size() >= capacity_) {
    entries_.erase(entries_.begin());
    ++evicted_;
  }
  // A slot only the pool holds is free: neither in the ring nor with the loop stage. Nobody else
  // can take a new reference to it, so the count cannot grow behind our back.
  std::shared_ptr<FrameFeatures> slot;
  for (const auto& s : pool_) {
    if (s.use_count() == 1) {
      slot = s;
      break;
    }
  }
  if (!slot) {
    slot = std::make_shared<FrameFeatures>();
    pool_.push_back(slot);
  }
  *slot = features;  // copy-assignment reuses the slot's vectors where they are large enough
  entries_.push_back(std::move(slot));
}

std::shared_ptr<const FrameFeatures> FrameFeatureRing::find(TimestampNs t) const {
  std::lock_guard lock(mutex_);
  auto it = std::lower_bound(entries_.begin(), entries_.end(), t,
                             [](const std::shared_ptr<FrameFeatures>& e, TimestampNs value) { return e->t < value; });
  if (it == entries_.end() || (*it)->t != t) return nullptr;
  return *it;
}

void FrameFeatureRing::retain(const std::vector<TimestampNs>& keep, TimestampNs after) {
  std::lock_guard lock(mutex_);
  std::erase_if(entries_, [&](const std::shared_ptr<FrameFeatures>& e) {
    return e->t <= after && std::find(keep.begin(), keep.end(), e->t) == keep.end();
  });
}

void FrameFeatureRing::retainNewest(std::size_t count) {
  std::lock_guard lock(mutex_);
  if (entries_.size() > count) entries_.erase(entries_.begin(), entries_.end() - static_cast<std::ptrdiff_t>(count));
}

std::size_t FrameFeatureRing::size() const {
  std::lock_guard lock(mutex_);
  return entries_.size();
}

std::size_t FrameFeatureRing::slots() const {
  std::lock_guard lock(mutex_);
  return pool_.size();
}

std::size_t FrameFeatureRing::evicted() const {
  std::lock_guard lock(mutex_);
  return evicted_;
}

}  // namespace supervins
