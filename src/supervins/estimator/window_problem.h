#pragma once
// The problem builder of the sliding window: packs the window state into Ceres parameter blocks
// (VINS-Fusion's para_* arrays), builds one optimisation from them (IMU factors, inverse-depth
// reprojection factors, the marginalisation prior, the pose manifold), solves it and unpacks
// the result into the state; and keeps the marginalisation prior up to date as frames leave
// (which factors go into it, first-estimate Jacobians, the slot shift of its blocks).
//
// The prior holds raw pointers into the parameter blocks, so both live here: the blocks of a
// slot stay where they are between optimisations and the prior is re-pointed when slots move.

#include <array>
#include <memory>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include <ceres/loss_function.h>
#include <ceres/problem.h>

#include "supervins/estimator/estimator_config.h"
#include "supervins/estimator/feature_manager.h"
#include "supervins/estimator/marginalization.h"
#include "supervins/estimator/pose_manifold.h"
#include "supervins/estimator/sliding_window_estimator.h"
#include "supervins/estimator/window_state.h"

namespace supervins {

/// The parameter blocks of one window problem and the packing to and from the window state.
struct WindowParameters {
  explicit WindowParameters(int capacity) : pose(capacity), speed_bias(capacity) {}

  std::vector<std::array<double, 7>> pose;        ///< per slot: p, q (x, y, z, w) of T_world_body
  std::vector<std::array<double, 9>> speed_bias;  ///< per slot: v, ba, bg
  std::array<std::array<double, 7>, 2> extrinsic{};  ///< per camera: T_body_cam
  std::array<double, 1> td{};
  std::vector<double> lambda;               ///< inverse depths of the usable tracks
  std::vector<std::size_t> lambda_track;    ///< lambda[i] belongs to features.tracks()[lambda_track[i]]

  /// The state's slots 0 .. count-1, its calibration and the usable tracks' inverse depths.
  void pack(const WindowState& state, const FeatureManager& features, int num_cameras);
  /// Back into the state. With `hold_gauge` (VIO), the oldest frame keeps its yaw and position
  /// from before the solve (VINS-Fusion's double2vector), so that the window does not drift
  /// through the null space of the IMU problem.
  void unpack(WindowState& state, FeatureManager& features, int num_cameras, bool hold_gauge) const;

  /// Where a pose or speed-bias block of slot k > from lands when the slots above `from` move
  /// down by one (`count` slots in use); any other block stays.
  double* shiftedBlock(double* block, int from, int count);
};

class WindowProblem {
 public:
  /// `config` must outlive the problem.
  explicit WindowProblem(const EstimatorConfig& config);

  /// Packs the state, solves the window (at most `max_iterations` / `max_seconds` when given,
  /// else the configured budget, 80 % of it when a marginalisation follows), unpacks and
  /// re-integrates the intervals whose biases moved. Returns the solver's iteration count.
  int solve(WindowState& state, FeatureManager& features, bool marginalising_old, int max_iterations = -1,
            double max_seconds = -1.0);

  /// Marginalises the oldest frame into the prior: its IMU factor, the prior's blocks of it and
  /// every visual factor of the tracks anchored in it, with their inverse depths.
  void marginaliseOldest(WindowState& state, FeatureManager& features);
  /// The second newest frame leaves: its visual measurements are dropped; the prior is only
  /// re-marginalised if it touches that frame.
  void marginaliseSecondNewest(WindowState& state, FeatureManager& features);

  /// The initial prior: the oldest frame's biases around their current estimates.
  void setBiasPrior(const WindowState& state, const FeatureManager& features);

  /// Forgets the prior and closes the extrinsics again (a new window).
  void reset();

  PriorInspection inspectPrior() const;

 private:
  void addStateBlocks(ceres::Problem& problem, const WindowState& state);
  void addImuFactors(ceres::Problem& problem, const WindowState& state);
  void addVisualFactors(ceres::Problem& problem, const FeatureManager& features);
  void addPriorOnBlocksLeaving(const std::vector<const double*>& leaving);
  void marginaliseAtFirstEstimates();

  const EstimatorConfig* config_;
  Eigen::Vector3d gravity_;
  double sqrt_info_ = 1.0;
  PoseManifold pose_manifold_;
  std::unique_ptr<ceres::HuberLoss> huber_;
  WindowParameters parameters_;
  MarginalizationPrior prior_;
  Marginalizer marginalizer_;
  std::vector<std::pair<double*, Eigen::VectorXd>> fej_saved_;  // current values while linearising at x0
  std::vector<char> touched_;
  /// Extrinsics are estimated from the first full window in motion on (VINS).
  bool extrinsic_open_ = false;
};

}  // namespace supervins
