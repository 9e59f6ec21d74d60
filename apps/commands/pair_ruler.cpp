// `supervins pair-ruler --dataset D --config C --frontend F --json OUT [--gaps 1,2,5,10,20]
// [--stride S]`: the frame-pair ruler on real images with ground truth (issue 15; docs/benchmarks.md,
// "Real MH_05 images").
//
// Protocol: for every gap g and every start frame i = 0, S, 2S, ... with i + g in the sequence, a
// fresh tracker (makeFeatureTracker, the config's front-end settings, monocular, as `supervins
// run --mono` builds it) is fed frame i and then frame i + g as two consecutive frames, the images
// decoded as the pipeline decodes them. Its correspondences are the features of frame i + g whose
// id it also output in frame i (their undistorted normalised-plane positions, as the estimator
// gets them). Per pair: survival = correspondences / features of frame i; the essential matrix
// (RANSAC, 1 px) and recoverPose against the ground truth (body poses interpolated at the image
// stamps, composed with cam0's T_BS): rotation error and translation-direction error; precision =
// share of correspondences within 1 px of both ground-truth epipolar lines. Per gap: medians over
// the start frames. A folder without imu0/ is fine (the ruler needs no IMU).

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <unordered_map>

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include "commands/commands.h"
#include "commands/dataset_config.h"
#include "commands/option_checks.h"
#include "supervins/camera/camera_factory.h"
#include "supervins/common/error.h"
#include "supervins/eval/two_view_ruler.h"
#include "supervins/io/atomic_file.h"
#include "supervins/io/euroc_dataset.h"
#include "supervins/pipeline/tracker_factory.h"

namespace supervins::app {

namespace {

struct RulerArguments {
  std::string dataset;
  std::string config;
  std::string frontend = "klt";
  std::string json;
  std::vector<int> gaps = {1, 2, 5, 10, 20};
  int stride = 5;
  eval::TwoViewOptions two_view;
};

double median(std::vector<double> values) {
  values.erase(std::remove_if(values.begin(), values.end(), [](double v) { return std::isnan(v); }), values.end());
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  const std::size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid), values.end());
  const double upper = values[mid];
  if (values.size() % 2 == 1) return upper;
  return 0.5 * (upper + *std::max_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid)));
}

nlohmann::json number(double v) {
  return std::isnan(v) ? nlohmann::json() : nlohmann::json(v);
}

