#pragma once
// The evaluation as JSON (summary statistics, alignment, and the per-pose error series), for
// benchmark scripts and for comparing runs.

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "supervins/eval/trajectory_evaluation.h"

namespace supervins::eval {

struct EvaluationLabels {
  std::string ground_truth_name;
  std::string estimate_name;
};

nlohmann::json toJson(const ErrorStatistics& statistics);
nlohmann::json toJson(const EvaluationResult& result, const EvaluationOptions& options, const EvaluationLabels& labels);
void writeEvaluationJson(const std::filesystem::path& path, const EvaluationResult& result,
                         const EvaluationOptions& options, const EvaluationLabels& labels);

/// The plain-text table printed by `supervins eval`.
std::string formatEvaluationTable(const EvaluationResult& result, const EvaluationOptions& options);

}  // namespace supervins::eval
