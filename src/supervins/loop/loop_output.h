#pragma once
// Output files of loop closure in a run: the list of loop events (one CSV row each, readable
// by a spreadsheet or pandas). The corrected trajectory is written with io/trajectory_io.h.

#include <filesystem>
#include <vector>

#include "supervins/loop/loop_closure.h"

namespace supervins::loop {

/// Columns: kind, query_t, candidate_t (s), query, candidate (keyframe indices),
/// candidate_session, score, normalised_score, matches, inliers, and the relative pose
/// T_candidate_query as x y z qx qy qz qw. Written atomically.
void writeLoopEvents(const std::filesystem::path& path, const std::vector<LoopEvent>& events);

/// One row per keyframe query (LoopClosureConfig::record_queries): query, query_t, queried (0/1),
/// best (keyframe index of the best place, -1 when none), best_t (s), best_session, score,
/// normalised_score, previous_score, consistent (queries in a row agreeing), outcome
/// (none/rejected/implausible/accepted), matches, inliers. Written atomically.
void writeLoopQueries(const std::filesystem::path& path, const std::vector<LoopQueryRecord>& records);

}  // namespace supervins::loop
