#include "supervins/eval/evaluation_json.h"

#include <fmt/format.h>

#include "supervins/io/atomic_file.h"

namespace supervins::eval {

namespace {

std::string rpeDescription(const RpeOptions& rpe) {
  return fmt::format("{} {}", rpe.delta, rpe.unit == RpeUnit::kMeters ? "m" : "frames");
}

}  // namespace

nlohmann::json toJson(const ErrorStatistics& s) {
  return {{"count", s.count}, {"rmse", s.rmse}, {"mean", s.mean}, {"median", s.median},
          {"std", s.std},     {"min", s.min},   {"max", s.max},   {"sse", s.sse}};
}

nlohmann::json toJson(const EvaluationResult& result, const EvaluationOptions& options,
                      const EvaluationLabels& labels) {
  nlohmann::json j;
  j["ground_truth"] = {{"name", labels.ground_truth_name}, {"poses", result.ground_truth_poses}};
  j["estimate"] = {{"name", labels.estimate_name}, {"poses", result.estimate_poses}};
  j["association"] = {{"pairs", result.pairs.size()},
                      {"by_index", options.pair_by_index},
                      {"max_dt_s", toSeconds(options.association.max_dt)},
                      {"offset_s", toSeconds(options.association.offset)}};
  const auto& a = result.alignment;
  j["alignment"] = {{"kind", toString(a.kind)},
                    {"scale", a.scale},
                    {"translation", {a.translation.x(), a.translation.y(), a.translation.z()}},
                    {"rotation",
                     {{a.rotation(0, 0), a.rotation(0, 1), a.rotation(0, 2)},
                      {a.rotation(1, 0), a.rotation(1, 1), a.rotation(1, 2)},
                      {a.rotation(2, 0), a.rotation(2, 1), a.rotation(2, 2)}}}};
  j["ground_truth_path_length_m"] = result.ground_truth_path_length_m;
  j["alignment"]["spread_m"] = result.alignment_spread_m;
  j["alignment"]["residual_sigma_m"] = result.alignment_residual_sigma_m;
  j["alignment"]["correlated_poses"] = result.alignment_correlated_poses;
  j["alignment"]["rotation_uncertainty_deg"] = result.alignment_rotation_uncertainty_deg;
  j["alignment"]["rotation_undetermined"] = result.alignment_rotation_undetermined;
  j["ate"] = {{"translation_m", toJson(result.ate_translation)}, {"rotation_deg", toJson(result.ate_rotation)}};
  nlohmann::json rpe = {{"delta", options.rpe.delta},
                        {"unit", options.rpe.unit == RpeUnit::kMeters ? "m" : "frames"},
                        {"pairs", result.rpe.translation_m.size()}};
  if (result.rpe_translation) {
    rpe["translation_m"] = toJson(*result.rpe_translation);
    rpe["rotation_deg"] = toJson(*result.rpe_rotation);
  }
  j["rpe"] = rpe;
  nlohmann::json series = nlohmann::json::array();
  for (std::size_t k = 0; k < result.ground_truth.size(); ++k)
    series.push_back({toSeconds(result.ground_truth[k].t), result.ate.translation_m[k], result.ate.rotation_deg[k]});
  j["ate_series"] = {{"columns", {"t_s", "translation_m", "rotation_deg"}}, {"rows", series}};
  return j;
}

void writeEvaluationJson(const std::filesystem::path& path, const EvaluationResult& result,
                         const EvaluationOptions& options, const EvaluationLabels& labels) {
  const std::string text = toJson(result, options, labels).dump(2);
  writeFileAtomically(path, [&](std::ostream& out) { out << text << "\n"; });
}

std::string formatEvaluationTable(const EvaluationResult& result, const EvaluationOptions& options) {
  std::string out;
  const auto row = [&](const std::string& name, const ErrorStatistics& s) {
    out += fmt::format("  {:<18} {:>10.6f} {:>10.6f} {:>10.6f} {:>10.6f} {:>10.6f} {:>10.6f}\n", name, s.rmse, s.mean,
                       s.median, s.std, s.min, s.max);
  };
  out += fmt::format("associated {} of {} estimate poses ({} ground-truth poses), path length {:.2f} m\n",
                     result.pairs.size(), result.estimate_poses, result.ground_truth_poses,
                     result.ground_truth_path_length_m);
  out += fmt::format("alignment {}", toString(result.alignment.kind));
  if (result.alignment.kind == AlignmentKind::kSim3) out += fmt::format(" (scale {:.6f})", result.alignment.scale);
  out += "\n";
  if (result.alignment_rotation_undetermined)
    out += fmt::format(
        "warning: the alignment's rotation is uncertain by ~{:.0f} deg (1 sigma{}: residuals of {:.4f} m, "
        "correlated over {:.0f} of the {} poses, which spread only {:.4f} m in the directions that fix it): the "
        "rotation ATE below is not meaningful\n",
        result.alignment_rotation_uncertainty_deg,
        result.alignment.kind == AlignmentKind::kPositionYaw ? " in yaw" : "", result.alignment_residual_sigma_m,
        result.alignment_correlated_poses, result.pairs.size(), result.alignment_spread_m);
  out += fmt::format("  {:<18} {:>10} {:>10} {:>10} {:>10} {:>10} {:>10}\n", "", "rmse", "mean", "median", "std", "min",
                     "max");
  out += fmt::format("ATE ({} poses)\n", result.ate_translation.count);
  row("translation [m]", result.ate_translation);
  row("rotation [deg]", result.ate_rotation);
  out += fmt::format("RPE (delta {}, {} pairs)\n", rpeDescription(options.rpe), result.rpe.translation_m.size());
  if (result.rpe_translation) {
    row("translation [m]", *result.rpe_translation);
    row("rotation [deg]", *result.rpe_rotation);
  } else {
    out += "  (trajectory too short for one pair at this delta)\n";
  }
  return out;
}

}  // namespace supervins::eval
