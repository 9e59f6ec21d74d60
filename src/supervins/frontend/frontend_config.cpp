#include "supervins/frontend/frontend_config.h"

#include <fmt/format.h>

#include "supervins/common/error.h"

namespace supervins {

void FrontendConfig::validate(const std::string& source) const {
  auto fail = [&source](const char* key, const std::string& what) { throw ConfigError(source, key, what); };
  if (max_cnt < 1) fail("max_cnt", fmt::format("must be at least 1, found {}", max_cnt));
  if (!(min_dist >= 0.0)) fail("min_dist", fmt::format("must not be negative, found {}", min_dist));
  if (!(f_threshold >= 0.0)) fail("F_threshold", fmt::format("must not be negative, found {}", f_threshold));
  if (klt_window < 3 || klt_window % 2 == 0)
    fail("klt_window", fmt::format("must be odd and >= 3, found {}", klt_window));
  if (klt_levels < 0 || klt_levels > 8) fail("klt_levels", fmt::format("must be in [0, 8], found {}", klt_levels));
  if (!(flow_back_max_error_px > 0.0))
    fail("flow_back_max_error", fmt::format("must be positive, found {}", flow_back_max_error_px));
  if (!(shi_tomasi_quality > 0.0 && shi_tomasi_quality < 1.0))
    fail("shi_tomasi_quality", fmt::format("must be in (0, 1), found {}", shi_tomasi_quality));
  if (!(stereo_epipolar_threshold_px >= 0.0))
    fail("stereo_epipolar_threshold", fmt::format("must not be negative, found {}", stereo_epipolar_threshold_px));
  if (!(virtual_focal_px > 0.0)) fail("virtual_focal", fmt::format("must be positive, found {}", virtual_focal_px));
  if (!(match_score_threshold >= 0.0 && match_score_threshold <= 1.0))
    fail("matche_score_threshold", fmt::format("must be in [0, 1], found {}", match_score_threshold));
  if (!(ransac_reproj_threshold > 0.0))
    fail("ransacReprojThreshold", fmt::format("must be positive, found {}", ransac_reproj_threshold));
}

}  // namespace supervins
