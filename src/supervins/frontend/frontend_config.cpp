#include "supervins/frontend/frontend_config.h"

#include <fmt/format.h>

#include "supervins/common/bounds.h"
#include "supervins/common/error.h"
#include "supervins/io/camera_calibration_check.h"

namespace supervins {

void FrontendConfig::validate(const std::string& source) const {
  auto fail = [&source](const char* key, const std::string& what) { throw ConfigError(source, key, what); };
  // VINS tracks 150 features, SuperVINS 150-200; 10000 is more than any estimator here solves
  // for in real time, and the per-frame buffers are sized by it.
  requireWithin(source, "max_cnt", max_cnt, 1, 10000);
  // A radius beyond the largest image side leaves one feature per image; 1e9 made every frame
  // take ~10 s (the mask's discs are drawn pixel by pixel). readVinsConfig also bounds it by the
  // camera's own image size.
  requireWithin(source, "min_dist", min_dist, 0.0, static_cast<double>(kMaxImageSide), "px");
  // Thresholds in pixels of the 460 px virtual focal length: 100 px is 12 deg, where the tests
  // reject nothing; above that a value is a typing error.
  requireWithin(source, "F_threshold", f_threshold, 0.0, 100.0, "px");
  // VINS uses 21; a 101 px window tracks a fifth of a VGA image as one patch, at 23x the cost.
  if (klt_window < 3 || klt_window > 101 || klt_window % 2 == 0)
    fail("klt_window", fmt::format("must be odd and within [3, 101] px, found {}", klt_window));
  if (klt_levels < 0 || klt_levels > 8) fail("klt_levels", fmt::format("must be in [0, 8], found {}", klt_levels));
  if (!(flow_back_max_error_px > 0.0 && flow_back_max_error_px <= 100.0))
    fail("flow_back_max_error", fmt::format("must be within (0, 100] px, found {}", flow_back_max_error_px));
  if (!(shi_tomasi_quality > 0.0 && shi_tomasi_quality < 1.0))
    fail("shi_tomasi_quality", fmt::format("must be in (0, 1), found {}", shi_tomasi_quality));
  requireWithin(source, "stereo_epipolar_threshold", stereo_epipolar_threshold_px, 0.0, 100.0, "px");
  // VINS' virtual camera; 1e5 px is a 0.4 deg field of view.
  if (!(virtual_focal_px > 0.0 && virtual_focal_px <= 1e5))
    fail("virtual_focal", fmt::format("must be within (0, 100000] px, found {}", virtual_focal_px));
  if (!(match_score_threshold >= 0.0 && match_score_threshold <= 1.0))
    fail("matche_score_threshold", fmt::format("must be in [0, 1], found {}", match_score_threshold));
  if (!(ransac_reproj_threshold > 0.0 && ransac_reproj_threshold <= 100.0))
    fail("ransacReprojThreshold", fmt::format("must be within (0, 100] px, found {}", ransac_reproj_threshold));
}

}  // namespace supervins
