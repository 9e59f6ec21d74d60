// Placeholder so that code written against the interface links while the back end is built;
// replaced by the real implementation in the following commits.
#include "supervins/estimator/sliding_window_estimator.h"

namespace supervins {

const char* toString(EstimatorStatus status) {
  switch (status) {
    case EstimatorStatus::kInitialising: return "initialising";
    case EstimatorStatus::kTracking: return "tracking";
    case EstimatorStatus::kReinitialising: return "reinitialising";
  }
  return "unknown";
}

struct SlidingWindowEstimator::Impl {
  EstimatorConfig config;
};

SlidingWindowEstimator::SlidingWindowEstimator(const EstimatorConfig& config) : impl_(std::make_unique<Impl>()) {
  config.validate();
  impl_->config = config;
}
SlidingWindowEstimator::~SlidingWindowEstimator() = default;
SlidingWindowEstimator::SlidingWindowEstimator(SlidingWindowEstimator&&) noexcept = default;
SlidingWindowEstimator& SlidingWindowEstimator::operator=(SlidingWindowEstimator&&) noexcept = default;

void SlidingWindowEstimator::addImu(const ImuSample&) {}

EstimatorUpdate SlidingWindowEstimator::addFeatureFrame(const FeatureFrame& frame) {
  EstimatorUpdate update;
  addFeatureFrame(frame, update);
  return update;
}

void SlidingWindowEstimator::addFeatureFrame(const FeatureFrame& frame, EstimatorUpdate& update) {
  update = EstimatorUpdate{};
  update.t = frame.t;
  update.event = "estimator not implemented yet";
}

void SlidingWindowEstimator::reset() {}

const EstimatorConfig& SlidingWindowEstimator::config() const { return impl_->config; }

}  // namespace supervins
