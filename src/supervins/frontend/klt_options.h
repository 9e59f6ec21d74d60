#pragma once
// The two KLT settings both trackers use: frame to frame (the KLT tracker's tracking, the hybrid
// learned tracker's) and left to right (stereo), from the VINS-Fusion keys of FrontendConfig.

#include "supervins/features/pyramidal_klt.h"
#include "supervins/frontend/frontend_config.h"

namespace supervins::frontend_detail {

/// Between frames: the whole pyramid forward; the backward check (`flow_back`) starts from where
/// the point was, a good guess, so one level above the base suffices for it.
features::KltOptions temporalKltOptions(const FrontendConfig& config);

/// Left to right: the disparity can be large and the backward pass has no guess, so it runs from
/// the right-image position through the whole pyramid, as VINS-Fusion does. The check always runs
/// in stereo (VINS-Fusion ties it to flow_back; a wrong stereo match costs more than a lost one,
/// because it puts a wrong depth into the estimator at once).
features::KltOptions stereoKltOptions(const FrontendConfig& config);

}  // namespace supervins::frontend_detail
