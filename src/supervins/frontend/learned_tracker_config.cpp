#include "supervins/frontend/learned_tracker_config.h"

#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "supervins/common/error.h"
#include "supervins/common/option_table.h"
#include "supervins/io/camera_calibration_check.h"

namespace supervins {

namespace {

OptionTable<LearnedTrackerConfig> makeTable() {
  OptionTable<LearnedTrackerConfig> t;
  // Below 64 px the 8x8-cell networks see fewer than 8 cells across.
  t.number("learned_long_side", SV_FIELD(long_side), Bounds::closed(64, kMaxImageSide).orZero(), "px",
           "the networks see the image resized to this longer side (0: full size)");
  // LightGlue's attention is quadratic in the keypoints: 20000 per image is ~2500x the work of
  // the default 400.
  t.number("learned_max_keypoints", SV_FIELD(max_keypoints), Bounds::closed(8, 20000), "", "top-k keypoints per image");
  t.number("superpoint_keypoint_threshold", SV_FIELD(keypoint_threshold), Bounds{0.0, 1.0, false, true}, "",
           "SuperPoint's detection threshold");
  t.number("superpoint_min_keypoints", SV_FIELD(min_keypoints), Bounds::closed(0, 20000), "",
           "fewer keypoints than this above the threshold: the strongest above superpoint_keypoint_threshold_min make "
           "up the number (0: off)");
  t.number("superpoint_keypoint_threshold_min", SV_FIELD(keypoint_threshold_min), Bounds{0.0, 1.0, false, true}, "",
           "SuperPoint's fallback detection threshold (at most superpoint_keypoint_threshold)");
  t.number("superpoint_nms_radius", SV_FIELD(nms_radius), Bounds::closed(0, 32), "px",
           "SuperPoint's non-maximum suppression radius (network image)");
  t.choice("superpoint_subpixel", SV_FIELD(subpixel),
           std::vector<std::pair<std::string, std::string>>{
               {"none", "none"}, {"quadratic", "quadratic"}, {"corner", "corner"}},
           "sub-pixel keypoint refinement");
  t.number("superpoint_subpixel_window", SV_FIELD(subpixel_window), Bounds::closed(3, 15).oddOnly(), "px",
           "window of the sub-pixel refinement (network image)");
  t.number("lightglue_depth_confidence", SV_FIELD(depth_confidence), Bounds{-INFINITY, 1.0}, "",
           "LightGlue's adaptive depth (<= 0: off)");
  t.number("lightglue_width_confidence", SV_FIELD(width_confidence), Bounds{-INFINITY, 1.0}, "",
           "LightGlue's adaptive width (<= 0: off)");
  t.choice("learned_ransac_model", SV_FIELD(ransac_model),
           std::vector<std::pair<std::string, LearnedRansacModel>>{{"homography", LearnedRansacModel::kHomography},
                                                                   {"fundamental", LearnedRansacModel::kFundamental},
                                                                   {"none", LearnedRansacModel::kNone}},
           "two-view model of the matching enhancement's RANSAC");
  t.choice("learned_ransac_method", SV_FIELD(ransac_method),
           std::vector<std::pair<std::string, LearnedRansacMethod>>{{"ransac", LearnedRansacMethod::kRansac},
                                                                    {"magsac", LearnedRansacMethod::kMagsac}},
           "robust estimator of that RANSAC");
  t.number("recovery_frames", SV_FIELD(recovery_frames), Bounds::closed(0, 100), "",
           "frames a lost track is offered again for (0: no recovery)");
  t.flag("learned_stereo", SV_FIELD(stereo), "match left tracks to the right image (0: monocular tracker)");
  t.choice("learned_stereo_matcher", SV_FIELD(stereo_matcher),
           std::vector<std::pair<std::string, LearnedStereoMatcher>>{{"lightglue", LearnedStereoMatcher::kLightGlue},
                                                                     {"klt", LearnedStereoMatcher::kKlt}},
           "how right-image tracks are found");
  t.flag("learned_klt_refine", SV_FIELD(klt_refine), "refine LightGlue's matches by KLT");
  t.number("learned_klt_max_px", SV_FIELD(klt_max_px), Bounds::positiveAtMost(100.0), "px",
           "a KLT refinement landing farther from its keypoint drops the track");
  t.flag("learned_klt_continue", SV_FIELD(klt_continue), "follow tracks LightGlue missed by KLT");
  t.choice("learned_temporal_matcher", SV_FIELD(temporal_matcher),
           std::vector<std::pair<std::string, LearnedTemporalMatcher>>{
               {"lightglue", LearnedTemporalMatcher::kLightGlue}, {"klt", LearnedTemporalMatcher::kKlt}},
           "how tracks are carried from frame to frame");
  t.choice("nn_precision", SV_FIELD(precision),
           std::vector<std::pair<std::string, std::string>>{{"fp32", "fp32"}, {"bf16", "bf16"}},
           "convolution precision (bf16 pays only with AVX512-BF16)");
  t.text("xfeat_weight_path", SV_FIELD(xfeat_weight_path), "the xfeat front end's XFeat weights", true);
  t.text("lighterglue_weight_path", SV_FIELD(lighterglue_weight_path), "the xfeat front end's LighterGlue weights",
         true);
  return t;
}

}  // namespace

void LearnedTrackerConfig::validate(const std::string& source) const {
  learnedTrackerOptionTable().check(*this, source);
  if (min_keypoints > 0 && keypoint_threshold_min > keypoint_threshold)
    throw ConfigError(source, "superpoint_keypoint_threshold_min",
                      fmt::format("must not exceed superpoint_keypoint_threshold ({:g}), found {:g}",
                                  keypoint_threshold, keypoint_threshold_min));
}

const OptionTable<LearnedTrackerConfig>& learnedTrackerOptionTable() {
  static const OptionTable<LearnedTrackerConfig> table = makeTable();
  return table;
}

LearnedTrackerConfig readLearnedTrackerConfig(const YamlFile& yaml, const LearnedTrackerConfig& defaults) {
  LearnedTrackerConfig c = defaults;
  learnedTrackerOptionTable().read(yaml, c);
  c.validate(yaml.path());
  return c;
}

}  // namespace supervins
