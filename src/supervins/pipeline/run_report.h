#pragma once
// What a run prints at the end (a summary and the per-stage timing table) and writes with
// --stats (the same as JSON, for scripts that collect many runs).

#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "supervins/pipeline/vio_pipeline.h"

namespace supervins {

std::string formatRunReport(const RunResult& result);

/// Share of the camera time since the first initialisation spent lost (0 when never initialised).
double lostShare(const RunResult& result);

/// {frames_tracked, frames_estimated, initialised_after_s, failures, ..., timings: {stage:
/// {count, mean_ms, median_ms, p95_ms, max_ms}}, events: [{t, what, failure}]}.
nlohmann::json runResultToJson(const RunResult& result);

/// Each stage's timing summary under the name the table prints, in the table's order.
std::vector<std::pair<std::string, TimingSummary>> stageTimingSummaries(const RunResult& result);

/// Frames the front end processed per second of wall-clock time.
double processedHz(const RunResult& result);

}  // namespace supervins
