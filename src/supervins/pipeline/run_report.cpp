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

std::size_t lostPoses(const RunResult& r) {
  std::size_t n = 0;
  for (const EstimatorStatus s : r.trajectory_status) n += s == EstimatorStatus::kTracking ? 0 : 1;
  return n;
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

double lostShare(const RunResult& r) {
  return r.seconds_since_initialised > 0.0 ? r.lost_seconds / r.seconds_since_initialised : 0.0;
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
  if (r.lost_seconds > 0.0) {
    out += fmt::format("     lost (re-initialising) for {:.2f} s of {:.2f} s since the first initialisation ({:.0f} %); "
                       "{} dead-reckoned poses left out of the trajectory\n",
                       r.lost_seconds, r.seconds_since_initialised, 100.0 * lostShare(r), lostPoses(r));
  }
  const SkippedInput& skipped = r.skipped;
  const std::size_t bad_images = skipped.images_undecodable + skipped.images_not_8bit + skipped.images_wrong_size;
  if (skipped.images_missing + bad_images > 0) {
    out += fmt::format("     frames skipped: {} image files missing, {} undecodable, {} not 8-bit, {} of the wrong size\n",
                       skipped.images_missing, skipped.images_undecodable, skipped.images_not_8bit,
                       skipped.images_wrong_size);
  }
  const EstimatorFaultCounts& f = skipped.imu;
  if (f.imu_non_finite + f.imu_out_of_range + f.imu_out_of_order + f.imu_gaps_bridged + f.imu_gap_restarts +
          f.frames_without_imu >
      0) {
    out += fmt::format(
        "     IMU: {} samples dropped (non-finite {}, beyond range {}, out of order {}); gaps: {} bridged, {} restarted "
        "the estimator (longest {:.3f} s); {} frames before the IMU started\n",
        f.imu_non_finite + f.imu_out_of_range + f.imu_out_of_order, f.imu_non_finite, f.imu_out_of_range,
        f.imu_out_of_order, f.imu_gaps_bridged, f.imu_gap_restarts, f.longest_imu_gap_s, f.frames_without_imu);
  }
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
  j["poses_lost"] = lostPoses(r);
  j["lost_seconds"] = r.lost_seconds;
  j["seconds_since_initialised"] = r.seconds_since_initialised;
  j["lost_share"] = lostShare(r);
  const SkippedInput& skipped = r.skipped;
  const EstimatorFaultCounts& f = skipped.imu;
  j["skipped"] = {
      {"images", {{"missing", skipped.images_missing},
                  {"undecodable", skipped.images_undecodable},
                  {"not_8bit", skipped.images_not_8bit},
                  {"wrong_size", skipped.images_wrong_size},
                  {"first_problems", skipped.image_problems}}},
      {"imu_samples", {{"non_finite", f.imu_non_finite},
                       {"out_of_range", f.imu_out_of_range},
                       {"out_of_order", f.imu_out_of_order}}},
      {"imu_gaps", {{"bridged", f.imu_gaps_bridged},
                    {"restarts", f.imu_gap_restarts},
                    {"longest_s", f.longest_imu_gap_s}}},
      {"frames_without_imu", f.frames_without_imu}};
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
