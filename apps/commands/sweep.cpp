// `supervins sweep`: the per-environment tuning of the SuperVINS paper. Runs the odometry once
// per (mask radius, RANSAC threshold) setting on a dataset with ground truth, prints the ATE /
// failures / Hz table and the best setting, and optionally writes it as JSON.
// The logic is src/supervins/pipeline/parameter_sweep.h; this file is the command line.

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <opencv2/core.hpp>

#include "commands/commands.h"
#include "commands/dataset_config.h"
#include "commands/dataset_source_options.h"
#include "commands/option_checks.h"
#include "supervins/common/error.h"
#include "supervins/config/vins_config.h"
#include "supervins/io/atomic_file.h"
#include "supervins/io/euroc_dataset.h"
#include "supervins/io/trajectory_io.h"
#include "supervins/pipeline/parameter_sweep.h"
#include "supervins/pipeline/tracker_factory.h"

namespace supervins::app {

namespace {

struct SweepArguments {
  DatasetSourceArguments source;
  std::string config;
  std::string ground_truth;
  std::string frontend = "superpoint";
  std::string radii = "10,20,30";
  std::string thresholds = "1,2,3";
  std::string threshold_key = "auto";
  std::string alignment = "posyaw";
  bool mono = false;
  bool stereo = false;
  bool deterministic = false;
  std::size_t max_frames = 0;
  std::string json;
};

/// A CLI11 check that the option's value is a list parseSweepValues accepts (so that a bad list
/// is a wrong command line, exit 2, with the message naming the option).
CLI::Validator numberList(const std::string& option) {
  return CLI::Validator(
      [option](std::string& value) {
        try {
          parseSweepValues(value, option);
        } catch (const std::invalid_argument& e) {
          return std::string(e.what());
        }
        return std::string();
      },
      "LIST", "comma-separated numbers");
}

void runSweep(const SweepArguments& args) {
  EurocDatasetOptions dataset_options;
  if (!args.ground_truth.empty()) dataset_options.ground_truth_file = args.ground_truth;
  const std::unique_ptr<DatasetSource> source =
      openDatasetSource(args.source, args.config, args.mono, args.stereo, dataset_options);
  const DatasetSource& dataset = *source;
  if (!dataset.groundTruth() || dataset.groundTruth()->empty())
    throw InputError(dataset.name(), 0,
                     args.source.isBag()
                         ? "no ground truth (the bag has no ground-truth topic); give --gt FILE or --gt-topic"
                         : "no ground truth (mav0/state_groundtruth_estimate0/data.csv is absent or empty); give "
                           "--gt FILE");
  Trajectory ground_truth;
  ground_truth.reserve(dataset.groundTruth()->size());
  for (const GroundTruthState& s : *dataset.groundTruth()) ground_truth.push_back(s.pose);

  const VinsConfig config = readDatasetVinsConfig(dataset, args.config, args.mono, args.stereo);

  SweepGrid grid;
  grid.radii = parseSweepValues(args.radii, "--radii");
  grid.thresholds = parseSweepValues(args.thresholds, "--thresholds");
  grid.threshold_key = parseSweepThresholdKey(args.threshold_key, args.frontend);

  SweepOptions options;
  options.pipeline.frontend = args.frontend;
  options.pipeline.deterministic = args.deterministic;
  options.pipeline.max_frames = args.max_frames;
  options.pipeline.progress_interval_s = 0.0;  // one line per setting instead
  options.evaluation.alignment = eval::parseAlignmentKind(args.alignment);
  if (args.deterministic) cv::setNumThreads(1);
  options.on_row = [&grid](const SweepRow& row, std::size_t index, std::size_t total) {
    spdlog::info("sweep {}/{}: min_dist {:g}, {} {:g}: ATE {} m, {} failures, {:.1f} Hz{}", index + 1, total,
                 row.radius, toString(grid.threshold_key), row.threshold,
                 row.ate_m ? fmt::format("{:.5f}", *row.ate_m) : std::string("-"), row.failures, row.processed_hz,
                 row.note.empty() ? "" : " (" + row.note + ")");
  };

  spdlog::info("sweep: {} ({} frames{}), {} + IMU, {} front end, {} x {} settings of min_dist x {}", dataset.name(),
               dataset.frames().size(), args.max_frames > 0 ? fmt::format(", first {}", args.max_frames) : "",
               config.estimator.num_cameras == 2 ? "stereo" : "mono", args.frontend, grid.radii.size(),
               grid.thresholds.size(), toString(grid.threshold_key));
  const SweepResult result = runParameterSweep(dataset, config, ground_truth, grid, options);
  fmt::print("{}", formatSweepTable(result));
  if (!args.json.empty()) {
    writeFileAtomically(args.json, [&](std::ostream& os) { os << sweepResultToJson(result).dump(2) << "\n"; });
    fmt::print("wrote {}\n", args.json);
  }
}

}  // namespace

void registerSweepCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "sweep", "Per-environment tuning: ATE/Hz of every mask radius x RANSAC threshold setting, and the best one");
  auto args = std::make_shared<SweepArguments>();
  addDatasetSourceOptions(*cmd, args->source, "Dataset folder holding mav0/ (with ground truth; or --bag)");
  cmd->add_option("--config", args->config, "VINS-Fusion / SuperVINS config file (see config/)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--gt", args->ground_truth,
                  "Ground truth (EuRoC CSV or TUM) instead of mav0/state_groundtruth_estimate0/data.csv")
      ->check(CLI::ExistingFile);
  cmd->add_option("--frontend", args->frontend, "Front end")
      ->check(CLI::IsMember(featureTrackerNames()))
      ->capture_default_str();
  cmd->add_option("--radii", args->radii, "Mask radii to try: min_dist values [px]")
      ->check(numberList("--radii"))
      ->capture_default_str();
  cmd->add_option("--thresholds", args->thresholds, "RANSAC thresholds to try [px of the virtual 460 px focal length]")
      ->check(numberList("--thresholds"))
      ->capture_default_str();
  cmd->add_option("--threshold-key", args->threshold_key,
                  "Config key the thresholds set: auto (F_threshold for klt, ransacReprojThreshold otherwise), "
                  "ransacReprojThreshold or F_threshold")
      ->check(CLI::IsMember({"auto", "ransacReprojThreshold", "F_threshold"}))
      ->capture_default_str();
  cmd->add_option("--align", args->alignment, "Alignment before ATE: posyaw (4-DoF, right for VIO), se3, sim3, none")
      ->check(CLI::IsMember({"se3", "sim3", "posyaw", "none"}))
      ->capture_default_str();
  auto* mono = cmd->add_flag("--mono", args->mono, "Use cam0 only (overrides num_of_cam)");
  auto* stereo = cmd->add_flag("--stereo", args->stereo, "Use cam0 and cam1 (overrides num_of_cam)");
  mono->excludes(stereo);
  cmd->add_flag("--deterministic", args->deterministic,
                "One thread, stages in order: every setting reproducible (Hz then is single-threaded)");
  cmd->add_option("--max-frames", args->max_frames, "Stop each run after this many camera frames (0 = all)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--json", args->json, "Also write the table and the best setting as JSON")
      ->check(writableOutputFile());
  cmd->callback([args] {
    requireDatasetSource(args->source);
    runSweep(*args);
  });
}

}  // namespace supervins::app
