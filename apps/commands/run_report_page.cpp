#include "commands/run_report_page.h"

#include <filesystem>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "commands/option_checks.h"
#include "supervins/common/build_info.h"
#include "supervins/common/machine_info.h"
#include "supervins/config/config_summary.h"
#include "supervins/io/trajectory_io.h"
#include "supervins/pipeline/run_html_report.h"
#include "supervins/pipeline/track_images.h"

namespace supervins::app {

namespace {

// The command line as the shell saw it (Linux: /proc/self/cmdline), arguments with spaces or
// quotes in single quotes.
std::string readWhole(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

std::string commandLine() {
  std::string out;
  std::istringstream parts(readWhole("/proc/self/cmdline"));
  std::string arg;
  while (std::getline(parts, arg, '\0')) {
    if (!out.empty()) out += ' ';
    const bool plain = !arg.empty() && arg.find_first_of(" \t\"'$\\*?;&|<>()") == std::string::npos;
    if (plain) {
      out += arg;
    } else {
      out += '\'';
      for (const char ch : arg) out += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
      out += '\'';
    }
  }
  return out;
}

ReportedFile reportedFile(std::string role, const std::filesystem::path& path) {
  ReportedFile f;
  f.role = std::move(role);
  f.path = path.lexically_normal().string();
  try {
    f.fingerprint = fingerprintFile(path);
  } catch (const std::exception& e) {
    f.error = e.what();
  }
  return f;
}

std::vector<ReportedFile> weightFiles(const std::string& frontend, const VinsConfig& config, bool loop_enabled,
                                      const LoopArguments& loop) {
  std::vector<ReportedFile> files;
  if (frontend == "superpoint" || frontend == "hybrid") {
    files.push_back(reportedFile("extractor (SuperPoint)", config.frontend.extractor_weight_path));
    files.push_back(reportedFile("matcher (LightGlue)", config.frontend.matcher_weight_path));
  } else if (frontend == "xfeat") {
    files.push_back(reportedFile("extractor (XFeat)", config.frontend.learned.xfeat_weight_path));
    files.push_back(reportedFile("matcher (LighterGlue)", config.frontend.learned.lighterglue_weight_path));
  }
  if (loop_enabled) {
    files.push_back(reportedFile("loop closure vocabulary", loop.vocabulary));
    if (loop.extractor.name != "sift")
      files.push_back(
          reportedFile(fmt::format("loop closure descriptors ({})", loop.extractor.name), loop.extractor.weights));
  }
  return files;
}

}  // namespace

void addRunReportOptions(CLI::App& cmd, RunReportArguments& args) {
  auto* report = cmd.add_option("--report", args.path,
                                "Write an HTML report of the run (what ran, timings, tracking over time, status, "
                                "trajectory against the ground truth, frames with their tracks)")
                     ->check(writableOutputFile());
  cmd.add_option("--gt", args.ground_truth,
                 "Ground truth for --report (TUM, EuRoC CSV; default: the dataset's "
                 "state_groundtruth_estimate0/data.csv when present)")
      ->check(CLI::ExistingFile)
      ->needs(report);
}

RunReportPage::RunReportPage(const RunReportArguments& args, const DatasetSource& dataset) : path_(args.path) {
  std::filesystem::path gt = args.ground_truth;
  const auto* folder = dynamic_cast<const EurocDataset*>(&dataset);
  if (gt.empty() && folder != nullptr) {
    const auto own = folder->root() / "state_groundtruth_estimate0" / "data.csv";
    if (std::filesystem::exists(own)) gt = own;
  }
  if (gt.empty() && folder == nullptr && dataset.groundTruth() && !dataset.groundTruth()->empty()) {
    // A bag's ground-truth topic (BagDataset), read when the bag was opened.
    Trajectory poses;
    poses.reserve(dataset.groundTruth()->size());
    for (const GroundTruthState& s : *dataset.groundTruth()) poses.push_back(s.pose);
    ground_truth_ = std::move(poses);
    ground_truth_source_ = dataset.name();
    return;
  }
  if (!gt.empty()) {
    ground_truth_ = readTrajectory(gt);
    ground_truth_source_ = gt.string();
  }
}

void RunReportPage::write(const RunResult& result, const Trajectory& tracked, const DatasetSource& dataset,
                          const VinsConfig& config, bool deterministic, LoopStage* loop, const LoopArguments& loop_args,
                          const std::string& trajectory_path) const {
  RunReportContext c;
  c.command_line = commandLine();
  const auto* folder = dynamic_cast<const EurocDataset*>(&dataset);
  c.dataset = folder != nullptr ? folder->root().parent_path().string() : dataset.name();
  c.dataset_frames = dataset.frames().size();
  c.config_path = config.path.string();
  c.config_text = readWhole(config.path);
  c.config_values = effectiveConfigValues(config, result.frontend);
  c.config_provenance = config.provenance;
  c.deterministic = deterministic;
  c.weights = weightFiles(result.frontend, config, loop != nullptr, loop_args);
  c.build = buildInfo();
  c.machine = machineInfo();
  c.trajectory_path = trajectory_path;
  c.tracked = tracked;
  c.ground_truth = ground_truth_;
  c.ground_truth_source = ground_truth_source_;
  if (loop != nullptr) {
    c.loop_enabled = true;
    c.loop_events = loop->events();
    c.loop_summary = loop->summary();
    if (!tracked.empty()) c.loop_corrected = loop->correctedTrajectory(tracked);
  }
  c.snapshot_images = renderSnapshotImages(dataset, config.cameras.front(), result.snapshots);
  writeRunHtmlReport(path_, result, c);
  fmt::print("wrote {} (run report)\n", path_);
}

}  // namespace supervins::app
