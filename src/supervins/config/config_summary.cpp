#include "supervins/config/config_summary.h"

#include <fmt/format.h>

namespace supervins {

namespace {

std::string flag(bool on) {
  return on ? "1" : "0";
}

std::string matrixRows(const Eigen::Isometry3d& T) {
  const Eigen::Matrix4d m = T.matrix();
  std::string out;
  for (int r = 0; r < 3; ++r)
    out += fmt::format("{}[{:.6f}, {:.6f}, {:.6f}, {:.6f}]", r == 0 ? "" : " ", m(r, 0), m(r, 1), m(r, 2), m(r, 3));
  return out;
}

const char* extrinsicMode(ExtrinsicMode mode) {
  switch (mode) {
    case ExtrinsicMode::kFixed:
      return "0 (fixed)";
    case ExtrinsicMode::kRefine:
      return "1 (refined online)";
    case ExtrinsicMode::kCalibrate:
      return "2 (calibrated from scratch)";
  }
  return "?";
}

}  // namespace

std::vector<ConfigValue> effectiveConfigValues(const VinsConfig& c, const std::string& frontend) {
  std::vector<ConfigValue> v;
  const auto add = [&v](std::string group, std::string key, std::string value) {
    v.push_back({std::move(key), std::move(value), std::move(group)});
  };
  const EstimatorConfig& e = c.estimator;
  const FrontendConfig& f = c.frontend;
  add("sensors", "imu", flag(e.use_imu));
  add("sensors", "num_of_cam", std::to_string(e.num_cameras));
  add("sensors", "freq", fmt::format("{} Hz{}", c.freq, c.freq <= 0.0 ? " (every frame)" : ""));
  add("sensors", "acc_n, gyr_n, acc_w, gyr_w",
      fmt::format("{:g}, {:g}, {:g}, {:g}", e.imu_noise.acc_n, e.imu_noise.gyr_n, e.imu_noise.acc_w,
                  e.imu_noise.gyr_w));
  add("sensors", "g_norm", fmt::format("{:g}", e.g_norm));
  for (std::size_t i = 0; i < c.cameras.size(); ++i) {
    const CameraCalibration& cam = c.cameras[i];
    std::string distortion;
    for (const double d : cam.distortion) distortion += fmt::format("{}{:g}", distortion.empty() ? "" : ", ", d);
    add("calibration", fmt::format("cam{}", i),
        fmt::format("{} {}x{}, fu fv cu cv [{:g}, {:g}, {:g}, {:g}], {} [{}]", cam.camera_model, cam.width, cam.height,
                    cam.intrinsics[0], cam.intrinsics[1], cam.intrinsics[2], cam.intrinsics[3], cam.distortion_model,
                    distortion));
    add("calibration", fmt::format("body_T_cam{}", i), matrixRows(e.T_body_cam[i]));
  }

  add("front end", "max_cnt", std::to_string(f.max_cnt));
  add("front end", "min_dist", fmt::format("{:g} px", f.min_dist));
  add("front end", "equalize", flag(f.equalize));
  add("front end", "stereo_epipolar_threshold", fmt::format("{:g} px", f.stereo_epipolar_threshold_px));
  add("front end", "klt_anchor_refine", flag(f.klt_anchor_refine));
  if (f.klt_anchor_refine)
    add("front end", "klt_anchor_window, klt_anchor_min_correlation, klt_anchor_max_shift",
        fmt::format("{} px, {:g}, {:g} px", f.klt_anchor_window, f.klt_anchor_min_correlation,
                    f.klt_anchor_max_shift_px));
  if (frontend == "klt") {
    add("front end", "F_threshold", fmt::format("{:g} px", f.f_threshold));
    add("front end", "flow_back", flag(f.flow_back));
    add("front end", "klt_window, klt_levels", fmt::format("{}, {}", f.klt_window, f.klt_levels));
    add("front end", "flow_back_max_error", fmt::format("{:g} px", f.flow_back_max_error_px));
    add("front end", "shi_tomasi_quality", fmt::format("{:g}", f.shi_tomasi_quality));
  } else {
    const LearnedTrackerConfig& l = f.learned;
    const bool xfeat = frontend == "xfeat";
    add("learned front end", xfeat ? "xfeat_weight_path" : "extractor_weight_path",
        xfeat ? l.xfeat_weight_path : f.extractor_weight_path);
    add("learned front end", xfeat ? "lighterglue_weight_path" : "matcher_weight_path",
        xfeat ? l.lighterglue_weight_path : f.matcher_weight_path);
    add("learned front end", "matche_score_threshold", fmt::format("{:g}", f.match_score_threshold));
    add("learned front end", "ransacReprojThreshold", fmt::format("{:g} px", f.ransac_reproj_threshold));
    add("learned front end", "learned_long_side", fmt::format("{} px", l.long_side));
    add("learned front end", "learned_max_keypoints", std::to_string(l.max_keypoints));
    add("learned front end", "superpoint_keypoint_threshold, superpoint_nms_radius",
        fmt::format("{:g}, {}", l.keypoint_threshold, l.nms_radius));
    if (!xfeat)
      add("learned front end", "superpoint_min_keypoints, superpoint_keypoint_threshold_min",
          l.min_keypoints > 0 ? fmt::format("{}, {:g}", l.min_keypoints, l.keypoint_threshold_min) : "0 (off)");
    add("learned front end", "superpoint_subpixel", fmt::format("{} (window {})", l.subpixel, l.subpixel_window));
    add("learned front end", "learned_ransac_model",
        l.ransac_model == LearnedRansacModel::kHomography    ? "homography"
        : l.ransac_model == LearnedRansacModel::kFundamental ? "fundamental"
                                                             : "none");
    add("learned front end", "learned_ransac_method",
        l.ransac_method == LearnedRansacMethod::kMagsac ? "magsac" : "ransac");
    add("learned front end", "recovery_frames", std::to_string(l.recovery_frames));
    add("learned front end", "learned_stereo", flag(l.stereo));
    add("learned front end", "learned_stereo_matcher",
        l.stereo_matcher == LearnedStereoMatcher::kKlt ? "klt" : "lightglue");
    add("learned front end", "learned_klt_refine, learned_klt_max_px",
        fmt::format("{}, {:g} px", flag(l.klt_refine), l.klt_max_px));
    add("learned front end", "learned_klt_continue", flag(l.klt_continue));
    add("learned front end", "learned_temporal_matcher",
        frontend == "hybrid" ? "klt (set by --frontend hybrid)"
                             : (l.temporal_matcher == LearnedTemporalMatcher::kKlt ? "klt" : "lightglue"));
    add("learned front end", "nn_precision", l.precision);
  }

  add("estimator", "window_size", std::to_string(e.window_size));
  add("estimator", "keyframe_parallax", fmt::format("{:g} px", e.keyframe_parallax));
  add("estimator", "max_solver_time", fmt::format("{:g} s", e.max_solver_time));
  add("estimator", "max_num_iterations", std::to_string(e.max_num_iterations));
  add("estimator", "solver_threads", std::to_string(e.solver_threads));
  add("estimator", "first_estimate_jacobians", flag(e.first_estimate_jacobians));
  add("estimator", "estimate_extrinsic", extrinsicMode(e.estimate_extrinsic));
  add("estimator", "estimate_td, td", fmt::format("{}, {:g} s", flag(e.estimate_td), e.td));
  return v;
}

}  // namespace supervins
