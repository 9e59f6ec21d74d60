#pragma once
// The run report of `supervins run --report` (pipeline/run_html_report.h): its options, the
// checks before the run (the page's path can be written, the ground truth can be read), and
// gathering what the page shows after it (command line, effective config, weights with their
// SHA-256, commit, machine, loop closures, the frames with their tracks).

#include <optional>
#include <string>

#include <CLI/CLI.hpp>

#include "commands/run_loop.h"
#include "supervins/config/vins_config.h"
#include "supervins/io/euroc_dataset.h"
#include "supervins/pipeline/loop_stage.h"
#include "supervins/pipeline/vio_pipeline.h"

namespace supervins::app {

struct RunReportArguments {
  std::string path;          ///< --report
  std::string ground_truth;  ///< --gt; empty: the dataset's state_groundtruth_estimate0/data.csv
  bool enabled() const { return !path.empty(); }
};

void addRunReportOptions(CLI::App& cmd, RunReportArguments& args);

class RunReportPage {
 public:
  /// Before the run: reads the ground truth (throws InputError naming the file), so that it does
  /// not fail after the work. The page's path is checked as --report is parsed.
  RunReportPage(const RunReportArguments& args, const DatasetSource& dataset);

  /// After the run: writes the page and prints its path. `tracked` are the poses written to
  /// --out (the estimator's tracking ones); `loop` is the loop stage when loop closure ran
  /// (finished).
  void write(const RunResult& result, const Trajectory& tracked, const DatasetSource& dataset, const VinsConfig& config,
             bool deterministic, LoopStage* loop, const LoopArguments& loop_args,
             const std::string& trajectory_path) const;

 private:
  std::string path_;
  std::optional<Trajectory> ground_truth_;
  std::string ground_truth_source_;
};

}  // namespace supervins::app
