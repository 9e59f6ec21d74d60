#include "supervins/eval/html_report.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "supervins/eval/svg_plot.h"
#include "supervins/io/atomic_file.h"

namespace supervins::eval {

namespace {

constexpr const char* kGroundTruthColor = "#222222";
constexpr const char* kEstimateColor = "#d62728";
constexpr const char* kErrorColor = "#1f77b4";
constexpr const char* kFitColor = "#ff7f0e";

std::string trajectoryView(const EvaluationResult& r, int a, int b, const std::string& title, const std::string& xl,
                           const std::string& yl) {
  SvgPlot plot(title, xl, yl, 640, 520);
  plot.setEqualAspect(true);
  std::vector<double> gx, gy, ex, ey;
  for (std::size_t k = 0; k < r.ground_truth.size(); ++k) {
    gx.push_back(r.ground_truth[k].p[a]);
    gy.push_back(r.ground_truth[k].p[b]);
    ex.push_back(r.estimate_aligned[k].p[a]);
    ey.push_back(r.estimate_aligned[k].p[b]);
  }
  plot.addLine(gx, gy, kGroundTruthColor, "ground truth", 1.5);
  plot.addLine(ex, ey, kEstimateColor, "estimate (aligned)", 1.5);
  plot.addMarker(gx.front(), gy.front(), "#2ca02c", "start");
  return plot.render();
}

std::string errorOverTime(const EvaluationResult& r) {
  SvgPlot plot("ATE translation error over time", "time since start [s]", "error [m]", 640, 360);
  std::vector<double> t, e;
  const TimestampNs t0 = r.ground_truth.front().t;
  for (std::size_t k = 0; k < r.ground_truth.size(); ++k) {
    t.push_back(toSeconds(r.ground_truth[k].t - t0));
    e.push_back(r.ate.translation_m[k]);
  }
  plot.addLine(t, e, kErrorColor, "error", 1.2);
  plot.addHorizontalLine(r.ate_translation.rmse, kEstimateColor, fmt::format("rmse {:.4f} m", r.ate_translation.rmse));
  plot.addHorizontalLine(r.ate_translation.median, "#2ca02c", fmt::format("median {:.4f} m", r.ate_translation.median));
  return plot.render();
}

// Histogram of the translation errors with the Gaussian of the same mean and standard
// deviation, scaled to counts (the paper's error-distribution figure).
std::string errorHistogram(const EvaluationResult& r) {
  const auto& errors = r.ate.translation_m;
  const auto& s = r.ate_translation;
  const std::size_t bins = std::clamp<std::size_t>(static_cast<std::size_t>(std::sqrt(errors.size())), 5, 50);
  const double lo = s.min;
  const double hi = s.max > s.min ? s.max : s.min + 1e-6;
  const double width = (hi - lo) / static_cast<double>(bins);
  std::vector<double> centers(bins), counts(bins, 0.0);
  for (std::size_t b = 0; b < bins; ++b) centers[b] = lo + (static_cast<double>(b) + 0.5) * width;
  for (const double e : errors) {
    const auto b = std::min(bins - 1, static_cast<std::size_t>((e - lo) / width));
    counts[b] += 1.0;
  }
  SvgPlot plot("ATE translation error distribution", "error [m]", "poses", 640, 360);
  plot.addBars(centers, counts, width, kErrorColor, "histogram");
  if (s.std > 0.0) {
    std::vector<double> gx, gy;
    const double norm = static_cast<double>(errors.size()) * width / (s.std * std::sqrt(2.0 * M_PI));
    for (int i = 0; i <= 200; ++i) {
      const double x = lo + (hi - lo) * i / 200.0;
      gx.push_back(x);
      gy.push_back(norm * std::exp(-0.5 * std::pow((x - s.mean) / s.std, 2)));
    }
    plot.addLine(gx, gy, kFitColor, fmt::format("Gaussian fit (\u03bc {:.4f}, \u03c3 {:.4f})", s.mean, s.std), 2.0);
  }
  return plot.render();
}

std::string statisticsRow(const std::string& name, const ErrorStatistics& s) {
  return fmt::format(
      "<tr><th>{}</th><td>{:.6f}</td><td>{:.6f}</td><td>{:.6f}</td><td>{:.6f}</td><td>{:.6f}</td><td>{:.6f}</td><td>{}"
      "</td></tr>\n",
      escapeXml(name), s.rmse, s.mean, s.median, s.std, s.min, s.max, s.count);
}

}  // namespace

std::string renderHtmlReport(const EvaluationResult& r, const EvaluationOptions& options,
                             const EvaluationLabels& labels) {
  std::string html =
      "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>SuperVINS trajectory "
      "evaluation</title>\n"
      "<style>body{font-family:sans-serif;max-width:1340px;margin:24px auto;color:#222}"
      "table{border-collapse:collapse;margin:12px 0}td,th{border:1px solid #ccc;padding:4px 10px;text-align:right}"
      "th{background:#f4f4f4}.figs{display:flex;flex-wrap:wrap;gap:12px}.figs svg{border:1px solid #ddd}"
      "code{background:#f4f4f4;padding:1px 4px}</style></head><body>\n";
  html += "<h1>Trajectory evaluation</h1>\n";
  html += fmt::format("<p>Ground truth: <code>{}</code> ({} poses)<br>Estimate: <code>{}</code> ({} poses)</p>\n",
                      escapeXml(labels.ground_truth_name), r.ground_truth_poses, escapeXml(labels.estimate_name),
                      r.estimate_poses);
  html += fmt::format(
      "<p>Associated pairs: {} ({}), path length {:.2f} m, duration {:.1f} s. Alignment: <b>{}</b>{}.</p>\n",
      r.pairs.size(),
      options.pair_by_index ? "by index" : fmt::format("max |dt| {} s", toSeconds(options.association.max_dt)),
      r.ground_truth_path_length_m, toSeconds(r.ground_truth.back().t - r.ground_truth.front().t),
      toString(r.alignment.kind),
      r.alignment.kind == AlignmentKind::kSim3 ? fmt::format(" (scale {:.6f})", r.alignment.scale) : "");
  html +=
      "<table><tr><th></th><th>rmse</th><th>mean</th><th>median</th><th>std</th><th>min</th><th>max</th><th>n</th></"
      "tr>\n";
  html += statisticsRow("ATE translation [m]", r.ate_translation);
  html += statisticsRow("ATE rotation [deg]", r.ate_rotation);
  if (r.rpe_translation) {
    const std::string delta =
        fmt::format("{} {}", options.rpe.delta, options.rpe.unit == RpeUnit::kMeters ? "m" : "frames");
    html += statisticsRow("RPE translation [m] / " + delta, *r.rpe_translation);
    html += statisticsRow("RPE rotation [deg] / " + delta, *r.rpe_rotation);
  }
  html += "</table>\n<div class=\"figs\">\n";
  html += trajectoryView(r, 0, 1, "Top view (x-y)", "x [m]", "y [m]");
  html += trajectoryView(r, 0, 2, "Side view (x-z)", "x [m]", "z [m]");
  html += errorOverTime(r);
  html += errorHistogram(r);
  html += "</div>\n<p style=\"color:#888\">Written by <code>supervins eval</code>.</p>\n</body></html>\n";
  return html;
}

void writeHtmlReport(const std::filesystem::path& path, const EvaluationResult& result,
                     const EvaluationOptions& options, const EvaluationLabels& labels) {
  const std::string html = renderHtmlReport(result, options, labels);
  writeFileAtomically(path, [&](std::ostream& out) { out << html; });
}

}  // namespace supervins::eval
