#include "supervins/eval/trajectory_evaluation.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include <Eigen/Eigenvalues>

#include <fmt/format.h>

namespace supervins::eval {

namespace {

// How well the alignment's rotation is determined, from the conditioning of the fit itself.
//
// The alignment minimises sum_i |g_i - (s R e_i + t)|^2 over the N associated positions (g
// ground truth, e estimate). Perturb the rotation at the solution, R = exp([d]x) R^, and write
// q_i = s R^ e_i - mean_j(s R^ e_j) ~ g_i - mean(g) (the centred positions; to first order the
// aligned estimate and the ground truth coincide). The residual's derivative with respect to d is
// -[q_i]x, so the Gauss-Newton information about the rotation is
//     H = sum_i [q_i]x^T [q_i]x = sum_i (|q_i|^2 I - q_i q_i^T) = trace(S) I - S,
//     S = sum_i q_i q_i^T.
// The translation drops out (the q_i are centred, so sum_i [q_i]x = 0) and so does the scale of
// sim3 (its derivative q_i is orthogonal to every d x q_i), so H is the whole story for se3, sim3
// and, restricted to yaw (d = theta e_z), posyaw: H_yaw = e_z^T H e_z = S_xx + S_yy.
//
// With independent residuals of variance sigma^2 per axis the rotation's covariance is
// sigma^2 H^-1; its largest standard deviation, about the eigenvector of H's smallest
// eigenvalue, is sigma / sqrt(lambda_min(H)), lambda_min(H) = s2 + s3 for S's eigenvalues
// s1 >= s2 >= s3: the residual over sqrt(N) times the RMS spread off the trajectory's main
// direction. sigma^2 = sum_i |r_i|^2 / (3 N - p), p = 4 (posyaw), 6 (se3) or 7 (sim3).
//
// Odometry's residuals are not independent: they are drift, correlated over many poses. The
// least-squares covariance is then H^-1 J^T Cov(r) J H^-1; with residuals correlated as rho_k at
// a lag of k poses and positions that change little over the correlation time, J^T Cov(r) J ~
// sigma^2 tau H, where tau = 1 + 2 sum_{k>=1} rho_k is the residuals' integrated autocorrelation
// time (N / tau independent poses' worth). So the standard deviation is
//     sigma sqrt(tau / lambda_min(H)),
// with rho_k estimated from the residuals in time order and summed while positive (Geyer's
// initial positive sequence), tau capped at N (the whole trajectory one measurement: then this
// is about atan(rmse / spread)). Monte Carlo (tests/eval/test_alignment_uncertainty.cpp) on the
// MH_01 flight at 20 Hz with random-walk drift of 0.02 m/sqrt(s) + 1 cm noise, 60 draws: the
// fitted rotation spreads by 3.18 deg (se3) / 0.69 deg (yaw); this gives 2.63 / 0.65 deg on
// average, the independent-residual formula alone ~0.1 / 0.02 deg. With white noise only both
// agree with the spread to 6 %.
struct RotationConditioning {
  double spread_m = 0.0;           ///< sqrt(lambda_min(H) / N)
  double residual_sigma_m = 0.0;   ///< sigma
  double correlation_poses = 1.0;  ///< tau
  double uncertainty_deg = 0.0;    ///< sigma sqrt(tau / lambda_min(H)), capped at 180
};

// tau above, of the residuals' components that `kind` fits (x and y for posyaw).
double integratedAutocorrelation(const std::vector<Eigen::Vector3d>& residuals, AlignmentKind kind) {
  const std::size_t n = residuals.size();
  const Eigen::Vector3d weight =
      kind == AlignmentKind::kPositionYaw ? Eigen::Vector3d(1, 1, 0) : Eigen::Vector3d(1, 1, 1);
  double variance = 0.0;
  for (const auto& r : residuals) variance += r.cwiseProduct(weight).squaredNorm();
  if (!(variance > 0.0)) return 1.0;
  double tau = 1.0;
  for (std::size_t lag = 1; lag < n; ++lag) {
    double covariance = 0.0;
    for (std::size_t i = 0; i + lag < n; ++i) covariance += residuals[i].cwiseProduct(weight).dot(residuals[i + lag]);
    const double rho = covariance / variance;
    if (!(rho > 0.0)) break;
    tau += 2.0 * rho;
  }
  return std::min(tau, static_cast<double>(n));
}

int alignmentParameters(AlignmentKind kind) {
  switch (kind) {
    case AlignmentKind::kPositionYaw:
      return 4;
    case AlignmentKind::kSe3:
      return 6;
    case AlignmentKind::kSim3:
      return 7;
    case AlignmentKind::kNone:
      break;
  }
  return 0;
}

RotationConditioning rotationConditioning(const std::vector<Eigen::Vector3d>& positions,
                                          const std::vector<Eigen::Vector3d>& residuals, double residual_sse,
                                          AlignmentKind kind) {
  RotationConditioning c;
  if (kind == AlignmentKind::kNone || positions.empty()) return c;
  const double n = static_cast<double>(positions.size());
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : positions) mean += p;
  mean /= n;
  Eigen::Matrix3d S = Eigen::Matrix3d::Zero();
  for (const auto& p : positions) S += (p - mean) * (p - mean).transpose();
  double information = 0.0;  // lambda_min(H) [m^2]
  if (kind == AlignmentKind::kPositionYaw) {
    information = S(0, 0) + S(1, 1);
  } else {
    const Eigen::Matrix3d H = S.trace() * Eigen::Matrix3d::Identity() - S;
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(H, Eigen::EigenvaluesOnly);
    information = solver.eigenvalues()(0);  // ascending
  }
  information = std::max(0.0, information);
  c.spread_m = std::sqrt(information / n);
  const double dof = 3.0 * n - alignmentParameters(kind);
  c.residual_sigma_m = dof > 0.0 ? std::sqrt(residual_sse / dof) : 0.0;
  c.correlation_poses = integratedAutocorrelation(residuals, kind);
  constexpr double kCapDeg = 180.0;
  if (!(information > 0.0)) {
    // All positions on one point (or, for se3/sim3, one line): nothing fixes the rotation.
    c.uncertainty_deg = kCapDeg;
  } else {
    c.uncertainty_deg =
        std::min(kCapDeg, c.residual_sigma_m * std::sqrt(c.correlation_poses / information) * 180.0 / std::numbers::pi);
  }
  return c;
}

std::string timeRange(const Trajectory& t) {
  return fmt::format("{} .. {} s", formatSeconds(t.front().t), formatSeconds(t.back().t));
}

// Why fewer than 3 poses associate, and what to check.
std::string tooFewPairs(const Trajectory& ground_truth, const Trajectory& estimate, std::size_t pairs,
                        const EvaluationOptions& options) {
  if (estimate.size() < 3)
    return fmt::format("{} has only {} pose{}; the alignment and the ATE need at least 3", options.estimate_name,
                       estimate.size(), estimate.size() == 1 ? "" : "s");
  if (ground_truth.size() < 3)
    return fmt::format("{} has only {} pose{}; the alignment and the ATE need at least 3", options.ground_truth_name,
                       ground_truth.size(), ground_truth.size() == 1 ? "" : "s");
  if (options.pair_by_index)
    return fmt::format("only {} poses of {} pair with {} by index, need at least 3", pairs, options.estimate_name,
                       options.ground_truth_name);
  const TimestampNs offset = options.association.offset;
  const bool overlap =
      estimate.front().t + offset <= ground_truth.back().t && estimate.back().t + offset >= ground_truth.front().t;
  std::string message = fmt::format(
      "only {} pose{} of {} overlap{} the ground truth within --max-dt {} s, need at least 3 (ground truth {}, "
      "estimate {}{})",
      pairs, pairs == 1 ? "" : "s", options.estimate_name, pairs == 1 ? "s" : "", toSeconds(options.association.max_dt),
      timeRange(ground_truth), timeRange(estimate),
      offset != 0 ? fmt::format(", shifted by --offset {} s", toSeconds(offset)) : std::string());
  if (!overlap)
    message +=
        ": the time ranges do not overlap; check that both files use the same clock in seconds (or give "
        "--offset)";
  else
    message += ": the time ranges overlap, but few poses are that close in time; check the files' time stamps";
  return message;
}

}  // namespace

