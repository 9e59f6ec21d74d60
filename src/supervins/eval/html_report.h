#pragma once
// A self-contained HTML report of one evaluation (inline CSS and SVG, no scripts, no network):
// the statistics table and the figures the SuperVINS paper shows — top view of ground truth
// against the aligned estimate, the error over time, and the error histogram with a fitted
// Gaussian.

#include <filesystem>

#include "supervins/eval/evaluation_json.h"

namespace supervins::eval {

std::string renderHtmlReport(const EvaluationResult& result, const EvaluationOptions& options,
                             const EvaluationLabels& labels);
void writeHtmlReport(const std::filesystem::path& path, const EvaluationResult& result,
                     const EvaluationOptions& options, const EvaluationLabels& labels);

}  // namespace supervins::eval
