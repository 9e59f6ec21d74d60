#include "supervins/frontend/learned_tracker_config.h"

#include <cstddef>
#include <utility>

#include <fmt/format.h>

#include "supervins/common/error.h"
#include "supervins/common/yaml_file.h"
#include "supervins/io/camera_calibration_check.h"

namespace supervins {

namespace {

std::filesystem::path resolved(const std::filesystem::path& dir, const std::string& value) {
  const std::filesystem::path p(value);
  return p.is_absolute() ? p : dir / p;
}

bool readSwitch(const YamlFile& yaml, const std::string& key, bool fallback) {
  if (!yaml.has(key)) return fallback;
  const std::string text = yaml.getString(key);
  if (text == "1" || text == "true" || text == "True") return true;
  if (text == "0" || text == "false" || text == "False") return false;
  yaml.fail(key, fmt::format("expected 0 or 1, found '{}'", text));
}

// A key whose value names one of `choices` ("a", "b" or "c"); `fallback` when the key is absent.
template <typename Enum, std::size_t N>
Enum readChoice(const YamlFile& yaml, const std::string& key, const std::pair<const char*, Enum> (&choices)[N],
                Enum fallback) {
  if (!yaml.has(key)) return fallback;
  const std::string value = yaml.getString(key);
  std::string names;
  for (std::size_t i = 0; i < N; ++i) {
    if (value == choices[i].first) return choices[i].second;
    names += fmt::format("{}{}", i == 0 ? "" : (i + 1 == N ? " or " : ", "), choices[i].first);
  }
  yaml.fail(key, fmt::format("must be {}, found '{}'", names, value));
}

}  // namespace

void LearnedTrackerConfig::validate(const std::string& source) const {
  auto fail = [&source](const char* key, const std::string& what) { throw ConfigError(source, key, what); };
  // Below 64 px the 8x8-cell networks see fewer than 8 cells across.
  if (long_side != 0 && (long_side < 64 || long_side > kMaxImageSide))
    fail("learned_long_side",
         fmt::format("must be 0 (full size) or within [64, {}] px, found {}", kMaxImageSide, long_side));
  // LightGlue's attention is quadratic in the keypoints: 20000 per image is ~2500x the work of
  // the default 400.
  if (max_keypoints < 8 || max_keypoints > 20000)
    fail("learned_max_keypoints", fmt::format("must be within [8, 20000], found {}", max_keypoints));
  if (!(keypoint_threshold >= 0.0 && keypoint_threshold < 1.0))
    fail("superpoint_keypoint_threshold", fmt::format("must be in [0, 1), found {}", keypoint_threshold));
  if (nms_radius < 0 || nms_radius > 32)
    fail("superpoint_nms_radius", fmt::format("must be in [0, 32], found {}", nms_radius));
  if (subpixel != "none" && subpixel != "quadratic" && subpixel != "corner")
    fail("superpoint_subpixel", fmt::format("must be none, quadratic or corner, found '{}'", subpixel));
  if (subpixel_window < 3 || subpixel_window > 15 || subpixel_window % 2 == 0)
    fail("superpoint_subpixel_window", fmt::format("must be odd and in [3, 15], found {}", subpixel_window));
  if (!(depth_confidence <= 1.0))
    fail("lightglue_depth_confidence", fmt::format("must be at most 1, found {}", depth_confidence));
  if (!(width_confidence <= 1.0))
    fail("lightglue_width_confidence", fmt::format("must be at most 1, found {}", width_confidence));
  if (recovery_frames < 0 || recovery_frames > 100)
    fail("recovery_frames", fmt::format("must be in [0, 100], found {}", recovery_frames));
  if (!(klt_max_px > 0.0 && klt_max_px <= 100.0))
    fail("learned_klt_max_px", fmt::format("must be within (0, 100] px, found {}", klt_max_px));
  if (precision != "fp32" && precision != "bf16")
    fail("nn_precision", fmt::format("must be fp32 or bf16, found '{}'", precision));
}

const std::set<std::string>& learnedTrackerConfigKeys() {
  static const std::set<std::string> keys = {"learned_long_side",
                                             "learned_max_keypoints",
                                             "superpoint_keypoint_threshold",
                                             "superpoint_nms_radius",
                                             "superpoint_subpixel",
                                             "superpoint_subpixel_window",
                                             "learned_ransac_method",
                                             "lightglue_depth_confidence",
                                             "lightglue_width_confidence",
                                             "learned_ransac_model",
                                             "recovery_frames",
                                             "learned_stereo",
                                             "learned_stereo_matcher",
                                             "nn_precision",
                                             "xfeat_weight_path",
                                             "lighterglue_weight_path",
                                             "learned_klt_refine",
                                             "learned_klt_max_px",
                                             "learned_klt_continue",
                                             "learned_temporal_matcher"};
  return keys;
}

LearnedTrackerConfig readLearnedTrackerConfig(const YamlFile& yaml, const std::filesystem::path& dir,
                                              const LearnedTrackerConfig& defaults) {
  LearnedTrackerConfig c = defaults;
  c.long_side = yaml.getInt("learned_long_side", c.long_side);
  c.max_keypoints = yaml.getInt("learned_max_keypoints", c.max_keypoints);
  c.keypoint_threshold = yaml.getDouble("superpoint_keypoint_threshold", c.keypoint_threshold);
  c.nms_radius = yaml.getInt("superpoint_nms_radius", c.nms_radius);
  c.subpixel = yaml.getString("superpoint_subpixel", c.subpixel);
  c.subpixel_window = yaml.getInt("superpoint_subpixel_window", c.subpixel_window);
  c.depth_confidence = yaml.getDouble("lightglue_depth_confidence", c.depth_confidence);
  c.width_confidence = yaml.getDouble("lightglue_width_confidence", c.width_confidence);
  constexpr std::pair<const char*, LearnedRansacModel> kRansacModels[] = {
      {"homography", LearnedRansacModel::kHomography},
      {"fundamental", LearnedRansacModel::kFundamental},
      {"none", LearnedRansacModel::kNone}};
  c.ransac_model = readChoice(yaml, "learned_ransac_model", kRansacModels, c.ransac_model);
  constexpr std::pair<const char*, LearnedRansacMethod> kRansacMethods[] = {{"ransac", LearnedRansacMethod::kRansac},
                                                                            {"magsac", LearnedRansacMethod::kMagsac}};
  c.ransac_method = readChoice(yaml, "learned_ransac_method", kRansacMethods, c.ransac_method);
  c.recovery_frames = yaml.getInt("recovery_frames", c.recovery_frames);
  c.stereo = readSwitch(yaml, "learned_stereo", c.stereo);
  constexpr std::pair<const char*, LearnedStereoMatcher> kStereoMatchers[] = {
      {"lightglue", LearnedStereoMatcher::kLightGlue}, {"klt", LearnedStereoMatcher::kKlt}};
  c.stereo_matcher = readChoice(yaml, "learned_stereo_matcher", kStereoMatchers, c.stereo_matcher);
  c.klt_refine = readSwitch(yaml, "learned_klt_refine", c.klt_refine);
  c.klt_max_px = yaml.getDouble("learned_klt_max_px", c.klt_max_px);
  c.klt_continue = readSwitch(yaml, "learned_klt_continue", c.klt_continue);
  constexpr std::pair<const char*, LearnedTemporalMatcher> kTemporalMatchers[] = {
      {"lightglue", LearnedTemporalMatcher::kLightGlue}, {"klt", LearnedTemporalMatcher::kKlt}};
  c.temporal_matcher = readChoice(yaml, "learned_temporal_matcher", kTemporalMatchers, c.temporal_matcher);
  c.precision = yaml.getString("nn_precision", c.precision);
  if (yaml.has("xfeat_weight_path")) c.xfeat_weight_path = resolved(dir, yaml.getString("xfeat_weight_path")).string();
  if (yaml.has("lighterglue_weight_path"))
    c.lighterglue_weight_path = resolved(dir, yaml.getString("lighterglue_weight_path")).string();
  c.validate(yaml.path());
  return c;
}

}  // namespace supervins
