#include "supervins/eval/comparison_report.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>

#include <fmt/format.h>

#include "supervins/common/error.h"
#include "supervins/eval/evaluation_json.h"
#include "supervins/eval/html_page.h"
#include "supervins/eval/svg_plot.h"
#include "supervins/eval/trajectory_plots.h"
#include "supervins/io/atomic_file.h"

namespace supervins::eval {

namespace {

double spanSeconds(const Trajectory& poses) {
  return poses.size() < 2 ? 0.0 : toSeconds(poses.back().t - poses.front().t);
}

std::string lengthLabel(double metres) {
  return metres >= 10.0 ? fmt::format("{:.0f} m", metres) : fmt::format("{:.2g} m", metres);
}

std::string rpeDelta(const EvaluationOptions& options) {
  return fmt::format("{} {}", options.rpe.delta, options.rpe.unit == RpeUnit::kMeters ? "m" : "frames");
}

std::optional<double> medianOf(const std::vector<double>& values) {
  if (values.empty()) return std::nullopt;
  return boxValues(values).median;
}

// Boxes of one measure (translation or rotation) for every estimate and length: groups at
// x = 0, 1, ... (one per length), the estimates side by side within a group.
std::string boxplot(const Comparison& c, bool rotation, const std::string& id) {
  SvgPlot plot(rotation ? "Relative rotation error over sub-trajectories"
                        : "Relative translation error over "
                          "sub-trajectories",
               "sub-trajectory length (ground-truth path)", rotation ? "rotation error [deg]" : "translation error [m]",
               1280, 420);
  plot.setId(id);
  std::vector<SvgPlot::Tick> ticks;
  for (std::size_t g = 0; g < c.lengths_m.size(); ++g)
    ticks.emplace_back(static_cast<double>(g), lengthLabel(c.lengths_m[g]));
  plot.setXTicks(ticks);
  plot.setXRange(-0.5, static_cast<double>(c.lengths_m.size()) - 0.5);
  const double slot = 0.8 / static_cast<double>(std::max<std::size_t>(1, c.entries.size()));
  for (std::size_t k = 0; k < c.entries.size(); ++k) {
    const ComparisonEntry& e = c.entries[k];
    for (std::size_t g = 0; g < e.sub_trajectories.size(); ++g) {
      const auto& values = rotation ? e.sub_trajectories[g].rotation_deg : e.sub_trajectories[g].translation_m;
      if (values.empty()) continue;
      const double x =
          static_cast<double>(g) + (static_cast<double>(k) - 0.5 * static_cast<double>(c.entries.size() - 1)) * slot;
      plot.addBox(x, boxValues(values), 0.8 * slot, seriesColor(k), e.label);
    }
  }
  plot.setYRange(0.0, [&] {
    double hi = 0.0;
    for (const ComparisonEntry& e : c.entries)
      for (const SubTrajectoryErrors& s : e.sub_trajectories) {
        const auto& values = rotation ? s.rotation_deg : s.translation_m;
        if (!values.empty()) hi = std::max(hi, boxValues(values).whisker_high);
      }
    return hi > 0.0 ? hi * 1.08 : 1.0;
  }());
  return plot.render();
}

std::string errorOverTime(const Comparison& c) {
  SvgPlot plot("ATE translation error over time", "time since the ground truth's start [s]", "error [m]", 640, 360);
  plot.setId("plot-ate-time");
  const TimestampNs t0 = c.ground_truth.front().t;
  for (std::size_t k = 0; k < c.entries.size(); ++k) {
    const EvaluationResult& r = c.entries[k].result;
    std::vector<double> t, e;
    for (std::size_t i = 0; i < r.ground_truth.size(); ++i) {
      t.push_back(toSeconds(r.ground_truth[i].t - t0));
      e.push_back(r.ate.translation_m[i]);
    }
    plot.addLine(t, e, seriesColor(k), c.entries[k].label, 1.2);
  }
  return plot.render();
}

}  // namespace

Comparison compareTrajectories(const std::string& ground_truth_path, const Trajectory& ground_truth,
                               const std::vector<LabelledTrajectory>& estimates, const EvaluationOptions& options,
                               std::vector<double> lengths_m) {
  if (ground_truth.empty()) throw InputError(ground_truth_path, 0, "the ground truth holds no poses");
  Comparison c;
  c.ground_truth_path = ground_truth_path;
  c.ground_truth = ground_truth;
  c.options = options;
  c.ground_truth_span_s = spanSeconds(ground_truth);
  for (const LabelledTrajectory& estimate : estimates) {
    ComparisonEntry e;
    e.label = estimate.label;
    e.path = estimate.path;
    if (estimate.poses.empty())
      throw InputError(estimate.path, 0, fmt::format("estimate '{}' holds no poses", estimate.label));
    EvaluationOptions own = options;
    own.estimate_name = fmt::format("estimate '{}' ({})", estimate.label, estimate.path);
    own.ground_truth_name = ground_truth_path;
    try {
      e.result = evaluateTrajectory(ground_truth, estimate.poses, own);
    } catch (const std::invalid_argument& error) {
      // The message names the estimate (label and file) and says what to check.
      throw InputError(error.what());
    }
    e.covered_s = spanSeconds(e.result.ground_truth);
    c.entries.push_back(std::move(e));
  }
  if (lengths_m.empty()) {
    double shortest = std::numeric_limits<double>::infinity();
    for (const ComparisonEntry& e : c.entries) shortest = std::min(shortest, e.result.ground_truth_path_length_m);
    lengths_m = defaultSubTrajectoryLengths(std::isfinite(shortest) ? shortest : 0.0);
  }
  c.lengths_m = std::move(lengths_m);
  for (ComparisonEntry& e : c.entries)
    for (const double length : c.lengths_m)
      e.sub_trajectories.push_back(subTrajectoryErrors(e.result.ground_truth, e.result.estimate_aligned, length));
  return c;
}

std::string formatComparisonTable(const Comparison& c) {
  std::string out;
  for (const ComparisonEntry& e : c.entries) {
    out += fmt::format("== {} ({})\n", e.label, e.path);
    out += formatEvaluationTable(e.result, c.options);
  }
  out += fmt::format("\nsummary against {} ({} poses, {:.1f} s)\n", c.ground_truth_path, c.ground_truth.size(),
                     c.ground_truth_span_s);
  out += fmt::format("  {:<16} {:>7} {:>8} {:>12} {:>12} {:>12}", "estimate", "pairs", "covers", "ATE rmse [m]",
                     "ATE [deg]", "RPE rmse [m]");
  for (const double length : c.lengths_m) out += fmt::format(" {:>12}", "med@" + lengthLabel(length));
  out += "\n";
  for (const ComparisonEntry& e : c.entries) {
    out += fmt::format("  {:<16} {:>7} {:>7.1f}s {:>12.6f} {:>12.4f} {:>12}", e.label, e.result.pairs.size(),
                       e.covered_s, e.result.ate_translation.rmse, e.result.ate_rotation.rmse,
                       e.result.rpe_translation ? fmt::format("{:.6f}", e.result.rpe_translation->rmse) : "-");
    for (const SubTrajectoryErrors& s : e.sub_trajectories) {
      const auto m = medianOf(s.translation_m);
      out += fmt::format(" {:>12}", m ? fmt::format("{:.6f}", *m) : "-");
    }
    out += "\n";
  }
  if (!c.lengths_m.empty())
    out += "  med@L: median translation error [m] over every sub-trajectory of ground-truth path length L\n";
  return out;
}

nlohmann::json toJson(const Comparison& c) {
  nlohmann::json j;
  j["ground_truth"] = {
      {"name", c.ground_truth_path}, {"poses", c.ground_truth.size()}, {"span_s", c.ground_truth_span_s}};
  j["sub_trajectory_lengths_m"] = c.lengths_m;
  nlohmann::json estimates = nlohmann::json::array();
  for (const ComparisonEntry& e : c.entries) {
    nlohmann::json entry = toJson(e.result, c.options, {c.ground_truth_path, e.path});
    entry["label"] = e.label;
    entry["covered_s"] = e.covered_s;
    nlohmann::json subs = nlohmann::json::array();
    for (const SubTrajectoryErrors& s : e.sub_trajectories) {
      nlohmann::json sub = {{"length_m", s.length_m}, {"count", s.translation_m.size()}};
      if (!s.translation_m.empty()) {
        sub["translation_m"] = toJson(computeStatistics(s.translation_m));
        sub["translation_percent"] = toJson(computeStatistics(s.translation_percent));
        sub["rotation_deg"] = toJson(computeStatistics(s.rotation_deg));
      }
      subs.push_back(sub);
    }
    entry["sub_trajectories"] = subs;
    estimates.push_back(entry);
  }
  j["estimates"] = estimates;
  return j;
}

std::string renderComparisonHtml(const Comparison& c) {
  std::string html = htmlPageStart("SuperVINS trajectory comparison");
  html += "<h1>Trajectory comparison</h1>\n";
  html += fmt::format(
      "<p>Ground truth: <code>{}</code> ({} poses, {:.1f} s). Each estimate is aligned on its own: <b>{}</b>; "
      "association {}; RPE over {}.</p>\n",
      escapeXml(c.ground_truth_path), c.ground_truth.size(), c.ground_truth_span_s, toString(c.options.alignment),
      c.options.pair_by_index ? "by index" : fmt::format("max |dt| {} s", toSeconds(c.options.association.max_dt)),
      rpeDelta(c.options));

  html +=
      "<section id=\"section-summary\"><h2>Summary</h2>\n<table id=\"summary\"><tr><th class=\"l\">estimate</th>"
      "<th class=\"l\">file</th><th>poses</th><th>pairs</th><th>covers [s]</th><th>ATE rmse [m]</th>"
      "<th>ATE rot rmse [deg]</th><th>RPE rmse [m]</th><th>RPE rot rmse [deg]</th>";
  for (const double length : c.lengths_m)
    html += fmt::format("<th>median error over {} [m]</th>", escapeXml(lengthLabel(length)));
  html += "</tr>\n";
  for (std::size_t k = 0; k < c.entries.size(); ++k) {
    const ComparisonEntry& e = c.entries[k];
    const EvaluationResult& r = e.result;
    html += fmt::format(
        "<tr><th class=\"l\"><span style=\"color:{}\">&#9632;</span> {}</th><td class=\"l\"><code>{}</code></td>"
        "<td>{}</td><td>{}</td><td>{:.1f}</td><td>{:.6f}</td><td>{:.4f}</td><td>{}</td><td>{}</td>",
        seriesColor(k), escapeXml(e.label), escapeXml(e.path), r.estimate_poses, r.pairs.size(), e.covered_s,
        r.ate_translation.rmse, r.ate_rotation.rmse,
        r.rpe_translation ? fmt::format("{:.6f}", r.rpe_translation->rmse) : "&ndash;",
        r.rpe_rotation ? fmt::format("{:.4f}", r.rpe_rotation->rmse) : "&ndash;");
    for (const SubTrajectoryErrors& s : e.sub_trajectories) {
      const auto m = medianOf(s.translation_m);
      html += m ? fmt::format("<td>{:.6f}</td>", *m) : "<td>&ndash;</td>";
    }
    html += "</tr>\n";
  }
  html += "</table>\n";
  for (const ComparisonEntry& e : c.entries) {
    if (c.ground_truth_span_s > 0.0 && e.covered_s < 0.5 * c.ground_truth_span_s)
      html += fmt::format(
          "<p class=\"warn\">{} covers only {:.1f} s of the ground truth's {:.1f} s: its numbers are of that part "
          "alone.</p>\n",
          escapeXml(e.label), e.covered_s, c.ground_truth_span_s);
    if (e.result.alignment_rotation_undetermined)
      html += fmt::format(
          "<p class=\"warn\">{}: the ground truth spreads only {:.4f} m in the directions that fix the alignment's "
          "rotation (uncertain by ~{:.0f} deg): its rotation ATE is not meaningful.</p>\n",
          escapeXml(e.label), e.result.alignment_spread_m, e.result.alignment_rotation_uncertainty_deg);
  }
  html += "</section>\n";

  std::vector<PlottedTrajectory> plotted{{"ground truth", kGroundTruthColor, &c.ground_truth, 2.0, ""}};
  for (std::size_t k = 0; k < c.entries.size(); ++k)
    plotted.push_back({c.entries[k].label, seriesColor(k), &c.entries[k].result.estimate_aligned, 1.3, ""});
  html += "<section id=\"section-trajectories\"><h2>Trajectories</h2>\n<div class=\"figs\">\n";
  html += trajectoryView(plotted, 0, 1, "Top view (x-y)", "plot-top").render();
  html += trajectoryView(plotted, 0, 2, "Side view (x-z)", "plot-side").render();
  html += errorOverTime(c);
  html += "</div>\n</section>\n";

  html += "<section id=\"section-sub-trajectories\"><h2>Relative error over sub-trajectory lengths</h2>\n";
  if (c.lengths_m.empty()) {
    html += "<p>The ground truth does not move: no sub-trajectory lengths.</p>\n";
  } else {
    html += fmt::format(
        "<p>From every associated pose, the sub-trajectory up to the first pose {} further along the ground truth's "
        "path; the error of its end pose once its start is put on the ground truth (as rpg_trajectory_evaluation and "
        "KITTI). Boxes: quartiles and median; whiskers: the most extreme values within 1.5 interquartile ranges of the "
        "box.</p>\n"
        "<div class=\"figs\">\n",
        c.lengths_m.size() == 1 ? lengthLabel(c.lengths_m[0]) : "of each length");
    html += boxplot(c, false, "plot-rpe-translation");
    html += boxplot(c, true, "plot-rpe-rotation");
    html += "</div>\n";
  }
  html += "</section>\n";

  html += "<section id=\"section-estimates\"><h2>Each estimate</h2>\n";
  for (std::size_t k = 0; k < c.entries.size(); ++k) {
    const ComparisonEntry& e = c.entries[k];
    const EvaluationResult& r = e.result;
    html += fmt::format(
        "<h3 id=\"estimate-{}\"><span style=\"color:{}\">&#9632;</span> {}</h3>\n<p><code>{}</code>: {} poses, {} "
        "associated, path length {:.2f} m, alignment {}{}.</p>\n",
        k, seriesColor(k), escapeXml(e.label), escapeXml(e.path), r.estimate_poses, r.pairs.size(),
        r.ground_truth_path_length_m, toString(r.alignment.kind),
        r.alignment.kind == AlignmentKind::kSim3 ? fmt::format(" (scale {:.6f})", r.alignment.scale) : "");
    html += statisticsTableStart(fmt::format("table-{}", k));
    html += statisticsTableRow("ATE translation [m]", r.ate_translation);
    html += statisticsTableRow("ATE rotation [deg]", r.ate_rotation);
    if (r.rpe_translation) {
      html += statisticsTableRow("RPE translation [m] / " + rpeDelta(c.options), *r.rpe_translation);
      html += statisticsTableRow("RPE rotation [deg] / " + rpeDelta(c.options), *r.rpe_rotation);
    }
    for (const SubTrajectoryErrors& s : e.sub_trajectories) {
      if (s.translation_m.empty()) continue;
      html += statisticsTableRow(fmt::format("over {} translation [m]", lengthLabel(s.length_m)),
                                 computeStatistics(s.translation_m));
      html += statisticsTableRow(fmt::format("over {} rotation [deg]", lengthLabel(s.length_m)),
                                 computeStatistics(s.rotation_deg));
    }
    html += "</table>\n";
  }
  html += "</section>\n";
  html += htmlPageEnd("supervins eval");
  return html;
}

void writeComparisonHtml(const std::filesystem::path& path, const Comparison& comparison) {
  const std::string html = renderComparisonHtml(comparison);
  writeFileAtomically(path, [&](std::ostream& out) { out << html; });
}

void writeComparisonJson(const std::filesystem::path& path, const Comparison& comparison) {
  const std::string text = toJson(comparison).dump(2);
  writeFileAtomically(path, [&](std::ostream& out) { out << text << "\n"; });
}

}  // namespace supervins::eval
