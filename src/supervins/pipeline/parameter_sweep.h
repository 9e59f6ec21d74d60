#pragma once
// The SuperVINS paper's per-environment tuning: run the whole odometry once per setting of the
// matching enhancement's mask radius (`min_dist`) and RANSAC threshold, score every run against
// the dataset's ground truth, and pick the best setting (`supervins sweep`).
//
// Every setting runs the same code path as `supervins run` (runVioPipeline) with the config
// overridden in memory, and is scored by the same code as `supervins eval`
// (eval::evaluateTrajectory).
//
// Which key the threshold overrides: the KLT front end's fundamental-matrix RANSAC reads
// `F_threshold`; the learned front ends read `ransacReprojThreshold` for either of their models
// (homography, the paper's, or fundamental, `learned_ransac_model`). "auto" picks by front end.
//
// The best setting is the lowest ATE among the runs that initialised, never lost tracking
// (estimator failures == 0) and could be evaluated. Exact ties keep the earlier setting in grid
// order (radii outer, thresholds inner, as given). When no run qualifies there is no best.

#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "supervins/common/pose.h"
#include "supervins/config/vins_config.h"
#include "supervins/eval/trajectory_evaluation.h"
#include "supervins/io/euroc_dataset.h"
#include "supervins/pipeline/vio_pipeline.h"

namespace supervins {

/// The config key the sweep's thresholds go to.
enum class SweepThresholdKey {
  kRansacReprojThreshold,  ///< `ransacReprojThreshold` (learned front ends)
  kFThreshold,             ///< `F_threshold` (KLT front end)
};

/// "ransacReprojThreshold", "F_threshold".
const char* toString(SweepThresholdKey key);
/// `text` is "auto", "ransacReprojThreshold" or "F_threshold"; "auto" is F_threshold for the
/// "klt" front end and ransacReprojThreshold for the others. Throws std::invalid_argument.
SweepThresholdKey parseSweepThresholdKey(const std::string& text, const std::string& frontend);

/// A comma-separated list of finite numbers ("10,20,30"; blanks around items allowed). Throws
/// std::invalid_argument naming `option` for an empty list, an empty item, a non-numeric or
/// non-finite item, or a repeated value (it would only repeat a run).
std::vector<double> parseSweepValues(const std::string& text, const std::string& option);

struct SweepGrid {
  std::vector<double> radii;       ///< `min_dist` values [px]
  std::vector<double> thresholds;  ///< RANSAC thresholds [px of the virtual 460 px focal length]
  SweepThresholdKey threshold_key = SweepThresholdKey::kRansacReprojThreshold;
};

/// One setting's run.
struct SweepRow {
  double radius = 0.0;
  double threshold = 0.0;
  bool initialised = false;
  int failures = 0;         ///< times the estimator lost tracking (RunResult::failures)
  int frontend_losses = 0;  ///< times the front end fell below the feature warning
  std::size_t poses = 0;
  /// ATE translation RMSE after the sweep's alignment [m]; absent when not evaluated.
  std::optional<double> ate_m;
  double processed_hz = 0.0;      ///< frames tracked / wall seconds (the run's throughput)
  double frontend_mean_ms = 0.0;  ///< FeatureTracker::track per frame
  /// Mean features per frame handed to the estimator (what the radius and threshold change).
  double mean_features = 0.0;
  /// Why the run has no ATE or is not eligible ("never initialised", the evaluation's message).
  std::string note;
};

struct SweepResult {
  std::string frontend;
  bool stereo = false;
  eval::AlignmentKind alignment = eval::AlignmentKind::kPositionYaw;
  SweepGrid grid;
  std::vector<SweepRow> rows;  ///< grid order: radii outer, thresholds inner
  std::optional<std::size_t> best;
};

struct SweepOptions {
  /// Passed to every run (front end name, deterministic, max_frames ...).
  PipelineOptions pipeline;
  eval::EvaluationOptions evaluation;
  /// Called after each run (progress); may be empty.
  std::function<void(const SweepRow& row, std::size_t index, std::size_t total)> on_row;
};

/// `config` with the setting applied (min_dist = radius, the threshold key = threshold),
/// validated: throws ConfigError naming the key for a value out of its range.
VinsConfig applySweepSetting(const VinsConfig& config, const SweepGrid& grid, double radius, double threshold);

/// Runs every setting of `grid` in order. Throws what the runs throw (bad input) and ConfigError
/// for a setting out of range (before any run starts).
SweepResult runParameterSweep(const DatasetSource& dataset, const VinsConfig& config, const Trajectory& ground_truth,
                              const SweepGrid& grid, const SweepOptions& options);

/// The rule of the header comment.
std::optional<std::size_t> bestSweepRow(const std::vector<SweepRow>& rows);

/// The table and a line naming the best setting (or saying there is none).
std::string formatSweepTable(const SweepResult& result);

/// {frontend, stereo, alignment, threshold_key, radii, thresholds, rows: [...], best: row|null}.
nlohmann::json sweepResultToJson(const SweepResult& result);

}  // namespace supervins