void runRuler(const RulerArguments& args) {
  const auto started = std::chrono::steady_clock::now();
  EurocDatasetOptions dataset_options;
  dataset_options.use_cam1 = false;
  dataset_options.require_imu = false;
  const EurocDataset dataset(args.dataset, dataset_options);
  if (!dataset.groundTruth())
    throw InputError((dataset.root() / "state_groundtruth_estimate0" / "data.csv").string(), 0,
                     "missing: the ruler needs the ground truth");
  Trajectory ground_truth;
  for (const auto& s : *dataset.groundTruth()) ground_truth.push_back(s.pose);

  const VinsConfig config = readDatasetVinsConfig(dataset, args.config, true, false);
  TrackerCameras cameras;
  cameras.cam0 = camera::makeCameraModel(config.cameras[0]);
  const CameraCalibration& calibration = config.cameras[0];
  const double focal_px = 0.5 * (calibration.intrinsics[0] + calibration.intrinsics[1]);
  const Eigen::Isometry3d T_B_C = dataset.cam0().T_B_S;

  const auto& refs = dataset.frames();
  std::vector<StereoImages> frames(refs.size());
  std::vector<Eigen::Isometry3d> T_world_cam(refs.size());
  for (std::size_t i = 0; i < refs.size(); ++i) {
    frames[i].t = refs[i].t;
    frames[i].left = dataset.loadImage(refs[i].left, calibration);
    const auto T_wb = eval::interpolatePose(ground_truth, refs[i].t);
    if (!T_wb)
      throw InputError((dataset.root() / "state_groundtruth_estimate0" / "data.csv").string(), 0,
                       fmt::format("the ground truth does not cover image {} (t = {} s)", refs[i].left.string(),
                                   formatSeconds(refs[i].t)));
    T_world_cam[i] = *T_wb * T_B_C;
  }

  nlohmann::json out;
  out["frontend"] = args.frontend;
  out["config"] = args.config;
  out["dataset"] = dataset.root().string();
  out["frames"] = refs.size();
  out["stride"] = args.stride;
  out["ransac_threshold_px"] = args.two_view.ransac_threshold_px;
  out["correct_px"] = args.two_view.correct_px;
  out["min_baseline_m"] = args.two_view.min_baseline_m;
  out["protocol"] =
      "per pair a fresh tracker, fed frame i then frame i+gap as consecutive frames; correspondences = ids output in "
      "both; start frames i = 0, stride, 2 stride, ...";
  nlohmann::json gaps = nlohmann::json::array();
  nlohmann::json pairs = nlohmann::json::array();
  double tracker_ms = 0.0;
  std::size_t tracked_frames = 0;
  fmt::print("pair-ruler: {} on {} ({} frames), start frames every {}\n", args.frontend, dataset.root().string(),
             refs.size(), args.stride);
  fmt::print("{:>4} {:>6} {:>14} {:>14} {:>9} {:>10} {:>8} {:>9}\n", "gap", "pairs", "rot.err.deg", "transl.err.deg",
             "survival", "precision", "matches", "failures");
  for (const int gap : args.gaps) {
    std::vector<double> rotation, translation, survival, precision, matches, features, baseline;
    int failures = 0;
    for (std::size_t i = 0; i + static_cast<std::size_t>(gap) < refs.size();
         i += static_cast<std::size_t>(args.stride)) {
      const std::size_t j = i + static_cast<std::size_t>(gap);
      const auto tracker = makeFeatureTracker(args.frontend, config.frontend, cameras);
      const auto t0 = std::chrono::steady_clock::now();
      const FeatureFrame a = tracker->track(frames[i]);
      const FeatureFrame b = tracker->track(frames[j]);
      tracker_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      tracked_frames += 2;

      std::unordered_map<FeatureId, Eigen::Vector2d> in_a;
      for (const auto& o : a.observations)
        if (o.camera == 0) in_a.emplace(o.id, o.xy);
      std::vector<Eigen::Vector2d> x0, x1;
      for (const auto& o : b.observations) {
        if (o.camera != 0) continue;
        const auto it = in_a.find(o.id);
        if (it == in_a.end()) continue;
        x0.push_back(it->second);
        x1.push_back(o.xy);
      }
      const Eigen::Isometry3d T_B_A = T_world_cam[j].inverse() * T_world_cam[i];
      const eval::TwoViewScore s = eval::scoreTwoView(x0, x1, T_B_A, focal_px, args.two_view);
      const double surv = in_a.empty() ? 0.0 : static_cast<double>(x0.size()) / static_cast<double>(in_a.size());
      rotation.push_back(s.rotation_error_deg);
      translation.push_back(s.translation_error_deg);
      survival.push_back(surv);
      precision.push_back(s.precision);
      matches.push_back(static_cast<double>(x0.size()));
      features.push_back(static_cast<double>(in_a.size()));
      baseline.push_back(s.baseline_m);
      if (!s.pose_found) ++failures;
      pairs.push_back({{"gap", gap},
                       {"frame_a", i},
                       {"frame_b", j},
                       {"features_a", in_a.size()},
                       {"correspondences", x0.size()},
                       {"survival", surv},
                       {"correct", s.correct},
                       {"precision", number(s.precision)},
                       {"ransac_inliers", s.ransac_inliers},
                       {"pose_found", s.pose_found},
                       {"rotation_error_deg", s.rotation_error_deg},
                       {"translation_error_deg", number(translation.back())},
                       {"baseline_m", s.baseline_m},
                       {"true_rotation_deg", s.true_rotation_deg}});
    }
    const std::size_t with_translation = static_cast<std::size_t>(
        std::count_if(translation.begin(), translation.end(), [](double v) { return !std::isnan(v); }));
    gaps.push_back({{"gap", gap},
                    {"pairs", rotation.size()},
                    {"median_rotation_error_deg", number(median(rotation))},
                    {"median_translation_error_deg", number(median(translation))},
                    {"translation_pairs", with_translation},
                    {"median_survival", number(median(survival))},
                    {"median_precision", number(median(precision))},
                    {"median_correspondences", number(median(matches))},
                    {"median_features_a", number(median(features))},
                    {"median_baseline_m", number(median(baseline))},
                    {"pose_failures", failures}});
    fmt::print("{:>4} {:>6} {:>14.3f} {:>14.3f} {:>9.3f} {:>10.3f} {:>8.0f} {:>9}\n", gap, rotation.size(),
               median(rotation), median(translation), median(survival), median(precision), median(matches), failures);
  }
  out["gaps"] = gaps;
  out["pairs"] = pairs;
  out["tracker_ms_per_frame"] = tracked_frames > 0 ? tracker_ms / static_cast<double>(tracked_frames) : 0.0;
  out["wall_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  if (!args.json.empty()) {
    writeFileAtomically(args.json, [&](std::ostream& os) { os << out.dump(2) << "\n"; });
    fmt::print("wrote {}\n", args.json);
  }
}

}  // namespace

void registerPairRulerCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "pair-ruler",
      "Frame-pair ruler on real images with ground truth: relative-pose errors, track survival and epipolar precision "
      "of a front end's correspondences at chosen frame gaps");
  auto args = std::make_shared<RulerArguments>();
  cmd->add_option("--dataset", args->dataset, "Dataset folder holding mav0/ (cam0 + ground truth; imu0 not needed)")
      ->required()
      ->check(CLI::ExistingPath);
  cmd->add_option("--config", args->config, "The front end's VINS-Fusion / SuperVINS config (see config/)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--frontend", args->frontend, "Front end")
      ->check(CLI::IsMember(featureTrackerNames()))
      ->capture_default_str();
  cmd->add_option("--json", args->json, "Write the per-gap medians and every pair as JSON")
      ->check(writableOutputFile());
  cmd->add_option("--gaps", args->gaps, "Frame gaps")
      ->delimiter(',')
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--stride", args->stride, "Start frames every this many frames")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--ransac-px", args->two_view.ransac_threshold_px, "Essential-matrix RANSAC threshold [px]")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--correct-px", args->two_view.correct_px,
                  "A correspondence is correct within this of both ground-truth epipolar lines [px]")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--min-baseline", args->two_view.min_baseline_m,
                  "Translation-direction error only for pairs with at least this baseline [m]")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->callback([args] { runRuler(*args); });
}

}  // namespace supervins::app
