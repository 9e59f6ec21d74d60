#pragma once
// Several estimates of one sequence against one ground truth (`supervins eval` with several
// --est), as evo_traj / evo_res and rpg_trajectory_evaluation compare runs: every estimate
// evaluated with the same options (each aligned to the ground truth on its own), their
// trajectories on the same axes, the ATE of each over time, a table per estimate, and the
// relative error over sub-trajectories of several lengths as boxplots.

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "supervins/eval/sub_trajectory_errors.h"
#include "supervins/eval/trajectory_evaluation.h"

namespace supervins::eval {

struct LabelledTrajectory {
  std::string label;
  std::string path;  ///< the file it came from, for messages and the page
  Trajectory poses;
};

struct ComparisonEntry {
  std::string label;
  std::string path;
  EvaluationResult result;
  /// One per Comparison::lengths_m.
  std::vector<SubTrajectoryErrors> sub_trajectories;
  /// Time span of the associated poses [s], against the ground truth's whole span.
  double covered_s = 0.0;
};

struct Comparison {
  std::string ground_truth_path;
  Trajectory ground_truth;
  EvaluationOptions options;
  std::vector<double> lengths_m;
  double ground_truth_span_s = 0.0;
  std::vector<ComparisonEntry> entries;
};

/// Evaluates each estimate. `lengths_m` empty: rpg_trajectory_evaluation's 10..50 % of the
/// shortest associated ground-truth path of the estimates. Throws InputError naming the
/// estimate (label and file) that does not overlap the ground truth in time (or whose ATE is not
/// finite).
Comparison compareTrajectories(const std::string& ground_truth_path, const Trajectory& ground_truth,
                               const std::vector<LabelledTrajectory>& estimates, const EvaluationOptions& options,
                               std::vector<double> lengths_m = {});

/// The plain-text tables `supervins eval` prints: each estimate's table, then the summary.
std::string formatComparisonTable(const Comparison& comparison);
nlohmann::json toJson(const Comparison& comparison);
std::string renderComparisonHtml(const Comparison& comparison);
void writeComparisonHtml(const std::filesystem::path& path, const Comparison& comparison);
void writeComparisonJson(const std::filesystem::path& path, const Comparison& comparison);

}  // namespace supervins::eval
