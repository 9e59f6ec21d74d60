#include "supervins/pipeline/run_report.h"

#include <array>
#include <utility>

#include <fmt/format.h>

namespace supervins {

namespace {

std::array<std::pair<const char*, const TimingSeries*>, 8> stages(const StageTimings& t) {
  return {{{"image load", &t.image_load},
           {"front end", &t.front_end},
           {"pre-integration", &t.preintegration},
           {"initialisation", &t.initialisation},
           {"optimisation", &t.optimisation},
           {"marginalisation", &t.marginalisation},
           {"estimator total", &t.estimator_total},
           {"latency", &t.latency}}};
}

}  // namespace

double processedHz(const RunResult& r) {
  return r.wall_seconds > 0.0 ? static_cast<double>(r.frames_tracked) / r.wall_seconds : 0.0;
}

std::vector<std::pair<std::string, TimingSummary>> stageTimingSummaries(const RunResult& result) {
  std::vector<std::pair<std::string, TimingSummary>> out;
  for (const auto& [name, series] : stages(result.timings)) out.emplace_back(name, series->summary());
  return out;
}

std::string formatRunReport(const RunResult& r) {
  std::string out;
  out +=
      fmt::format("run: {} frames tracked, {} to the estimator, {} poses; {} + IMU, {} front end\n", r.frames_tracked,
                  r.frames_estimated, r.trajectory.size(), r.stereo ? "stereo" : "mono", r.frontend);
  out += fmt::format("     {:.1f} s wall, {:.1f} Hz processed\n", r.wall_seconds, processedHz(r));
  if (r.initialised_t && r.first_frame_t) {
    out += fmt::format("     initialised {:.2f} s after the first frame; ",
                       toSeconds(*r.initialised_t - *r.first_frame_t));
  } else {
    out += "     never initialised; ";
  }
  out += fmt::format("tracking lost {} times, re-initialised {} times, front end starved {} times; final state {}\n",
                     r.failures, r.reinitialisations, r.frontend_losses, toString(r.final_status));
  out += fmt::format("{:<16} {:>7} {:>9} {:>9} {:>9} {:>9}\n", "stage", "frames", "mean ms", "median ms", "p95 ms",
                     "max ms");
  for (const auto& [name, series] : stages(r.timings)) {
    const TimingSummary s = series->summary();
    out += fmt::format("{:<16} {:>7} {:>9.2f} {:>9.2f} {:>9.2f} {:>9.2f}\n", name, s.count, s.mean_ms, s.median_ms,
                       s.p95_ms, s.max_ms);
  }
  return out;
}

nlohmann::json runResultToJson(const RunResult& r) {
  nlohmann::json j;
  j["frontend"] = r.frontend;
  j["stereo"] = r.stereo;
  j["frames_tracked"] = r.frames_tracked;
  j["frames_estimated"] = r.frames_estimated;
  j["poses"] = r.trajectory.size();
  j["wall_seconds"] = r.wall_seconds;
  j["processed_hz"] = processedHz(r);
  j["initialised_after_s"] = (r.initialised_t && r.first_frame_t)
                                 ? nlohmann::json(toSeconds(*r.initialised_t - *r.first_frame_t))
                                 : nlohmann::json(nullptr);
  j["first_frame_t"] = r.first_frame_t ? nlohmann::json(formatSeconds(*r.first_frame_t)) : nlohmann::json(nullptr);
  j["initialised_t"] = r.initialised_t ? nlohmann::json(formatSeconds(*r.initialised_t)) : nlohmann::json(nullptr);
  j["failures"] = r.failures;
  j["reinitialisations"] = r.reinitialisations;
  j["frontend_losses"] = r.frontend_losses;
  j["final_status"] = toString(r.final_status);
  nlohmann::json timings = nlohmann::json::object();
  for (const auto& [name, series] : stages(r.timings)) {
    const TimingSummary s = series->summary();
    timings[name] = {{"count", s.count},
                     {"mean_ms", s.mean_ms},
                     {"median_ms", s.median_ms},
                     {"p95_ms", s.p95_ms},
                     {"max_ms", s.max_ms}};
  }
  j["timings"] = timings;
  nlohmann::json events = nlohmann::json::array();
  for (const RunEvent& e : r.events)
    events.push_back({{"t", formatSeconds(e.t)}, {"what", e.what}, {"failure", e.is_failure}});
  j["events"] = events;
  return j;
}

}  // namespace supervins
