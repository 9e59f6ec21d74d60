#pragma once
// The page a person reads after `supervins run --report`: one self-contained HTML file (inline
// CSS and SVG, the frames as JPEG data URIs; no scripts, no network) saying what ran (command,
// front end, config with its effective values, weights with their SHA-256, commit, machine), how
// it went over time (tracked features, landmarks, front-end and estimator milliseconds, latency,
// the estimator's status with its events), the trajectory against the ground truth when there is
// one (with the loop closures marked), and a few frames with their tracks drawn (evenly spaced
// ones and the worst moments, track_snapshots.h).

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "supervins/common/build_info.h"
#include "supervins/common/machine_info.h"
#include "supervins/config/config_summary.h"
#include "supervins/io/file_fingerprint.h"
#include "supervins/loop/loop_closure.h"
#include "supervins/pipeline/track_images.h"
#include "supervins/pipeline/vio_pipeline.h"

namespace supervins {

struct ReportedFile {
  std::string role;  ///< e.g. "extractor weights (SuperPoint)"
  std::string path;
  std::optional<FileFingerprint> fingerprint;
  std::string error;  ///< why there is no fingerprint
};

/// What the run report shows besides the RunResult; the run command fills it.
struct RunReportContext {
  std::string command_line;
  std::string dataset;
  std::size_t dataset_frames = 0;
  std::string config_path;
  std::string config_text;  ///< the file as it is
  std::vector<ConfigValue> config_values;
  std::vector<std::string> config_provenance;
  bool deterministic = false;
  std::vector<ReportedFile> weights;
  BuildInfo build;
  MachineInfo machine;
  std::string trajectory_path;
  /// The poses written to --out: the estimator's tracking ones (RunResult::trajectory also holds
  /// the dead-reckoned poses of a lost spell, RunResult::trajectory_status). Empty: all of
  /// RunResult::trajectory.
  Trajectory tracked;

  /// Ground truth (T_world_body) and where it came from; absent: the page says so.
  std::optional<Trajectory> ground_truth;
  std::string ground_truth_source;

  bool loop_enabled = false;
  std::vector<loop::LoopEvent> loop_events;
  std::optional<Trajectory> loop_corrected;
  std::string loop_summary;

  /// One per RunResult::snapshots.
  std::vector<SnapshotImage> snapshot_images;
};

std::string renderRunHtmlReport(const RunResult& result, const RunReportContext& context);
void writeRunHtmlReport(const std::filesystem::path& path, const RunResult& result, const RunReportContext& context);

}  // namespace supervins
