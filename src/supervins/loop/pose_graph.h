#pragma once
// The 4-DoF pose graph (x, y, z, yaw) of VINS-Fusion: one node per keyframe, sequential edges
// to the previous few keyframes of the same session (their relative pose as the VIO measured
// it) and loop edges (the relative pose geometric verification measured). Roll and pitch stay
// at the VIO's values. A plain value type, optimised synchronously; loop_closure.h runs it in a
// thread on a copy and merges the result back with `adopt`.
//
// What is optimised (as VINS-Fusion): a session whose loops are all within itself keeps every
// keyframe before its earliest looped keyframe as it is, and holds that keyframe fixed (the
// gauge). A session linked by a loop to a fixed map is free from its first keyframe: the map
// holds the gauge.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "supervins/common/time.h"
#include "supervins/loop/four_dof.h"

namespace supervins::loop {

using NodeIndex = std::uint32_t;

struct PoseGraphConfig {
  /// Each keyframe gets a sequential edge to this many predecessors (VINS-Fusion: 4).
  int sequential_edges = 4;
  /// Standard deviations that whiten the sequential residuals (VINS-Fusion weighs 10 deg of
  /// yaw like 1 m; these keep that ratio). 5 mm per edge (keyframes 0.2-1 m apart): what the
  /// VIO's relative poses are good to on the simulator's EuRoC motions, where it drifts 1-4 cm
  /// over 60-90 s. Looser sequential edges let the loops' own errors (2-10 cm from PnP on
  /// 12-30 points) drag a good VIO: at 0.1 m the loop-corrected ATE was 0.83-1.15x the VIO's
  /// on V1_02 motion, at 5 mm 0.62-0.70x (docs/benchmarks.md, "Loop recall (issue 20)").
  double translation_sigma_m = 0.005;
  double yaw_sigma_deg = 0.05;
  /// Loop edges without a covariance (or with loop_covariance off) get fixed sigmas 10x tighter
  /// than a sequential edge's. A loop measures the accumulated drift at once, while the
  /// errors of the sequential edges are correlated (bias-driven drift), so white noise per
  /// edge underrates the loop: with equal weights, 4 sequential edges per keyframe keep ~20 %
  /// of the drift of a 120-keyframe loop uncorrected (tests/loop/test_pose_graph.cpp).
  double loop_translation_sigma_m = 0.0005;
  double loop_yaw_sigma_deg = 0.005;
  /// Loop edges that carry a covariance (PnP's, geometric_verifier.h) are whitened by it
  /// instead of the fixed sigmas above, with these floors added (as variances) for what the
  /// PnP covariance cannot see (the candidate's own 3D points are not exact). Off: every loop
  /// edge gets the fixed sigmas.
  bool loop_covariance = true;
  double loop_min_translation_sigma_m = 0.0;
  double loop_min_yaw_sigma_deg = 0.0;
  /// Cauchy kernel on the loop residuals at this many (whitened) sigmas; 0: none.
  double loop_robust_sigmas = 0.0;
  /// Chi-square consistency of a new loop with the graph's current estimate (implausibleLoop):
  /// its correction, whitened by the loop's covariance plus the drift the VIO may have
  /// accumulated since the graph was last tied down (`consistency_drift_fraction` of the
  /// distance travelled per axis, `consistency_drift_yaw_deg_per_m` of yaw), must stay below
  /// this (4 degrees of freedom; 18.5 = p 0.999). 0: off.
  double consistency_chi2 = 0.0;
  double consistency_drift_fraction = 0.01;
  double consistency_drift_yaw_deg_per_m = 0.1;
  /// A wrong loop that passed verification bends the graph: after a solve, a sequential edge
  /// that is more than `sequential_gate_m` or `sequential_gate_deg` off the VIO's relative
  /// pose between two nearby keyframes means a loop forced it. Then each loop edge is left
  /// out in turn and the one whose removal leaves the lowest cost is switched off, up to
  /// `max_rejected_loops` times per optimisation. (No robust loss by default: with one loop per
  /// revisit, a Huber kernel would leave part of the drift uncorrected.)
  double sequential_gate_m = 0.5;
  double sequential_gate_deg = 5.0;
  int max_rejected_loops = 3;
  /// A new loop must be explainable by VIO drift: the correction it asks for may be at most
  /// this much plus `max_drift_fraction` of the distance travelled since the keyframe it
  /// relates to (VIO drifts ~1 % of distance; 10 % leaves a wide margin), and at most
  /// `max_drift_yaw_deg` of yaw. The first loop into a map is exempt (it relocalises).
  double min_drift_allowance_m = 0.5;
  double max_drift_fraction = 0.1;
  double max_drift_yaw_deg = 10.0;
  int max_iterations = 50;
  /// The linear solver of each Gauss-Newton step. Sparse Cholesky is exact and fastest while
  /// loop edges are few, but loops across many laps of a path fill its factor in: re-solving
  /// 4,000 keyframes with 1,560 loops took 2.9 s with it against 0.26 s with conjugate
  /// gradients (CGNR, Jacobi preconditioner), which in turn needs 29 steps and 8.7 s on a
  /// 3,000-keyframe chain closed by 5 loops where Cholesky needs 0.24 s; at one loop per 10
  /// keyframes they break even near 2,000 keyframes (bench_loop BM_PoseGraph*, table in
  /// docs/benchmarks.md, "A 30-minute looping run"). Auto: conjugate gradients from
  /// `iterative_min_nodes` variable nodes with at least `iterative_min_loops_per_node` loop
  /// edges per variable node, Cholesky otherwise.
  enum class LinearSolver { kAuto, kSparseCholesky, kConjugateGradients };
  LinearSolver linear_solver = LinearSolver::kAuto;
  int iterative_min_nodes = 1000;
  double iterative_min_loops_per_node = 0.2;
};

struct PoseGraphNode {
  TimestampNs t = 0;
  int session = 1;
  /// Keyframes of a loaded map: never moved.
  bool fixed = false;
  /// As the VIO estimated it when the keyframe was made; never changes.
  Eigen::Isometry3d T_world_body_vio = Eigen::Isometry3d::Identity();
  /// Current estimate: position and yaw are the variables, pitch and roll the VIO's.
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  double yaw = 0.0;
  double pitch = 0.0;
  double roll = 0.0;

