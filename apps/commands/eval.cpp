// `supervins eval`: ATE and RPE of an estimated trajectory against ground truth, as a table,
// JSON and a self-contained HTML report.

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "commands/commands.h"
#include "commands/option_checks.h"
#include "supervins/eval/evaluation_json.h"
#include "supervins/common/error.h"
#include "supervins/eval/html_report.h"
#include "supervins/io/pose_status.h"
#include "supervins/io/trajectory_io.h"

namespace supervins::app {

namespace {

struct EvalArguments {
  std::string ground_truth;
  std::string estimate;
  std::string alignment = "posyaw";
  double max_dt_s = 0.02;
  double offset_s = 0.0;
  double rpe_delta = 1.0;
  std::string rpe_unit = "m";
  std::string rpe_pairs_from = "estimate";
  bool pair_by_index = false;
  std::string json;
  std::string report;
  bool include_lost = false;
};

/// The estimate, with the lost (dead-reckoned) poses of its status file when asked for.
Trajectory readEstimate(const EvalArguments& args) {
  if (!args.include_lost) return readTrajectory(args.estimate);
  const std::filesystem::path status = poseStatusPath(args.estimate);
  if (!std::filesystem::exists(status))
    throw InputError(status.string(), 0, "--include-lost needs the status file `supervins run` writes beside --est");
  Trajectory all;
  std::size_t lost = 0;
  for (const PoseWithStatus& s : readPoseStatus(status)) {
    all.push_back(s.pose);
    lost += s.tracking ? 0 : 1;
  }
  fmt::print("{}: {} poses, {} of them lost (dead reckoning while re-initialising)\n", status.string(), all.size(),
             lost);
  return all;
}

void runEval(const EvalArguments& args) {
  const Trajectory ground_truth = readTrajectory(args.ground_truth);
  const Trajectory estimate = readEstimate(args);
  eval::EvaluationOptions options;
  options.alignment = eval::parseAlignmentKind(args.alignment);
  options.association.max_dt = fromSeconds(args.max_dt_s);
  options.association.offset = fromSeconds(args.offset_s);
  // KITTI pose files carry no time stamps: pair them by index, as evo does.
  options.pair_by_index = args.pair_by_index || detectTrajectoryFormat(args.ground_truth) == TrajectoryFormat::kKitti ||
                          detectTrajectoryFormat(args.estimate) == TrajectoryFormat::kKitti;
  options.rpe.delta = args.rpe_delta;
  options.rpe.unit = args.rpe_unit == "m" ? eval::RpeUnit::kMeters : eval::RpeUnit::kFrames;
  options.rpe.pairs_from_ground_truth = args.rpe_pairs_from == "gt";
  options.ground_truth_name = args.ground_truth;
  options.estimate_name = args.estimate;

  const eval::EvaluationResult result = eval::evaluateTrajectory(ground_truth, estimate, options);
  const eval::EvaluationLabels labels{args.ground_truth, args.estimate};
  fmt::print("{}", eval::formatEvaluationTable(result, options));
  if (!args.json.empty()) {
    eval::writeEvaluationJson(args.json, result, options, labels);
    fmt::print("wrote {}\n", args.json);
  }
  if (!args.report.empty()) {
    eval::writeHtmlReport(args.report, result, options, labels);
    fmt::print("wrote {}\n", args.report);
  }
}

}  // namespace

void registerEvalCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("eval", "Evaluate an estimated trajectory against ground truth (ATE, RPE)");
  auto args = std::make_shared<EvalArguments>();
  cmd->add_option("--gt", args->ground_truth, "Ground truth: TUM text, EuRoC CSV or KITTI poses")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--est", args->estimate, "Estimate: TUM text, EuRoC CSV or KITTI poses")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--align", args->alignment, "Alignment before ATE: posyaw (4-DoF, right for VIO), se3, sim3, none")
      ->check(CLI::IsMember({"se3", "sim3", "posyaw", "none"}))
      ->capture_default_str();
  // Pairs farther apart than 1 s are not the same moment of a flight; beyond ~292 years the
  // nanosecond time stamps overflow (--max-dt 1e308 did). 1e6 s (11.6 days) covers any clock
  // offset between two recordings of one run.
  cmd->add_option("--max-dt", args->max_dt_s, "Largest time difference of an associated pair [s]")
      ->check(numberWithin(1e-6, 1.0, "s"))
      ->capture_default_str();
  cmd->add_option("--offset", args->offset_s, "Added to the estimate's time stamps before association [s]")
      ->check(numberWithin(-1e6, 1e6, "s"))
      ->capture_default_str();
  cmd->add_flag("--pair-by-index", args->pair_by_index, "Pair poses by index (automatic for KITTI files)");
  cmd->add_option("--rpe-delta", args->rpe_delta, "RPE pair distance")
      ->check(CLI::PositiveNumber & numberWithin(0.0, 1e6))
      ->capture_default_str();
  cmd->add_option("--rpe-unit", args->rpe_unit, "RPE distance unit: m (path length) or frames")
      ->check(CLI::IsMember({"m", "frames"}))
      ->capture_default_str();
  cmd->add_option("--rpe-pairs-from", args->rpe_pairs_from,
                  "Choose RPE pairs on the estimate's path (evo's default) or the ground truth's")
      ->check(CLI::IsMember({"estimate", "gt"}))
      ->capture_default_str();
  cmd->add_flag("--include-lost", args->include_lost,
                "Evaluate every pose of the run, the lost (dead-reckoned) ones too, from the status file "
                "`supervins run` writes beside the trajectory (<est>.status.csv)");
  cmd->add_option("--json", args->json, "Write the results as JSON")->check(writableOutputFile());
  cmd->add_option("--report", args->report, "Write a self-contained HTML report with plots")
      ->check(writableOutputFile());
  cmd->callback([args] { runEval(*args); });
}

}  // namespace supervins::app
