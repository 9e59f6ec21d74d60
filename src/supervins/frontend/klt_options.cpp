#include "supervins/frontend/klt_options.h"

namespace supervins::frontend_detail {

features::KltOptions temporalKltOptions(const FrontendConfig& config) {
  features::KltOptions o;
  o.window = config.klt_window;
  o.max_level = config.klt_levels;
  o.backward_check = config.flow_back;
  o.max_backward_error_px = config.flow_back_max_error_px;
  o.backward_max_level = 1;
  o.backward_from_original = true;
  return o;
}

features::KltOptions stereoKltOptions(const FrontendConfig& config) {
  features::KltOptions o = temporalKltOptions(config);
  o.backward_check = true;
  o.backward_max_level = config.klt_levels;
  o.backward_from_original = false;
  return o;
}

}  // namespace supervins::frontend_detail