  Eigen::Isometry3d pose() const;
};

struct PoseGraphEdge {
  NodeIndex from = 0;  ///< i: the relative pose is expressed in its frame
  NodeIndex to = 0;    ///< j
  /// R_i^T (p_j - p_i) with R_i = ypr(yaw_i, pitch_i, roll_i), and yaw_j - yaw_i.
  Eigen::Vector3d relative_position = Eigen::Vector3d::Zero();
  double relative_yaw = 0.0;
  bool loop = false;
  /// Loop edges measured by PnP: the covariance of [relative_position, relative_yaw]
  /// (PoseGraphConfig::loop_covariance).
  bool has_covariance = false;
  Eigen::Matrix4d covariance = Eigen::Matrix4d::Identity();
  /// Switched off when the optimisation found it inconsistent with the other loops.
  bool rejected = false;
};

struct PoseGraphSummary {
  bool optimised = false;  ///< false when there was nothing to do (no loop edge)
  int variable_nodes = 0;
  int residuals = 0;
  int iterations = 0;
  int rejected_loops = 0;  ///< loop edges switched off by this optimisation
  double initial_cost = 0.0;
  double final_cost = 0.0;
  bool converged = false;
  bool iterative = false;  ///< solved with conjugate gradients (PoseGraphConfig::linear_solver)
};

class PoseGraph {
 public:
  explicit PoseGraph(PoseGraphConfig config = {}) : config_(config) {}

  /// Adds a keyframe with its VIO pose; its estimate starts at the session's current drift
  /// correction applied to the VIO pose. Connects it to its predecessors in the session.
  NodeIndex addNode(TimestampNs t, int session, const Eigen::Isometry3d& T_world_body_vio, bool fixed = false);
  /// Why a loop edge (the pose of `query` in the frame of `candidate`) cannot be drift, or
  /// nothing when it is plausible (see PoseGraphConfig).
  /// `covariance` (of [position, yaw] of the edge, as PoseGraphEdge) enables the chi-square
  /// consistency check.
  std::optional<std::string> implausibleLoop(NodeIndex candidate, NodeIndex query,
                                             const Eigen::Isometry3d& T_candidate_query,
                                             const std::optional<Eigen::Matrix4d>& covariance = std::nullopt) const;
  /// A loop edge: the pose of `query` in the frame of `candidate` (e.g. from PnP), with its
  /// covariance when known. Adds it unconditionally; callers check implausibleLoop first.
  void addLoopEdge(NodeIndex candidate, NodeIndex query, const Eigen::Isometry3d& T_candidate_query,
                   const std::optional<Eigen::Matrix4d>& covariance = std::nullopt);
  /// The covariance a loop edge is whitened with (its own plus the floors, or the fixed sigmas).
  Eigen::Matrix4d loopEdgeCovariance(const PoseGraphEdge& edge) const;

  /// Solves the graph (synchronously) and updates the estimates and the drift corrections.
  PoseGraphSummary optimize();

  /// Takes the estimates of `optimised` (a copy of this graph, optimised while this one kept
  /// growing): nodes it knows are copied, nodes added since are moved by its new drift.
  void adopt(const PoseGraph& optimised);

  /// Moves a whole session by `correction` (relocalisation into a map), drift included.
  void transformSession(int session, const FourDofTransform& correction);
  /// Whether a session is linked to a fixed node by a loop edge.
  bool sessionAnchored(int session) const;

  std::size_t size() const { return nodes_.size(); }
  const PoseGraphNode& node(NodeIndex i) const { return nodes_[i]; }
  const std::vector<PoseGraphNode>& nodes() const { return nodes_; }
  const std::vector<PoseGraphEdge>& edges() const { return edges_; }
  /// Loop edges in use (not rejected).
  std::size_t loopEdgeCount() const;
  /// Corrected pose of a keyframe.
  Eigen::Isometry3d pose(NodeIndex i) const { return nodes_[i].pose(); }
  /// Correction that maps the session's VIO poses to corrected ones (identity before a loop).
  FourDofTransform drift(int session) const;
  const PoseGraphConfig& config() const { return config_; }

  /// For map files: rebuild a graph from stored nodes, edges and drifts.
  static PoseGraph fromParts(PoseGraphConfig config, std::vector<PoseGraphNode> nodes,
                             std::vector<PoseGraphEdge> edges);

 private:
  void updateDrifts();
  /// One Ceres solve over the active edges; returns false when nothing can move.
  bool solve(PoseGraphSummary& summary);
  /// Largest error of a sequential edge at the current estimates, in units of the gate.
  double worstSequentialResidual() const;

  PoseGraphConfig config_;
  std::vector<PoseGraphNode> nodes_;
  std::vector<PoseGraphEdge> edges_;
  /// Per session (index = session id).
  std::vector<FourDofTransform> drift_;
};

}  // namespace supervins::loop
