// `supervins eval`: ATE and RPE of an estimated trajectory against ground truth, as a table,
// JSON and a self-contained HTML report. With several --est (and their --label): all of them
// against the same ground truth, on one comparison page (comparison_report.h).

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <filesystem>
#include <stdexcept>
#include <utility>

#include "commands/commands.h"
#include "commands/option_checks.h"
#include "supervins/common/error.h"
#include "supervins/eval/comparison_report.h"
#include "supervins/eval/evaluation_json.h"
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
  // Several estimates (runComparison).
  std::vector<std::string> estimates;  ///< every --est; `estimate` is the first
  std::vector<std::string> labels;
  std::vector<double> rpe_lengths;
  std::string html;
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

// The options of runEval for several estimates (pair by index when any file is KITTI's).
eval::EvaluationOptions comparisonOptions(const EvalArguments& args) {
  eval::EvaluationOptions options;
  options.alignment = eval::parseAlignmentKind(args.alignment);
  options.association.max_dt = fromSeconds(args.max_dt_s);
  options.association.offset = fromSeconds(args.offset_s);
  options.pair_by_index = args.pair_by_index || detectTrajectoryFormat(args.ground_truth) == TrajectoryFormat::kKitti;
  for (const std::string& e : args.estimates)
    options.pair_by_index = options.pair_by_index || detectTrajectoryFormat(e) == TrajectoryFormat::kKitti;
  options.rpe.delta = args.rpe_delta;
  options.rpe.unit = args.rpe_unit == "m" ? eval::RpeUnit::kMeters : eval::RpeUnit::kFrames;
  options.rpe.pairs_from_ground_truth = args.rpe_pairs_from == "gt";
  options.ground_truth_name = args.ground_truth;  // compareTrajectories names each estimate
  return options;
}

// A label per estimate: the given ones, or each file's name without its extension (with its
// folder when two files share a name).
std::vector<std::string> estimateLabels(const EvalArguments& args) {
  if (!args.labels.empty()) return args.labels;
  std::vector<std::string> labels;
  for (const std::string& e : args.estimates) labels.push_back(std::filesystem::path(e).stem().string());
  for (std::size_t i = 0; i < labels.size(); ++i) {
    if (std::count(labels.begin(), labels.end(), labels[i]) < 2) continue;
    for (std::size_t k = 0; k < labels.size(); ++k)
      if (labels[k] == labels[i]) labels[k] = args.estimates[k];
  }
  return labels;
}

// Command-line problems of the several-estimates form, found before any file is read; exit 2.
void checkComparisonArguments(const EvalArguments& args) {
  if (!args.labels.empty() && args.labels.size() != args.estimates.size())
    throw CLI::ValidationError(
        "--label", fmt::format("{} --label for {} --est: give one label per estimate, in the same order, or none",
                               args.labels.size(), args.estimates.size()));
  for (std::size_t i = 0; i < args.labels.size(); ++i) {
    if (args.labels[i].empty()) throw CLI::ValidationError("--label", fmt::format("label {} is empty", i + 1));
    for (std::size_t k = 0; k < i; ++k)
      if (args.labels[k] == args.labels[i])
        throw CLI::ValidationError("--label", fmt::format("'{}' is given twice: labels name the estimates on the "
                                                          "page and must differ",
                                                          args.labels[i]));
  }
}

void runComparison(const EvalArguments& args) {
  const Trajectory ground_truth = readTrajectory(args.ground_truth);
  const std::vector<std::string> labels = estimateLabels(args);
  std::vector<eval::LabelledTrajectory> estimates;
  for (std::size_t i = 0; i < args.estimates.size(); ++i) {
    EvalArguments one = args;  // readEstimate reads `estimate` (and its status file with --include-lost)
    one.estimate = args.estimates[i];
    estimates.push_back({labels[i], args.estimates[i], readEstimate(one)});
  }
  const eval::Comparison comparison =
      eval::compareTrajectories(args.ground_truth, ground_truth, estimates, comparisonOptions(args), args.rpe_lengths);
  fmt::print("{}", eval::formatComparisonTable(comparison));
  if (!args.json.empty()) {
    eval::writeComparisonJson(args.json, comparison);
    fmt::print("wrote {}\n", args.json);
  }
  for (const std::string& page : {args.html, args.report}) {
    if (page.empty()) continue;
    eval::writeComparisonHtml(page, comparison);
    fmt::print("wrote {}\n", page);
  }
}

}  // namespace

void registerEvalCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("eval", "Evaluate an estimated trajectory against ground truth (ATE, RPE)");
  auto args = std::make_shared<EvalArguments>();
  cmd->add_option("--gt", args->ground_truth, "Ground truth: TUM text, EuRoC CSV or KITTI poses")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--est", args->estimates,
                  "Estimate: TUM text, EuRoC CSV or KITTI poses; repeat it to compare several on one page")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--label", args->labels,
                  "Name of each --est on the comparison page, in the same order (default: the file names)");
  cmd->add_option("--rpe-lengths", args->rpe_lengths,
                  "Sub-trajectory lengths [m] of the comparison's relative-error boxplots, comma-separated "
                  "(default: 10, 20, 30, 40, 50 % of the path length)")
      ->delimiter(',')
      ->check(CLI::PositiveNumber & numberWithin(0.0, 1e6, "m"));
  cmd->add_option("--html", args->html,
                  "Write the comparison page (all estimates on the same axes, a table each, boxplots over "
                  "sub-trajectory lengths); --report does the same when there are several --est")
      ->check(writableOutputFile());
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
  cmd->callback([args] {
    checkComparisonArguments(*args);
    const bool one_estimate =
        args->estimates.size() == 1 && args->labels.empty() && args->html.empty() && args->rpe_lengths.empty();
    if (one_estimate) {
      args->estimate = args->estimates.front();
      runEval(*args);
    } else {
      runComparison(*args);
    }
  });
}

}  // namespace supervins::app
