#include "supervins/pipeline/run_html_report.h"

#include <algorithm>
#include <exception>
#include <tuple>

#include <fmt/format.h>

#include "supervins/eval/html_page.h"
#include "supervins/eval/svg_plot.h"
#include "supervins/eval/trajectory_evaluation.h"
#include "supervins/eval/trajectory_plots.h"
#include "supervins/io/atomic_file.h"
#include "supervins/pipeline/run_report.h"

namespace supervins {

namespace {

using eval::escapeXml;
using eval::SvgPlot;

constexpr const char* kEstimateColor = "#d62728";
constexpr const char* kLoopCorrectedColor = "#1f77b4";
constexpr const char* kLoopColor = "#9467bd";
constexpr const char* kFailureColor = "#d62728";
constexpr const char* kRecoveryColor = "#2ca02c";

// What the status timeline shows: the estimator's status, with tracking after a loss told apart
// from tracking since the first initialisation.
struct StatusCategory {
  std::string label;
  const char* color;
};

StatusCategory statusCategory(EstimatorStatus status, bool lost_before) {
  if (status == EstimatorStatus::kInitialising) return {"initialising", "#b0b0b0"};
  if (status == EstimatorStatus::kReinitialising) return {"lost, re-initialising", "#d62728"};
  if (status == EstimatorStatus::kTracking)
    return lost_before ? StatusCategory{"tracking (re-initialised)", "#17becf"} : StatusCategory{"tracking", "#2ca02c"};
  return {toString(status), "#ff7f0e"};  // a status this page does not know yet
}

struct StatusSpan {
  TimestampNs begin = 0;
  TimestampNs end = 0;
  StatusCategory category;
};

std::vector<StatusSpan> statusSpans(const std::vector<FrameRecord>& frames) {
  std::vector<StatusSpan> spans;
  bool lost = false;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const FrameRecord& f = frames[i];
    if (f.status == EstimatorStatus::kReinitialising) lost = true;
    StatusCategory c = statusCategory(f.status, lost);
    // Each frame's status holds until the next frame.
    const TimestampNs end = i + 1 < frames.size() ? frames[i + 1].t : f.t;
    if (!spans.empty() && spans.back().category.label == c.label) {
      spans.back().end = end;
    } else {
      spans.push_back({f.t, end, std::move(c)});
    }
  }
  return spans;
}

std::string seconds(double s, int decimals = 2) {
  return fmt::format("{:.{}f}", s, decimals);
}

// The run's events and loop closures as vertical lines on a time axis.
void addEventLines(SvgPlot& plot, const RunResult& r, const RunReportContext& c, TimestampNs t0) {
  for (const RunEvent& e : r.events)
    plot.addVerticalLine(toSeconds(e.t - t0), e.is_failure ? kFailureColor : kRecoveryColor,
                         e.is_failure ? "tracking lost" : "estimator event", e.is_failure ? "4,3" : "2,3");
  for (const loop::LoopEvent& e : c.loop_events)
    plot.addVerticalLine(toSeconds(e.query_t - t0), kLoopColor, "loop closure", "1,2");
}

std::string htmlRow(const std::string& name, const std::string& value_html) {
  return fmt::format("<tr><th class=\"l\">{}</th><td class=\"l\">{}</td></tr>\n", escapeXml(name), value_html);
}

std::string code(const std::string& text) {
  return "<code>" + escapeXml(text) + "</code>";
}

std::string whatRan(const RunResult& r, const RunReportContext& c) {
  std::string html = "<section id=\"section-run\"><h2>What ran</h2>\n<table id=\"run-info\">\n";
  html += htmlRow("command", code(c.command_line));
  html += htmlRow("dataset", fmt::format("{} ({} frames in the dataset)", code(c.dataset), c.dataset_frames));
  html +=
      htmlRow("front end", fmt::format("<b>{}</b>, {} + IMU, {}", escapeXml(r.frontend), r.stereo ? "stereo" : "mono",
                                       c.deterministic ? "deterministic (one thread, solve budgets lifted)"
                                                       : "front end and estimator in two threads"));
  html += htmlRow("config", code(c.config_path));
  html += htmlRow("trajectory", code(c.trajectory_path));
  std::string weights;
  if (c.weights.empty()) {
    weights = "none (" + escapeXml(r.frontend) + " uses no network weights)";
  } else {
    weights =
        "<table id=\"weights\"><tr><th class=\"l\">role</th><th class=\"l\">file</th><th>MiB</th>"
        "<th class=\"l\">SHA-256</th></tr>\n";
    for (const ReportedFile& w : c.weights) {
      weights += fmt::format("<tr><td class=\"l\">{}</td><td class=\"l\">{}</td>", escapeXml(w.role), code(w.path));
      if (w.fingerprint) {
        weights += fmt::format("<td>{:.2f}</td><td class=\"l\"><code title=\"{}\">{}</code></td></tr>\n",
                               static_cast<double>(w.fingerprint->bytes) / (1024.0 * 1024.0), w.fingerprint->sha256,
                               w.fingerprint->sha256.substr(0, 16));
      } else {
        weights += fmt::format("<td>&ndash;</td><td class=\"l\">{}</td></tr>\n", escapeXml(w.error));
      }
    }
    weights += "</table>";
  }
  html += htmlRow("weights", weights);
  html += htmlRow("build", fmt::format("commit {}, {} build, {}", code(c.build.git_describe),
                                       escapeXml(c.build.build_type), escapeXml(c.build.compiler)));
  html +=
      htmlRow("machine", fmt::format("{}, {} logical cores, {:.1f} GiB, {}{}", escapeXml(c.machine.cpu_model),
                                     c.machine.logical_cores, c.machine.memory_gib, escapeXml(c.machine.system),
                                     c.machine.cpu_flags.empty() ? "" : " (" + escapeXml(c.machine.cpu_flags) + ")"));
  html += "</table>\n";

  html += fmt::format(
      "<details id=\"config-details\"><summary>Effective configuration: {} values (what the run used, under the "
      "config file's keys)</summary>\n<table id=\"config-values\"><tr><th class=\"l\">group</th>"
      "<th class=\"l\">key</th><th class=\"l\">value</th></tr>\n",
      c.config_values.size());
  for (const ConfigValue& v : c.config_values)
    html += fmt::format("<tr><td class=\"l\">{}</td><td class=\"l\">{}</td><td class=\"l\">{}</td></tr>\n",
                        escapeXml(v.group), code(v.key), escapeXml(v.value));
  html += "</table>\n";
  if (c.deterministic)
    html +=
        "<p>--deterministic lifts max_solver_time and the initialisation's time budget (only the iteration caps "
        "bound a solve) and runs the solver in one thread.</p>\n";
  if (!c.config_provenance.empty()) {
    html += "<p>Where the calibration came from:</p><ul>\n";
    for (const std::string& line : c.config_provenance) html += "<li>" + escapeXml(line) + "</li>\n";
    html += "</ul>\n";
  }
  html += "</details>\n";
  html += fmt::format("<details id=\"config-file\"><summary>The config file {}</summary>\n<pre>{}</pre>\n</details>\n",
                      code(c.config_path), escapeXml(c.config_text));
  html += "</section>\n";
  return html;
}

std::string summary(const RunResult& r) {
  std::string html = "<section id=\"section-summary\"><h2>Summary</h2>\n<p>";
  html += fmt::format("{} frames tracked, {} to the estimator, {} poses; {:.1f} s wall, <b>{:.1f} Hz</b> processed. ",
                      r.frames_tracked, r.frames_estimated, r.trajectory.size(), r.wall_seconds, processedHz(r));
  if (r.initialised_t && r.first_frame_t) {
    html += fmt::format("Initialised {:.2f} s after the first frame; ", toSeconds(*r.initialised_t - *r.first_frame_t));
  } else {
    html += "<b>Never initialised</b>; ";
  }
  html +=
      fmt::format("tracking lost {} times, re-initialised {} times, front end starved {} times; final state <b>{}</b>.",
                  r.failures, r.reinitialisations, r.frontend_losses, toString(r.final_status));
  std::size_t dead_reckoned = 0;
  for (const EstimatorStatus s : r.trajectory_status) dead_reckoned += s == EstimatorStatus::kTracking ? 0 : 1;
  if (r.lost_seconds > 0.0 || dead_reckoned > 0)
    html += fmt::format(
        " Lost for <b>{:.2f} s</b>, {:.0f} % of the {:.2f} s since the first initialisation; {} of the {} poses are "
        "dead reckoning (in the status file beside --out, not in --out).",
        r.lost_seconds, 100.0 * lostShare(r), r.seconds_since_initialised, dead_reckoned, r.trajectory.size());
  html += "</p>\n";
  html +=
      "<table id=\"timings\"><tr><th class=\"l\">stage</th><th>frames</th><th>mean ms</th><th>median ms</th>"
      "<th>p95 ms</th><th>max ms</th></tr>\n";
  for (const auto& [name, s] : stageTimingSummaries(r))
    html += fmt::format(
        "<tr><th class=\"l\">{}</th><td>{}</td><td>{:.2f}</td><td>{:.2f}</td><td>{:.2f}</td><td>{:.2f}</td></tr>\n",
        escapeXml(name), s.count, s.mean_ms, s.median_ms, s.p95_ms, s.max_ms);
  html += "</table>\n</section>\n";
  return html;
}

// Evaluations against the ground truth (posyaw, RPE over 1 m), or why there are none.
struct TrajectoryScores {
  std::optional<eval::EvaluationResult> vio;
  std::optional<eval::EvaluationResult> loop;
  std::string vio_error;
  std::string loop_error;
};

// The poses written to --out, which the page evaluates and draws as the estimate.
const Trajectory& writtenPoses(const RunResult& r, const RunReportContext& c) {
  return c.tracked.empty() ? r.trajectory : c.tracked;
}

// The dead-reckoned poses of the lost spells (not in --out; the status file has them).
Trajectory lostPoses(const RunResult& r) {
  Trajectory lost;
  for (std::size_t i = 0; i < r.trajectory.size() && i < r.trajectory_status.size(); ++i)
    if (r.trajectory_status[i] != EstimatorStatus::kTracking) lost.push_back(r.trajectory[i]);
  return lost;
}

TrajectoryScores scoreTrajectories(const RunResult& r, const RunReportContext& c) {
  TrajectoryScores scores;
  if (!c.ground_truth || writtenPoses(r, c).empty()) return scores;
  eval::EvaluationOptions options;  // posyaw, RPE over 1 m: what `supervins eval` does by default
  options.ground_truth_name = c.ground_truth_source;
  options.estimate_name = "the run's trajectory";
  try {
    scores.vio = eval::evaluateTrajectory(*c.ground_truth, writtenPoses(r, c), options);
  } catch (const std::exception& e) {
    scores.vio_error = e.what();
  }
  if (c.loop_corrected && !c.loop_corrected->empty()) {
    options.estimate_name = "the loop-corrected trajectory";
    try {
      scores.loop = eval::evaluateTrajectory(*c.ground_truth, *c.loop_corrected, options);
    } catch (const std::exception& e) {
      scores.loop_error = e.what();
    }
  }
  return scores;
}

std::string trajectorySection(const RunResult& r, const RunReportContext& c, const TrajectoryScores& scores,
                              TimestampNs t0) {
  std::string html = "<section id=\"section-trajectory\"><h2>Trajectory</h2>\n";
  if (writtenPoses(r, c).empty()) {
    html += "<p class=\"warn\">The estimator never initialised: there is no trajectory.</p>\n</section>\n";
    return html;
  }
  const Trajectory* vio = &writtenPoses(r, c);
  // Lost spells, drawn in the estimate's frame (aligned with its alignment when there is one).
  Trajectory lost = lostPoses(r);
  const Trajectory* loop = c.loop_corrected ? &*c.loop_corrected : nullptr;
  if (!c.ground_truth) {
    html +=
        "<p class=\"warn\">No ground truth (the dataset has no state_groundtruth_estimate0/data.csv; pass --gt): "
        "the estimate is shown as it is, in its own world frame.</p>\n";
  } else if (!scores.vio) {
    html += fmt::format("<p class=\"warn\">The estimate could not be compared with the ground truth {}: {}</p>\n",
                        code(c.ground_truth_source), escapeXml(scores.vio_error));
  } else {
    const eval::EvaluationResult& v = *scores.vio;
    vio = &v.estimate_aligned;
    for (StampedPose& p : lost) p.p = v.alignment.apply(p.p);
    if (scores.loop) loop = &scores.loop->estimate_aligned;
    html += fmt::format(
        "<p>Against {}: {} of {} poses associated, path length {:.2f} m; aligned by position and yaw (4-DoF, what "
        "VIO leaves unobservable); RPE over 1 m of path.</p>\n",
        code(c.ground_truth_source), v.pairs.size(), v.estimate_poses, v.ground_truth_path_length_m);
    html += eval::statisticsTableStart("ate-table");
    const auto rows = [&](const std::string& what, const eval::EvaluationResult& e) {
      html += eval::statisticsTableRow(what + " ATE translation [m]", e.ate_translation);
      html += eval::statisticsTableRow(what + " ATE rotation [deg]", e.ate_rotation);
      if (e.rpe_translation) {
        html += eval::statisticsTableRow(what + " RPE translation [m] / 1 m", *e.rpe_translation);
        html += eval::statisticsTableRow(what + " RPE rotation [deg] / 1 m", *e.rpe_rotation);
      }
    };
    rows("VIO", v);
    if (scores.loop) rows("loop-corrected", *scores.loop);
    html += "</table>\n";
    if (!scores.loop_error.empty())
      html += fmt::format("<p class=\"warn\">Loop-corrected trajectory: {}</p>\n", escapeXml(scores.loop_error));
    if (v.alignment_rotation_undetermined)
      html += fmt::format(
          "<p class=\"warn\">The ground truth spreads only {:.4f} m in the directions that fix the alignment's yaw "
          "(uncertain by ~{:.0f} deg): the rotation ATE is not meaningful.</p>\n",
          v.alignment_spread_m, v.alignment_rotation_uncertainty_deg);
  }
  const bool aligned = c.ground_truth && scores.vio;
  std::vector<eval::PlottedTrajectory> plotted;
  if (aligned) plotted.push_back({"ground truth", eval::kGroundTruthColor, &scores.vio->ground_truth, 2.0, ""});
  plotted.push_back({aligned ? "estimate (aligned)" : "estimate", kEstimateColor, vio, 1.4, ""});
  if (loop)
    plotted.push_back({aligned ? "loop-corrected (aligned)" : "loop-corrected", kLoopCorrectedColor, loop, 1.4, "5,3"});
  html += "<div class=\"figs\">\n";
  for (const auto& [a, b, title, id] :
       {std::tuple{0, 1, "Top view (x-y)", "plot-top"}, std::tuple{0, 2, "Side view (x-z)", "plot-side"}}) {
    SvgPlot plot = eval::trajectoryView(plotted, a, b, title, id);
    if (!c.loop_events.empty()) {
      // Where each loop closed: on the corrected trajectory when there is one, else on the VIO one.
      const Trajectory& on = loop ? *loop : *vio;
      std::vector<double> x, y;
      for (const loop::LoopEvent& e : c.loop_events) {
        const StampedPose& p = eval::nearestPose(on, e.query_t);
        x.push_back(p.p[a]);
        y.push_back(p.p[b]);
      }
      plot.addMarkers(x, y, kLoopColor, fmt::format("loop closures ({})", c.loop_events.size()), 5.0);
    }
    // Where tracking was lost.
    std::vector<double> x, y;
    for (const RunEvent& e : r.events) {
      if (!e.is_failure || e.t < vio->front().t) continue;
      const StampedPose& p = eval::nearestPose(*vio, e.t);
      x.push_back(p.p[a]);
      y.push_back(p.p[b]);
    }
    if (!x.empty()) plot.addMarkers(x, y, "#ff7f0e", "tracking lost", 4.0);
    if (!lost.empty()) {
      std::vector<double> lx, ly;
      for (const StampedPose& p : lost) {
        lx.push_back(p.p[a]);
        ly.push_back(p.p[b]);
      }
      plot.addMarkers(lx, ly, "#ff7f0e", fmt::format("dead reckoning while lost ({} poses, not in --out)", lost.size()),
                      1.5);
    }
    html += plot.render();
  }
  if (aligned) {
    SvgPlot plot("ATE translation error over time", "time since the first frame [s]", "error [m]", 640, 360);
    plot.setId("plot-ate-time");
    const auto add = [&](const eval::EvaluationResult& e, const char* color, const std::string& label) {
      std::vector<double> t, err;
      for (std::size_t k = 0; k < e.ground_truth.size(); ++k) {
        t.push_back(toSeconds(e.ground_truth[k].t - t0));
        err.push_back(e.ate.translation_m[k]);
      }
      plot.addLine(t, err, color, label, 1.2);
    };
    add(*scores.vio, kEstimateColor, "VIO");
    if (scores.loop) add(*scores.loop, kLoopCorrectedColor, "loop-corrected");
    addEventLines(plot, r, c, t0);
    html += plot.render();
  }
  html += "</div>\n</section>\n";
  return html;
}

std::string trackingSection(const RunResult& r, const RunReportContext& c, TimestampNs t0) {
  std::string html = "<section id=\"section-tracking\"><h2>Tracking over time</h2>\n<div class=\"figs\">\n";
  std::vector<double> t_all, features, frontend_ms;
  std::vector<double> t_est, landmarks, estimator_ms, latency_ms;
  for (const FrameRecord& f : r.frames) {
    const double t = toSeconds(f.t - t0);
    t_all.push_back(t);
    features.push_back(f.features);
    frontend_ms.push_back(f.frontend_ms);
    if (!f.estimated) continue;
    t_est.push_back(t);
    landmarks.push_back(f.landmarks);
    estimator_ms.push_back(f.estimator_ms);
    latency_ms.push_back(f.latency_ms);
  }
  {
    SvgPlot plot("Tracked features and landmarks", "time since the first frame [s]", "count", 640, 360);
    plot.setId("plot-features");
    plot.addLine(t_all, features, "#1f77b4", "front-end features (left)", 1.2);
    plot.addLine(t_est, landmarks, "#ff7f0e", "with a landmark (estimator)", 1.2);
    addEventLines(plot, r, c, t0);
    html += plot.render();
  }
  {
    SvgPlot plot("Time per frame", "time since the first frame [s]", "ms", 640, 360);
    plot.setId("plot-frame-time");
    plot.addLine(t_all, frontend_ms, "#1f77b4", "front end", 1.0);
    plot.addLine(t_est, estimator_ms, "#2ca02c", "estimator", 1.0);
    addEventLines(plot, r, c, t0);
    html += plot.render();
  }
  {
    SvgPlot plot("Latency (image load to estimate)", "time since the first frame [s]", "ms", 640, 360);
    plot.setId("plot-latency");
    plot.addLine(t_est, latency_ms, "#9467bd", "latency", 1.0);
    const TimingSummary s = r.timings.latency.summary();
    if (s.count > 0) plot.addHorizontalLine(s.p95_ms, "#d62728", fmt::format("p95 {:.1f} ms", s.p95_ms));
    addEventLines(plot, r, c, t0);
    html += plot.render();
  }
  html += "</div>\n</section>\n";
  return html;
}

std::string statusSection(const RunResult& r, const RunReportContext& c, TimestampNs t0) {
  std::string html = "<section id=\"section-status\"><h2>Status</h2>\n";
  SvgPlot plot("Estimator status", "time since the first frame [s]", "", 1280, 200);
  plot.setId("plot-status");
  plot.setYRange(0.0, 1.0);
  plot.setYTicks({});
  for (const StatusSpan& s : statusSpans(r.frames))
    plot.addBand(toSeconds(s.begin - t0), toSeconds(s.end - t0), s.category.color, s.category.label, 0.55);
  addEventLines(plot, r, c, t0);
  if (!r.frames.empty()) plot.setXRange(0.0, toSeconds(r.frames.back().t - t0));
  html += plot.render();
  html += "<table id=\"events\"><tr><th>t [s]</th><th class=\"l\">event</th></tr>\n";
  std::vector<std::pair<TimestampNs, std::string>> rows;
  for (const RunEvent& e : r.events)
    rows.emplace_back(e.t, (e.is_failure ? "<b style=\"color:#d62728\">" : "<b>") + escapeXml(e.what) + "</b>");
  for (const loop::LoopEvent& e : c.loop_events)
    rows.emplace_back(
        e.query_t,
        fmt::format("{} with the keyframe at {}: {} inliers of {} matches",
                    e.kind == loop::LoopEvent::Kind::kRelocalisation ? "relocalisation" : "loop closure",
                    e.candidate_session == 0 ? fmt::format("{:.3f} s of the loaded map", toSeconds(e.candidate_t))
                                             : fmt::format("t = {:.2f} s", toSeconds(e.candidate_t - t0)),
                    e.inliers, e.matches));
  std::stable_sort(rows.begin(), rows.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  for (const auto& [t, what] : rows)
    html += fmt::format("<tr><td>{}</td><td class=\"l\">{}</td></tr>\n", seconds(toSeconds(t - t0)), what);
  if (rows.empty()) html += "<tr><td>&ndash;</td><td class=\"l\">no events</td></tr>\n";
  html += "</table>\n";
  html += c.loop_enabled ? "<p id=\"loop-summary\">" + escapeXml(c.loop_summary) + "</p>\n"
                         : "<p id=\"loop-summary\">Loop closure was off (it runs with --out-loop, --loop-events, "
                           "--load-map or --save-map).</p>\n";
  html += "</section>\n";
  return html;
}

std::string framesSection(const RunResult& r, const RunReportContext& c, TimestampNs t0) {
  std::string html = "<section id=\"section-frames\"><h2>Frames with their tracks</h2>\n";
  if (r.snapshots.empty()) {
    html += "<p>No frames were kept.</p>\n</section>\n";
    return html;
  }
  html += fmt::format(
      "<p>The left image of a few frames, evenly spaced ones and the worst moments, with each feature's track over "
      "the last {} estimated frames (red: new in this frame, turning green the longer it has been tracked).</p>\n"
      "<div class=\"frames\">\n",
      SnapshotTrack::kHistory);
  for (std::size_t k = 0; k < r.snapshots.size(); ++k) {
    const TrackSnapshot& s = r.snapshots[k];
    std::string reasons;
    for (const SnapshotReason reason : s.reasons)
      reasons += (reasons.empty() ? "" : ", ") + std::string(toString(reason));
    const std::string caption =
        fmt::format("t = {} s: <b>{}</b>. {} features, {} with a landmark, front end {:.1f} ms, latency {:.1f} ms, {}.",
                    seconds(toSeconds(s.t - t0)), escapeXml(reasons), s.record.features, s.record.landmarks,
                    s.record.frontend_ms, s.record.latency_ms, toString(s.record.status));
    const SnapshotImage* image = k < c.snapshot_images.size() ? &c.snapshot_images[k] : nullptr;
    if (image != nullptr && !image->data_uri.empty()) {
      html += fmt::format(
          "<figure><img id=\"frame-{}\" src=\"{}\" width=\"{}\" height=\"{}\" alt=\"frame at t = {} s\">"
          "<figcaption>{}</figcaption></figure>\n",
          k, image->data_uri, image->width, image->height, seconds(toSeconds(s.t - t0)), caption);
    } else {
      html += fmt::format("<figure><p class=\"warn\">No image: {}</p><figcaption>{}</figcaption></figure>\n",
                          escapeXml(image != nullptr ? image->error : "not rendered"), caption);
    }
  }
  html += "</div>\n</section>\n";
  return html;
}

}  // namespace

std::string renderRunHtmlReport(const RunResult& r, const RunReportContext& c) {
  const TimestampNs t0 = r.first_frame_t.value_or(r.frames.empty() ? 0 : r.frames.front().t);
  std::string html = eval::htmlPageStart("SuperVINS run report");
  html += fmt::format("<h1>Run report: {} on {}</h1>\n", escapeXml(r.frontend), code(c.dataset));
  html +=
      "<nav><a href=\"#section-run\">What ran</a><a href=\"#section-summary\">Summary</a>"
      "<a href=\"#section-trajectory\">Trajectory</a><a href=\"#section-tracking\">Tracking over time</a>"
      "<a href=\"#section-status\">Status</a><a href=\"#section-frames\">Frames</a></nav>\n";
  const TrajectoryScores scores = scoreTrajectories(r, c);
  html += whatRan(r, c);
  html += summary(r);
  html += trajectorySection(r, c, scores, t0);
  html += trackingSection(r, c, t0);
  html += statusSection(r, c, t0);
  html += framesSection(r, c, t0);
  html += eval::htmlPageEnd("supervins run --report");
  return html;
}

void writeRunHtmlReport(const std::filesystem::path& path, const RunResult& result, const RunReportContext& context) {
  const std::string html = renderRunHtmlReport(result, context);
  writeFileAtomically(path, [&](std::ostream& out) { out << html; });
}

}  // namespace supervins
