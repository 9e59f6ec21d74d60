// `supervins run`: visual-inertial odometry on an EuRoC/ASL dataset folder (or a ROS 1 bag) with a
// VINS-Fusion / SuperVINS config, writing the body (IMU) trajectory in TUM format for `supervins eval`.

#include <filesystem>

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <opencv2/core.hpp>

#include "commands/commands.h"
#include "commands/dataset_config.h"
#include "commands/dataset_source_options.h"
#include "commands/option_checks.h"
#include "commands/run_loop.h"
#include "commands/run_report_page.h"
#include "supervins/config/vins_config.h"
#include "supervins/io/atomic_file.h"
#include "supervins/io/euroc_dataset.h"
#include "supervins/io/pose_status.h"
#include "supervins/io/trajectory_io.h"
#include "supervins/pipeline/run_report.h"
#include "supervins/pipeline/tracker_factory.h"
#include "supervins/pipeline/truth_tracks.h"
#include "supervins/pipeline/vio_pipeline.h"

namespace supervins::app {

namespace {

struct RunArguments {
  DatasetSourceArguments source;
  std::string config;
  std::string out;
  std::string frontend = "klt";
  bool mono = false;
  bool stereo = false;
  bool deterministic = false;
  bool print_config = false;
  std::string stats;
  std::string states;
  std::size_t max_frames = 0;
  double progress_s = 2.0;
  double max_lost_share = 0.1;
  double truth_tracks_px = -1.0;  ///< < 0: off
  std::uint32_t truth_tracks_seed = 1;
  bool truth_tracks_control = false;
  LoopArguments loop;
  RunReportArguments report;
};

/// The poses the estimator stands behind (tracking); the dead-reckoned ones of a lost spell
/// are in the status file only.
Trajectory trackedPoses(const RunResult& result) {
  Trajectory out;
  out.reserve(result.trajectory.size());
  for (std::size_t i = 0; i < result.trajectory.size(); ++i) {
    if (result.trajectory_status[i] == EstimatorStatus::kTracking) out.push_back(result.trajectory[i]);
  }
  return out;
}

/// One CSV row per frame with a pose: the estimator's velocity and IMU biases, for bias and
/// drift plots against the ground truth (bench/plot_drift.py).
void writeStates(const std::string& path, const RunResult& result) {
  writeFileAtomically(path, [&](std::ostream& os) {
    os << "#t [s],status,keyframe,vx,vy,vz [m/s],bax,bay,baz [m/s^2],bgx,bgy,bgz [rad/s]\n";
    for (const FrameRecord& r : result.frames) {
      if (!r.has_pose) continue;
      os << fmt::format("{},{},{},{},{},{},{},{},{},{},{},{}\n", formatSeconds(r.t), toString(r.status),
                        r.keyframe ? 1 : 0, r.velocity[0], r.velocity[1], r.velocity[2], r.accel_bias[0], r.accel_bias[1],
                        r.accel_bias[2], r.gyro_bias[0], r.gyro_bias[1], r.gyro_bias[2]);
    }
  });
}

/// Why the run's result must not be trusted; empty when it can be.
std::string unreliability(const RunResult& result, double max_lost_share) {
  if (!result.initialised_t) return fmt::format("the estimator never initialised in {} frames", result.frames_tracked);
  if (result.final_status != EstimatorStatus::kTracking)
    return fmt::format("the run ended lost ({}): its last {:.2f} s are dead reckoning", toString(result.final_status),
                       result.lost_seconds);
  if (lostShare(result) > max_lost_share)
    return fmt::format("lost for {:.2f} s, {:.0f} % of the {:.2f} s since the first initialisation (more than "
                       "--max-lost-share {:.0f} %)",
                       result.lost_seconds, 100.0 * lostShare(result), result.seconds_since_initialised,
                       100.0 * max_lost_share);
  return {};
}

/// `--print-config`: every key in effect, as a config file would set it, with its source.
void printConfig(const RunArguments& args) {
  const std::unique_ptr<DatasetSource> source = openDatasetSource(args.source, args.config, args.mono, args.stereo);
  const VinsConfig config = readDatasetVinsConfig(*source, args.config, args.mono, args.stereo);
  fmt::print("%YAML:1.0\n# supervins run --print-config: the configuration in effect for {} on {}\n",
             args.config, source->name());
  fmt::print("# key: value  # source (file, default, dataset, --mono/--stereo); unit; bounds -- meaning\n");
  for (const auto& line : config.provenance) fmt::print("# {}\n", line);
  fmt::print("{}", formatOptionValues(effectiveVinsOptions(config)));
}

void runOdometry(const RunArguments& args) {
  checkLoopOutputs(args.loop);
  const std::unique_ptr<DatasetSource> source = openDatasetSource(args.source, args.config, args.mono, args.stereo);
  const DatasetSource& dataset = *source;
  // Its ground truth is read before the run (its path is checked as the command line is parsed).
  std::optional<RunReportPage> report;
  if (args.report.enabled()) report.emplace(args.report, dataset);

  const VinsConfig config = readDatasetVinsConfig(dataset, args.config, args.mono, args.stereo);

  PipelineOptions options;
  options.frontend = args.frontend;
  options.deterministic = args.deterministic;
  options.max_frames = args.max_frames;
  options.progress_interval_s = args.progress_s;
  options.track_snapshots = report.has_value();
  // Deterministic runs keep OpenCV to the calling thread as well: its parallel loops give the
  // same numbers, but one thread makes the run's timing comparable and free of scheduling.
  if (args.deterministic) cv::setNumThreads(1);
  if (args.truth_tracks_px >= 0.0) {
    // The folder the dataset reader resolved (mav0/ or the folder itself); a bag has no depth.
    const auto* folder = dynamic_cast<const EurocDataset*>(&dataset);
    if (folder == nullptr) throw InputError("--truth-tracks needs a simulated --dataset folder, not a bag");
    const std::filesystem::path mav0 = folder->root();
    TruthTrackOptions truth;
    truth.noise_px = args.truth_tracks_px;
    truth.seed = args.truth_tracks_seed;
    truth.replace_pixels = !args.truth_tracks_control;
    options.wrap_tracker = [mav0, truth](std::unique_ptr<FeatureTracker> inner, const TrackerCameras& cameras) {
      return std::make_unique<TruthTrackTracker>(std::move(inner), cameras, mav0, truth);
    };
    if (truth.replace_pixels)
      spdlog::info("run: --truth-tracks: the front end's pixels replaced by the true projections (+ {} px noise)",
                   truth.noise_px);
    else
      spdlog::info("run: --truth-tracks-control: the tracks --truth-tracks drops are dropped, the pixels kept");
  }
  std::unique_ptr<LoopStage> loop_stage;
  if (args.loop.enabled()) {
    loop_stage = makeLoopStage(dataset, config, args.loop, args.deterministic);
    options.on_estimator_update = [&loop_stage](const EstimatorUpdate& update) { loop_stage->observe(update); };
    options.frame_features = loop_stage->frameFeatures();
    // The same keypoint budget as the loop extractor's (--loop-features), from the front end's pass.
    options.frame_feature_keypoints = args.loop.extractor.max_features;
  }

  spdlog::info("run: {} ({} frames{}), {} + IMU, {} front end, {}", dataset.name(), dataset.frames().size(),
               args.max_frames > 0 ? fmt::format(", first {}", args.max_frames) : "",
               config.estimator.num_cameras == 2 ? "stereo" : "mono", args.frontend,
               args.deterministic ? "deterministic (one thread)" : "front end and estimator in two threads");
  const RunResult result = runVioPipeline(dataset, config, options);
  if (loop_stage) loop_stage->finish();
  fmt::print("{}", formatRunReport(result));

  if (!args.stats.empty()) {
    nlohmann::json stats = runResultToJson(result);
    if (loop_stage) stats["loop"] = loopStatsJson(*loop_stage);
    writeFileAtomically(args.stats, [&](std::ostream& os) { os << stats.dump(2) << "\n"; });
    fmt::print("wrote {}\n", args.stats);
  }
  if (!args.states.empty()) {
    writeStates(args.states, result);
    fmt::print("wrote {}\n", args.states);
  }
  const std::string verdict = unreliability(result, args.max_lost_share);
  const Trajectory tracked = trackedPoses(result);
  // Also when the run is unreliable or never initialised: the page shows why.
  if (report)
    report->write(result, tracked, dataset, config, args.deterministic, loop_stage.get(), args.loop, args.out);
  if (result.trajectory.empty()) throw UnreliableRun(verdict + "; no trajectory written");
  writeTum(args.out, tracked);
  const std::filesystem::path status_path = poseStatusPath(args.out);
  std::vector<PoseWithStatus> statuses(result.trajectory.size());
  for (std::size_t i = 0; i < statuses.size(); ++i)
    statuses[i] = {result.trajectory[i], result.trajectory_status[i] == EstimatorStatus::kTracking};
  writePoseStatus(status_path, statuses);
  fmt::print("wrote {} ({} tracked poses; {} with every pose's status)\n", args.out, tracked.size(),
             status_path.string());
  if (loop_stage) writeLoopOutputs(*loop_stage, result, tracked, args.loop);
  if (!verdict.empty()) throw UnreliableRun(verdict);
}

}  // namespace

void registerRunCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("run", "Visual-inertial odometry on an EuRoC/ASL dataset; writes a TUM trajectory");
  auto args = std::make_shared<RunArguments>();
  addDatasetSourceOptions(*cmd, args->source, "Dataset folder holding mav0/ (or --bag)");
  cmd->add_option("--config", args->config, "VINS-Fusion / SuperVINS config file (see config/)")
      ->required()
      ->check(CLI::ExistingFile);
  auto* out = cmd->add_option("--out", args->out, "Trajectory to write (TUM: t x y z qx qy qz qw, body = IMU frame)")
                   ->check(writableOutputFile());
  cmd->add_flag("--print-config", args->print_config,
                "Print every config key in effect (value, source: file or default, unit, bounds) and exit")
      ->excludes(out);
  cmd->add_option("--frontend", args->frontend, "Front end")
      ->check(CLI::IsMember(featureTrackerNames()))
      ->capture_default_str();
  auto* mono = cmd->add_flag("--mono", args->mono, "Use cam0 only (overrides num_of_cam)");
  auto* stereo = cmd->add_flag("--stereo", args->stereo, "Use cam0 and cam1 (overrides num_of_cam)");
  mono->excludes(stereo);
  cmd->add_flag("--deterministic", args->deterministic,
                "One thread, stages in order: the same trajectory on every run (tests)");
  cmd->add_option("--stats", args->stats, "Also write the run summary and per-stage timings as JSON")
      ->check(writableOutputFile());
  cmd->add_option("--states", args->states,
                  "Also write the estimator's velocity and IMU biases per frame as CSV (t, status, keyframe, v, "
                  "ba, bg)")
      ->check(writableOutputFile());
  cmd->add_option("--max-frames", args->max_frames, "Stop after this many camera frames (0 = all)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--progress", args->progress_s, "Seconds between progress lines (0 = none)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--max-lost-share", args->max_lost_share,
                  "Exit with code 3 when the run was lost (re-initialising) for more than this share of the time "
                  "since it first initialised; also when it ends lost or never initialises")
      ->check(numberWithin(0.0, 1.0))
      ->capture_default_str();
  auto* truth =
      cmd->add_option("--truth-tracks", args->truth_tracks_px,
                      "Diagnostic, for a sequence from `supervins sim --depth`: keep the front end's tracks but put "
                      "each observation at the true projection of the 3-D point the track's first observation saw, "
                      "plus white noise of this many px (docs/benchmarks.md, issue 21)")
          ->check(CLI::NonNegativeNumber);
  auto* truth_seed = cmd->add_option("--truth-tracks-seed", args->truth_tracks_seed, "Seed of --truth-tracks' noise")
                         ->capture_default_str();
  auto* truth_control =
      cmd->add_flag("--truth-tracks-control", args->truth_tracks_control,
                    "With --truth-tracks: drop and cut the same tracks but keep the front end's pixels (the control "
                    "run)");
  truth_seed->needs(truth);
  truth_control->needs(truth);
  addLoopOptions(*cmd, args->loop);
  addRunReportOptions(*cmd, args->report);
  cmd->callback([args] {
    if (!args->print_config && args->out.empty()) throw CLI::RequiredError("--out");
    requireDatasetSource(args->source);
    if (args->print_config) return printConfig(*args);
    runOdometry(*args);
  });
}

}  // namespace supervins::app
