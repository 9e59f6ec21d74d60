#include "supervins/frontend/frontend_config.h"

#include <fmt/format.h>

#include "supervins/common/error.h"
#include "supervins/common/option_table.h"
#include "supervins/io/camera_calibration_check.h"

namespace supervins {

namespace {


OptionTable<FrontendConfig> makeTable() {
  OptionTable<FrontendConfig> t;
  // VINS tracks 150 features, SuperVINS 150-200; 10000 is more than any estimator here solves
  // for in real time, and the per-frame buffers are sized by it.
  t.number("max_cnt", SV_FIELD(max_cnt), Bounds::closed(1, 10000), "", "features tracked per image").required();
  // A radius beyond the largest image side leaves one feature per image; 1e9 made every frame
  // take ~10 s (the mask's discs are drawn pixel by pixel). readVinsConfig also bounds it by the
  // camera's own image size.
  t.number("min_dist", SV_FIELD(min_dist), Bounds::closed(0.0, kMaxImageSide), "px",
           "least distance between two features")
      .required();
  // Thresholds in pixels of the 460 px virtual focal length: 100 px is 12 deg, where the tests
  // reject nothing; above that a value is a typing error.
  t.number("F_threshold", SV_FIELD(f_threshold), Bounds::closed(0.0, 100.0), "px",
           "fundamental-matrix RANSAC threshold of the KLT front end")
      .required();
  t.flag("flow_back", SV_FIELD(flow_back), "KLT's backward check").required();
  t.flag("equalize", SV_FIELD(equalize), "CLAHE before tracking (VINS-Mono)");
  // VINS uses 21; a 101 px window tracks a fifth of a VGA image as one patch, at 23x the cost.
  t.number("klt_window", SV_FIELD(klt_window), Bounds::closed(3, 101).oddOnly(), "px", "KLT window side");
  t.number("klt_levels", SV_FIELD(klt_levels), Bounds::closed(0, 8), "", "KLT pyramid levels above the image");
  t.number("flow_back_max_error", SV_FIELD(flow_back_max_error_px), Bounds::positiveAtMost(100.0), "px",
           "largest forward-backward KLT error");
  t.flag("klt_anchor_refine", SV_FIELD(klt_anchor_refine), "refine KLT tracks against their first patch (affine)");
  t.number("klt_anchor_window", SV_FIELD(klt_anchor_window), Bounds::closed(5, 101).oddOnly(), "px",
           "side of a track's anchor patch");
  t.number("klt_anchor_min_correlation", SV_FIELD(klt_anchor_min_correlation), Bounds::closed(-1.0, 1.0), "",
           "tracks correlating less with their anchor patch are dropped");
  t.number("klt_anchor_max_shift", SV_FIELD(klt_anchor_max_shift_px), Bounds::positiveAtMost(100.0), "px",
           "largest move the anchor refinement may make");
  t.number("shi_tomasi_quality", SV_FIELD(shi_tomasi_quality), Bounds{0.0, 1.0, true, true}, "",
           "Shi-Tomasi quality level of new features");
  t.number("stereo_epipolar_threshold", SV_FIELD(stereo_epipolar_threshold_px), Bounds::closed(0.0, 100.0), "px",
           "stereo matches farther from the epipolar line are refused");
  t.number("matche_score_threshold", SV_FIELD(match_score_threshold), Bounds::closed(0.0, 1.0), "",
           "LightGlue match score threshold (SuperVINS' spelling)");
  t.number("ransacReprojThreshold", SV_FIELD(ransac_reproj_threshold), Bounds::positiveAtMost(100.0), "px",
           "the learned front end's RANSAC threshold");
  t.text("extractor_weight_path", SV_FIELD(extractor_weight_path), "SuperPoint weights", true);
  t.text("matcher_weight_path", SV_FIELD(matcher_weight_path), "LightGlue weights", true);
  t.include(learnedTrackerOptionTable(), SV_FIELD(learned));
  return t;
}


}  // namespace

const OptionTable<FrontendConfig>& frontendOptionTable() {
  static const OptionTable<FrontendConfig> table = makeTable();
  return table;
}

void FrontendConfig::validate(const std::string& source) const {
  frontendOptionTable().check(*this, source);
  // VINS' virtual camera; 1e5 px is a 0.4 deg field of view.
  if (!(virtual_focal_px > 0.0 && virtual_focal_px <= 1e5))
    throw ConfigError(source, "estimator.focal_length",
                      fmt::format("must be within (0, 100000] px, found {}", virtual_focal_px));
}

}  // namespace supervins