EvaluationResult evaluateTrajectory(const Trajectory& ground_truth, const Trajectory& estimate,
                                    const EvaluationOptions& options) {
  EvaluationResult result;
  result.ground_truth_poses = ground_truth.size();
  result.estimate_poses = estimate.size();
  result.pairs = options.pair_by_index ? associateByIndex(ground_truth, estimate)
                                       : associateByTime(ground_truth, estimate, options.association);
  if (result.pairs.size() < 3)
    throw std::invalid_argument(tooFewPairs(ground_truth, estimate, result.pairs.size(), options));

  std::vector<Eigen::Vector3d> est_positions;
  std::vector<Eigen::Vector3d> gt_positions;
  est_positions.reserve(result.pairs.size());
  gt_positions.reserve(result.pairs.size());
  for (const auto& [i, j] : result.pairs) {
    gt_positions.push_back(ground_truth[i].p);
    est_positions.push_back(estimate[j].p);
  }
  result.alignment = alignPositions(est_positions, gt_positions, options.alignment);

  result.ground_truth.reserve(result.pairs.size());
  result.estimate_aligned.reserve(result.pairs.size());
  for (const auto& [i, j] : result.pairs) {
    result.ground_truth.push_back(ground_truth[i]);
    StampedPose aligned = estimate[j];
    aligned.p = result.alignment.apply(estimate[j].p);
    aligned.q = result.alignment.apply(estimate[j].q);
    result.estimate_aligned.push_back(aligned);
  }
  for (std::size_t k = 1; k < result.ground_truth.size(); ++k)
    result.ground_truth_path_length_m += (result.ground_truth[k].p - result.ground_truth[k - 1].p).norm();

  result.ate = absoluteErrors(result.ground_truth, result.estimate_aligned);
  // Huge coordinates (1e300) or a degenerate fit overflow the alignment or the squares: an ATE of
  // inf or nan is not a result.
  const auto finite = [](const std::vector<double>& v) {
    return std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
  };
  const bool finite_alignment = result.alignment.rotation.allFinite() && result.alignment.translation.allFinite() &&
                                std::isfinite(result.alignment.scale);
  if (!finite_alignment || !finite(result.ate.translation_m) || !finite(result.ate.rotation_deg))
    throw std::invalid_argument(fmt::format("the ATE of {} against {} is not finite{}: are the coordinates metres?",
                                            options.estimate_name, options.ground_truth_name,
                                            finite_alignment ? "" : " (the alignment overflowed)"));
  result.ate_translation = computeStatistics(result.ate.translation_m);
  result.ate_rotation = computeStatistics(result.ate.rotation_deg);
  if (!std::isfinite(result.ate_translation.sse))
    throw std::invalid_argument(
        fmt::format("the ATE of {} against {} is not finite (its squares overflow): are the "
                    "coordinates metres?",
                    options.estimate_name, options.ground_truth_name));
  std::vector<Eigen::Vector3d> residuals;
  residuals.reserve(result.ground_truth.size());
  for (std::size_t k = 0; k < result.ground_truth.size(); ++k)
    residuals.push_back(result.ground_truth[k].p - result.estimate_aligned[k].p);
  const RotationConditioning conditioning =
      rotationConditioning(gt_positions, residuals, result.ate_translation.sse, options.alignment);
  result.alignment_spread_m = conditioning.spread_m;
  result.alignment_residual_sigma_m = conditioning.residual_sigma_m;
  result.alignment_correlated_poses = conditioning.correlation_poses;
  result.alignment_rotation_uncertainty_deg = conditioning.uncertainty_deg;
  result.alignment_rotation_undetermined =
      options.alignment != AlignmentKind::kNone &&
      result.alignment_rotation_uncertainty_deg > kMaxAlignmentRotationUncertaintyDeg;

  result.rpe = relativeErrors(result.ground_truth, result.estimate_aligned, options.rpe);
  if (!result.rpe.translation_m.empty()) {
    result.rpe_translation = computeStatistics(result.rpe.translation_m);
    result.rpe_rotation = computeStatistics(result.rpe.rotation_deg);
  }
  return result;
}

}  // namespace supervins::eval
