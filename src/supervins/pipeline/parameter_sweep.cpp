#include "supervins/pipeline/parameter_sweep.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

#include "supervins/common/error.h"

namespace supervins {

namespace {

std::string trim(const std::string& s) {
  const auto begin = s.find_first_not_of(" \t");
  if (begin == std::string::npos) return {};
  const auto end = s.find_last_not_of(" \t");
  return s.substr(begin, end - begin + 1);
}

bool eligible(const SweepRow& row) {
  return row.initialised && row.failures == 0 && row.ate_m.has_value();
}

nlohmann::json rowToJson(const SweepRow& r) {
  return {{"min_dist", r.radius},
          {"threshold", r.threshold},
          {"initialised", r.initialised},
          {"failures", r.failures},
          {"frontend_losses", r.frontend_losses},
          {"poses", r.poses},
          {"ate_m", r.ate_m ? nlohmann::json(*r.ate_m) : nlohmann::json(nullptr)},
          {"processed_hz", r.processed_hz},
          {"frontend_mean_ms", r.frontend_mean_ms},
          {"mean_features", r.mean_features},
          {"eligible", eligible(r)},
          {"note", r.note}};
}

}  // namespace

const char* toString(SweepThresholdKey key) {
  return key == SweepThresholdKey::kFThreshold ? "F_threshold" : "ransacReprojThreshold";
}

SweepThresholdKey parseSweepThresholdKey(const std::string& text, const std::string& frontend) {
  if (text == "auto")
    return frontend == "klt" ? SweepThresholdKey::kFThreshold : SweepThresholdKey::kRansacReprojThreshold;
  if (text == "F_threshold") return SweepThresholdKey::kFThreshold;
  if (text == "ransacReprojThreshold") return SweepThresholdKey::kRansacReprojThreshold;
  throw std::invalid_argument(
      fmt::format("--threshold-key: unknown key '{}' (auto, ransacReprojThreshold or F_threshold)", text));
}

std::vector<double> parseSweepValues(const std::string& text, const std::string& option) {
  std::vector<double> values;
  if (trim(text).empty()) throw std::invalid_argument(fmt::format("{}: empty list (give e.g. 10,20,30)", option));
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = text.find(',', start);
    const std::string item = trim(text.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    if (item.empty()) throw std::invalid_argument(fmt::format("{}: empty item in '{}'", option, text));
    double value = 0.0;
    const auto [end, error] = std::from_chars(item.data(), item.data() + item.size(), value);
    if (error != std::errc() || end != item.data() + item.size() || !std::isfinite(value))
      throw std::invalid_argument(fmt::format("{}: '{}' is not a number", option, item));
    for (const double v : values)
      if (v == value) throw std::invalid_argument(fmt::format("{}: {} is listed twice", option, item));
    values.push_back(value);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return values;
}

VinsConfig applySweepSetting(const VinsConfig& config, const SweepGrid& grid, double radius, double threshold) {
  VinsConfig out = config;
  out.frontend.min_dist = radius;
  if (grid.threshold_key == SweepThresholdKey::kFThreshold)
    out.frontend.f_threshold = threshold;
  else
    out.frontend.ransac_reproj_threshold = threshold;
  const std::string source = fmt::format("{} (swept setting min_dist {}, {} {})", config.path.string(), radius,
                                         toString(grid.threshold_key), threshold);
  out.frontend.validate(source);
  // As readVinsConfig bounds the file's own min_dist: a radius beyond the image keeps one feature.
  for (const CameraCalibration& camera : out.cameras) {
    const int side = std::max(camera.width, camera.height);
    if (!(radius <= side))
      throw ConfigError(source, "min_dist", fmt::format("must be at most the image's longer side, {} px", side));
  }
  return out;
}

SweepResult runParameterSweep(const DatasetSource& dataset, const VinsConfig& config, const Trajectory& ground_truth,
                              const SweepGrid& grid, const SweepOptions& options) {
  if (grid.radii.empty() || grid.thresholds.empty())
    throw std::invalid_argument("parameter sweep: the grid needs at least one radius and one threshold");
  // Every setting is checked before the first (long) run starts.
  std::vector<VinsConfig> configs;
  for (const double r : grid.radii)
    for (const double t : grid.thresholds) configs.push_back(applySweepSetting(config, grid, r, t));

  SweepResult result;
  result.frontend = options.pipeline.frontend;
  result.stereo = config.estimator.num_cameras == 2;
  result.alignment = options.evaluation.alignment;
  result.grid = grid;
  std::size_t index = 0;
  for (const double radius : grid.radii) {
    for (const double threshold : grid.thresholds) {
      double feature_sum = 0.0;
      std::size_t feature_frames = 0;
      PipelineOptions pipeline = options.pipeline;
      pipeline.on_estimator_update = [&, user = options.pipeline.on_estimator_update](const EstimatorUpdate& u) {
        feature_sum += u.num_features;
        ++feature_frames;
        if (user) user(u);
      };
      const RunResult run = runVioPipeline(dataset, configs[index], pipeline);

      SweepRow row;
      row.radius = radius;
      row.threshold = threshold;
      row.initialised = run.initialised_t.has_value();
      row.failures = run.failures;
      row.frontend_losses = run.frontend_losses;
      row.poses = run.trajectory.size();
      row.processed_hz = run.wall_seconds > 0.0 ? static_cast<double>(run.frames_tracked) / run.wall_seconds : 0.0;
      row.frontend_mean_ms = run.timings.front_end.summary().mean_ms;
      row.mean_features = feature_frames > 0 ? feature_sum / static_cast<double>(feature_frames) : 0.0;
      if (run.trajectory.empty()) {
        row.note = "never initialised";
      } else {
        try {
          row.ate_m = eval::evaluateTrajectory(ground_truth, run.trajectory, options.evaluation).ate_translation.rmse;
          if (run.failures > 0) row.note = fmt::format("lost tracking {} times", run.failures);
        } catch (const std::invalid_argument& e) {
          // Too few poses associate (e.g. a run that initialised on its last frames).
          row.note = fmt::format("not evaluated: {}", e.what());
        }
      }
      result.rows.push_back(row);
      if (options.on_row) options.on_row(result.rows.back(), index, configs.size());
      ++index;
    }
  }
  result.best = bestSweepRow(result.rows);
  return result;
}

std::optional<std::size_t> bestSweepRow(const std::vector<SweepRow>& rows) {
  std::optional<std::size_t> best;
  for (std::size_t i = 0; i < rows.size(); ++i)
    if (eligible(rows[i]) && (!best || *rows[i].ate_m < *rows[*best].ate_m)) best = i;
  return best;
}

std::string formatSweepTable(const SweepResult& r) {
  const std::string threshold_key = toString(r.grid.threshold_key);
  std::string out = fmt::format("sweep: {} front end, {} + IMU, ATE after {} alignment\n", r.frontend,
                                r.stereo ? "stereo" : "mono", eval::toString(r.alignment));
  out += fmt::format("{:>8} {:>21} {:>11} {:>8} {:>9} {:>7} {:>12} {:>9}  {}\n", "min_dist", threshold_key, "ATE [m]",
                     "failures", "features", "Hz", "front end ms", "poses", "note");
  for (std::size_t i = 0; i < r.rows.size(); ++i) {
    const SweepRow& row = r.rows[i];
    out +=
        fmt::format("{:>8g} {:>21g} {:>11} {:>8} {:>9.1f} {:>7.1f} {:>12.1f} {:>9}  {}{}\n", row.radius, row.threshold,
                    row.ate_m ? fmt::format("{:.5f}", *row.ate_m) : std::string("-"), row.failures, row.mean_features,
                    row.processed_hz, row.frontend_mean_ms, row.poses, r.best && *r.best == i ? "best " : "", row.note);
  }
  if (r.best) {
    const SweepRow& b = r.rows[*r.best];
    out += fmt::format("best: min_dist {:g}, {} {:g} (ATE {:.5f} m, no tracking failure)\n", b.radius, threshold_key,
                       b.threshold, *b.ate_m);
  } else {
    out += "best: none (no setting initialised, ran without a tracking failure and could be evaluated)\n";
  }
  return out;
}

nlohmann::json sweepResultToJson(const SweepResult& r) {
  nlohmann::json j;
  j["frontend"] = r.frontend;
  j["stereo"] = r.stereo;
  j["alignment"] = eval::toString(r.alignment);
  j["threshold_key"] = toString(r.grid.threshold_key);
  j["radii"] = r.grid.radii;
  j["thresholds"] = r.grid.thresholds;
  j["rows"] = nlohmann::json::array();
  for (const SweepRow& row : r.rows) j["rows"].push_back(rowToJson(row));
  j["best"] = r.best ? rowToJson(r.rows[*r.best]) : nlohmann::json(nullptr);
  j["best_index"] = r.best ? nlohmann::json(*r.best) : nlohmann::json(nullptr);
  return j;
}

}  // namespace supervins
