#include "supervins/loop/pose_graph.h"

#include <algorithm>
#include <limits>
#include <memory>
#include <numbers>

#include <ceres/autodiff_cost_function.h>
#include <ceres/loss_function.h>
#include <ceres/problem.h>
#include <ceres/solver.h>
#include <fmt/format.h>

#include "supervins/loop/angle_manifold.h"

namespace supervins::loop {

namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;

// VINS-Fusion's FourDOFError, whitened: the relative position in node i's frame (its yaw from
// the variables, its pitch and roll from the VIO) and the relative yaw, against the measured.
struct FourDofResidual {
  /// `sqrt_information`: S with S^T S = covariance^-1 (diagonal 1/sigma for fixed sigmas).
  FourDofResidual(const PoseGraphEdge& edge, double pitch_i, double roll_i, const Eigen::Matrix4d& sqrt_info)
      : measured_position(edge.relative_position),
        measured_yaw(edge.relative_yaw),
        pitch(pitch_i),
        roll(roll_i),
        sqrt_information(sqrt_info) {}

  template <typename T>
  bool operator()(const T* yaw_i, const T* p_i, const T* yaw_j, const T* p_j, T* residual) const {
    const Eigen::Matrix<T, 3, 3> R_i = rotationFromYawPitchRoll(yaw_i[0], T(pitch), T(roll));
    const Eigen::Matrix<T, 3, 1> d(p_j[0] - p_i[0], p_j[1] - p_i[1], p_j[2] - p_i[2]);
    const Eigen::Matrix<T, 3, 1> relative = R_i.transpose() * d;
    Eigen::Matrix<T, 4, 1> error;
    for (int k = 0; k < 3; ++k) error[k] = relative[k] - T(measured_position[k]);
    error[3] = normalizeAngle(yaw_j[0] - yaw_i[0] - T(measured_yaw));
    Eigen::Map<Eigen::Matrix<T, 4, 1>>{residual} = sqrt_information.cast<T>() * error;
    return true;
  }

  Eigen::Vector3d measured_position;
  double measured_yaw;
  double pitch, roll;
  Eigen::Matrix4d sqrt_information;
};

Eigen::Matrix4d diagonalCovariance(double sigma_t, double sigma_yaw) {
  Eigen::Vector4d v(sigma_t * sigma_t, sigma_t * sigma_t, sigma_t * sigma_t, sigma_yaw * sigma_yaw);
  return v.asDiagonal();
}

// S with S^T S = covariance^-1.
Eigen::Matrix4d sqrtInformation(const Eigen::Matrix4d& covariance) {
  const Eigen::Matrix4d information = covariance.inverse();
  return Eigen::LLT<Eigen::Matrix4d>(0.5 * (information + information.transpose())).matrixU();
}

// The edge's error at the graph's current estimates: [position, yaw] now minus measured.
Eigen::Vector4d edgeError(const PoseGraphEdge& e, const Eigen::Vector3d& relative_now, double relative_yaw_now) {
  Eigen::Vector4d error;
  error << relative_now - e.relative_position, normalizeAngle(relative_yaw_now - e.relative_yaw);
  return error;
}

PoseGraphEdge relativeEdge(NodeIndex i, NodeIndex j, const Eigen::Isometry3d& T_w_i, const Eigen::Isometry3d& T_i_j,
                           bool loop) {
  PoseGraphEdge e;
  e.from = i;
  e.to = j;
  e.loop = loop;
  e.relative_position = T_i_j.translation();
  const Eigen::Matrix3d R_w_j = T_w_i.linear() * T_i_j.linear();
  e.relative_yaw = normalizeAngle(yawPitchRoll(R_w_j).yaw - yawPitchRoll(T_w_i.linear()).yaw);
  return e;
}

}  // namespace

Eigen::Isometry3d PoseGraphNode::pose() const {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = rotationFromYawPitchRoll(yaw, pitch, roll);
  T.translation() = position;
  return T;
}

NodeIndex PoseGraph::addNode(TimestampNs t, int session, const Eigen::Isometry3d& T_world_body_vio, bool fixed) {
  const auto index = static_cast<NodeIndex>(nodes_.size());
  PoseGraphNode node;
  node.t = t;
  node.session = session;
  node.fixed = fixed;
  node.T_world_body_vio = T_world_body_vio;
  const YawPitchRoll vio = yawPitchRoll(T_world_body_vio.linear());
  node.pitch = vio.pitch;
  node.roll = vio.roll;
  const Eigen::Isometry3d corrected = fixed ? T_world_body_vio : drift(session).apply(T_world_body_vio);
  node.position = corrected.translation();
  node.yaw = yawPitchRoll(corrected.linear()).yaw;
  nodes_.push_back(node);
  if (static_cast<std::size_t>(session) >= drift_.size()) drift_.resize(static_cast<std::size_t>(session) + 1);

  // Sequential edges: the VIO's relative pose to the previous keyframes of the session.
  int added = 0;
  for (NodeIndex i = index; i-- > 0 && added < config_.sequential_edges;) {
    if (nodes_[i].session != session) continue;
    const Eigen::Isometry3d& T_w_i = nodes_[i].T_world_body_vio;
    edges_.push_back(relativeEdge(i, index, T_w_i, T_w_i.inverse() * T_world_body_vio, false));
    ++added;
  }
  return index;
}

std::optional<std::string> PoseGraph::implausibleLoop(NodeIndex candidate, NodeIndex query,
                                                      const Eigen::Isometry3d& T_candidate_query,
                                                      const std::optional<Eigen::Matrix4d>& covariance) const {
  const PoseGraphNode& c = nodes_[candidate];
  const PoseGraphNode& q = nodes_[query];
  // The loop's drift is measured from the last place the query's session was tied down: the
  // candidate itself within one session, otherwise the session's latest loop before `query`.
  NodeIndex reference = candidate;
  if (c.session != q.session) {
    if (!sessionAnchored(q.session)) return std::nullopt;  // relocalisation
    reference = query;                                     // no earlier loop: only the minimum allowance
    for (const PoseGraphEdge& e : edges_) {
      if (!e.loop || e.rejected || e.to >= query || nodes_[e.to].session != q.session) continue;
      reference = reference == query ? e.to : std::max(reference, e.to);
    }
  }
  double travelled = 0.0;
  const NodeIndex from = std::min(reference, query);
  NodeIndex previous = from;
  for (NodeIndex i = from + 1; i <= std::max(reference, query); ++i) {
    if (nodes_[i].session != q.session) continue;
    travelled += (nodes_[i].T_world_body_vio.translation() - nodes_[previous].T_world_body_vio.translation()).norm();
    previous = i;
  }
  const Eigen::Isometry3d measured = c.pose() * T_candidate_query;
  const Eigen::Isometry3d estimated = q.pose();
  const double correction_m = (measured.translation() - estimated.translation()).norm();
  const double correction_yaw_deg =
      std::abs(normalizeAngle(yawPitchRoll(measured.linear()).yaw - yawPitchRoll(estimated.linear()).yaw)) / kDegToRad;
  const double allowed_m = config_.min_drift_allowance_m + config_.max_drift_fraction * travelled;
  if (correction_m > allowed_m) {
    return fmt::format("it would need {:.2f} m of drift over {:.1f} m travelled (at most {:.2f} m)", correction_m,
                       travelled, allowed_m);
  }
  if (correction_yaw_deg > config_.max_drift_yaw_deg) {
    return fmt::format("it would need {:.1f} deg of yaw drift (at most {:.1f})", correction_yaw_deg,
                       config_.max_drift_yaw_deg);
  }
  if (config_.consistency_chi2 > 0.0 && covariance && c.session == q.session) {
    // Since the graph was last tied down near here: the latest loop's query before this one
    // (its neighbourhood is already where the loops put it), else the candidate.
    NodeIndex since = candidate;
    for (const PoseGraphEdge& e : edges_) {
      if (e.loop && !e.rejected && e.to < query && e.to > since && nodes_[e.to].session == q.session) since = e.to;
    }
    double since_travelled = 0.0;
    for (NodeIndex i = since + 1, prev = since; i <= query; ++i) {
      if (nodes_[i].session != q.session) continue;
      since_travelled += (nodes_[i].T_world_body_vio.translation() - nodes_[prev].T_world_body_vio.translation()).norm();
      prev = i;
    }
    PoseGraphEdge loop;
    loop.has_covariance = true;
    loop.covariance = *covariance;
    const double sigma_t = config_.consistency_drift_fraction * since_travelled;
    const double sigma_yaw = config_.consistency_drift_yaw_deg_per_m * since_travelled * kDegToRad;
    const Eigen::Matrix4d total = loopEdgeCovariance(loop) + diagonalCovariance(sigma_t, sigma_yaw);
    const PoseGraphEdge now = relativeEdge(candidate, query, c.pose(), c.pose().inverse() * q.pose(), true);
    const PoseGraphEdge measured_edge = relativeEdge(candidate, query, c.pose(), T_candidate_query, true);
    const Eigen::Vector4d error = edgeError(measured_edge, now.relative_position, now.relative_yaw);
    const double chi2 = error.dot(total.ldlt().solve(error));
    if (!(chi2 <= config_.consistency_chi2)) {
      return fmt::format("its correction ({:.3f} m, {:.2f} deg) disagrees with the graph: chi2 {:.1f} > {:.1f} "
                         "(drift allowance {:.3f} m over {:.1f} m)",
                         error.head<3>().norm(), std::abs(error[3]) / kDegToRad, chi2, config_.consistency_chi2,
                         sigma_t, since_travelled);
    }
  }
  return std::nullopt;
}

void PoseGraph::addLoopEdge(NodeIndex candidate, NodeIndex query, const Eigen::Isometry3d& T_candidate_query,
                            const std::optional<Eigen::Matrix4d>& covariance) {
  PoseGraphEdge e = relativeEdge(candidate, query, nodes_[candidate].pose(), T_candidate_query, true);
  if (covariance) {
    e.has_covariance = true;
    e.covariance = *covariance;
  }
  edges_.push_back(e);
}

Eigen::Matrix4d PoseGraph::loopEdgeCovariance(const PoseGraphEdge& edge) const {
  if (!config_.loop_covariance || !edge.has_covariance)
    return diagonalCovariance(config_.loop_translation_sigma_m, config_.loop_yaw_sigma_deg * kDegToRad);
  return edge.covariance +
         diagonalCovariance(config_.loop_min_translation_sigma_m, config_.loop_min_yaw_sigma_deg * kDegToRad);
}

std::size_t PoseGraph::loopEdgeCount() const {
  return static_cast<std::size_t>(
      std::count_if(edges_.begin(), edges_.end(), [](const PoseGraphEdge& e) { return e.loop && !e.rejected; }));
}

FourDofTransform PoseGraph::drift(int session) const {
  if (session < 0 || static_cast<std::size_t>(session) >= drift_.size()) return {};
  return drift_[static_cast<std::size_t>(session)];
}

bool PoseGraph::sessionAnchored(int session) const {
  for (const PoseGraphEdge& e : edges_) {
    if (!e.loop || e.rejected) continue;
    const PoseGraphNode& a = nodes_[e.from];
    const PoseGraphNode& b = nodes_[e.to];
    if ((a.session == session && !a.fixed && b.fixed) || (b.session == session && !b.fixed && a.fixed)) return true;
  }
  return false;
}

PoseGraphSummary PoseGraph::optimize() {
  PoseGraphSummary summary;
  // Where the VIO and the previous optimisation put the nodes: every solve starts from here.
  std::vector<std::pair<Eigen::Vector3d, double>> start(nodes_.size());
  for (std::size_t i = 0; i < nodes_.size(); ++i) start[i] = {nodes_[i].position, nodes_[i].yaw};
  const auto restart = [&] {
    for (std::size_t i = 0; i < nodes_.size(); ++i) {
      nodes_[i].position = start[i].first;
      nodes_[i].yaw = start[i].second;
    }
  };
  while (loopEdgeCount() > 0 && solve(summary)) {
    if (worstSequentialResidual() <= 1.0 ||
        summary.rejected_loops >= config_.max_rejected_loops) {
      break;
    }
    // A loop bent the graph: find the one whose absence explains the rest best.
    PoseGraphEdge* culprit = nullptr;
    double best_cost = std::numeric_limits<double>::infinity();
    for (PoseGraphEdge& e : edges_) {
      if (!e.loop || e.rejected) continue;
      e.rejected = true;
      restart();
      PoseGraphSummary trial;
      if (loopEdgeCount() == 0 || !solve(trial)) trial.final_cost = 0.0;
      if (trial.final_cost < best_cost) {
        best_cost = trial.final_cost;
        culprit = &e;
      }
      e.rejected = false;
    }
    if (culprit == nullptr) break;
    culprit->rejected = true;
    ++summary.rejected_loops;
    restart();
  }
  if (summary.optimised) updateDrifts();
  return summary;
}

double PoseGraph::worstSequentialResidual() const {
  const double gate_yaw = config_.sequential_gate_deg * kDegToRad;
  double worst = 0.0;
  for (const PoseGraphEdge& e : edges_) {
    if (e.loop) continue;
    const Eigen::Isometry3d T_i = nodes_[e.from].pose();
    const PoseGraphEdge now = relativeEdge(e.from, e.to, T_i, T_i.inverse() * nodes_[e.to].pose(), false);
    worst = std::max({worst, (now.relative_position - e.relative_position).norm() / config_.sequential_gate_m,
                      std::abs(normalizeAngle(now.relative_yaw - e.relative_yaw)) / gate_yaw});
  }
  return worst;
}

bool PoseGraph::solve(PoseGraphSummary& summary) {
  const std::size_t n = nodes_.size();
  summary.variable_nodes = 0;
  summary.residuals = 0;

  // Per session: the first node that may move, and whether that node holds the gauge.
  const std::size_t sessions = drift_.size();
  constexpr NodeIndex kNone = std::numeric_limits<NodeIndex>::max();
  std::vector<NodeIndex> first_variable(sessions, kNone);
  std::vector<bool> gauge_node(sessions, false);
  for (std::size_t s = 0; s < sessions; ++s) {
    const int session = static_cast<int>(s);
    if (sessionAnchored(session)) {
      for (NodeIndex i = 0; i < n; ++i) {
        if (nodes_[i].session == session && !nodes_[i].fixed) {
          first_variable[s] = i;
          break;
        }
      }
      continue;
    }
    for (const PoseGraphEdge& e : edges_) {
      if (e.loop && !e.rejected && nodes_[e.from].session == session && nodes_[e.to].session == session &&
          !nodes_[e.from].fixed) {
        first_variable[s] = std::min({first_variable[s], e.from, e.to});
        gauge_node[s] = true;
      }
    }
  }
  const auto variable = [&](NodeIndex i) {
    const PoseGraphNode& node = nodes_[i];
    const auto s = static_cast<std::size_t>(node.session);
    if (node.fixed || s >= first_variable.size() || first_variable[s] == kNone || i < first_variable[s]) return false;
    return !(gauge_node[s] && i == first_variable[s]);
  };

  std::vector<double> yaw(n);
  std::vector<Eigen::Vector3d> position(n);
  for (std::size_t i = 0; i < n; ++i) {
    yaw[i] = nodes_[i].yaw;
    position[i] = nodes_[i].position;
  }
  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  AngleManifold angle_manifold;
  ceres::CauchyLoss cauchy(config_.loop_robust_sigmas);
  std::vector<bool> in_problem(n, false);
  std::size_t loop_residuals = 0;  // for the linear solver's choice
  const auto addBlocks = [&](NodeIndex i) {
    if (in_problem[i]) return;
    in_problem[i] = true;
    problem.AddParameterBlock(&yaw[i], 1, &angle_manifold);
    problem.AddParameterBlock(position[i].data(), 3);
    if (!variable(i)) {
      problem.SetParameterBlockConstant(&yaw[i]);
      problem.SetParameterBlockConstant(position[i].data());
    } else {
      ++summary.variable_nodes;
    }
  };
  for (const PoseGraphEdge& e : edges_) {
    if (e.rejected || (!variable(e.from) && !variable(e.to))) continue;
    addBlocks(e.from);
    addBlocks(e.to);
    const Eigen::Matrix4d covariance =
        e.loop ? loopEdgeCovariance(e) : diagonalCovariance(config_.translation_sigma_m, config_.yaw_sigma_deg * kDegToRad);
    auto* cost = new ceres::AutoDiffCostFunction<FourDofResidual, 4, 1, 3, 1, 3>(
        new FourDofResidual(e, nodes_[e.from].pitch, nodes_[e.from].roll, sqrtInformation(covariance)));
    ceres::LossFunction* loss = e.loop && config_.loop_robust_sigmas > 0.0 ? &cauchy : nullptr;
    problem.AddResidualBlock(cost, loss, &yaw[e.from], position[e.from].data(), &yaw[e.to], position[e.to].data());
    ++summary.residuals;
    if (e.loop) ++loop_residuals;
  }
  if (summary.variable_nodes == 0) return false;

  using LinearSolver = PoseGraphConfig::LinearSolver;
  summary.iterative =
      config_.linear_solver == LinearSolver::kConjugateGradients ||
      (config_.linear_solver == LinearSolver::kAuto && summary.variable_nodes >= config_.iterative_min_nodes &&
       static_cast<double>(loop_residuals) >= config_.iterative_min_loops_per_node * summary.variable_nodes);
  ceres::Solver::Options options;
  if (summary.iterative) {
    options.linear_solver_type = ceres::CGNR;
    options.preconditioner_type = ceres::JACOBI;
  } else {
    options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  }
  options.max_num_iterations = config_.max_iterations;
  options.num_threads = 1;  // the other core runs the VIO
  options.logging_type = ceres::SILENT;
  ceres::Solver::Summary solver_summary;
  ceres::Solve(options, &problem, &solver_summary);
  summary.optimised = true;
  summary.iterations += static_cast<int>(solver_summary.iterations.size());
  summary.initial_cost = solver_summary.initial_cost;
  summary.final_cost = solver_summary.final_cost;
  summary.converged = solver_summary.termination_type == ceres::CONVERGENCE;

  for (std::size_t i = 0; i < n; ++i) {
    if (!in_problem[i]) continue;
    nodes_[i].yaw = normalizeAngle(yaw[i]);
    nodes_[i].position = position[i];
  }
  return true;
}

void PoseGraph::updateDrifts() {
  std::vector<bool> seen(drift_.size(), false);
  for (std::size_t i = nodes_.size(); i-- > 0;) {
    const auto s = static_cast<std::size_t>(nodes_[i].session);
    if (seen[s]) continue;
    seen[s] = true;
    drift_[s] = FourDofTransform::between(nodes_[i].T_world_body_vio, nodes_[i].pose());
  }
}

void PoseGraph::adopt(const PoseGraph& optimised) {
  const std::size_t known = std::min(optimised.nodes_.size(), nodes_.size());
  for (std::size_t i = 0; i < known; ++i) {
    nodes_[i].yaw = optimised.nodes_[i].yaw;
    nodes_[i].position = optimised.nodes_[i].position;
  }
  for (std::size_t s = 0; s < std::min(drift_.size(), optimised.drift_.size()); ++s) drift_[s] = optimised.drift_[s];
  // Edges are only ever appended: the copy's are a prefix of ours.
  for (std::size_t e = 0; e < std::min(edges_.size(), optimised.edges_.size()); ++e)
    edges_[e].rejected = optimised.edges_[e].rejected;
  for (std::size_t i = known; i < nodes_.size(); ++i) {
    PoseGraphNode& node = nodes_[i];
    if (node.fixed) continue;
    const Eigen::Isometry3d corrected = drift(node.session).apply(node.T_world_body_vio);
    node.position = corrected.translation();
    node.yaw = yawPitchRoll(corrected.linear()).yaw;
  }
}

void PoseGraph::transformSession(int session, const FourDofTransform& correction) {
  for (PoseGraphNode& node : nodes_) {
    if (node.session != session || node.fixed) continue;
    const Eigen::Isometry3d moved = correction.apply(node.pose());
    node.position = moved.translation();
    node.yaw = yawPitchRoll(moved.linear()).yaw;
  }
  if (static_cast<std::size_t>(session) >= drift_.size()) drift_.resize(static_cast<std::size_t>(session) + 1);
  FourDofTransform& d = drift_[static_cast<std::size_t>(session)];
  d.translation = yawRotation(correction.yaw) * d.translation + correction.translation;
  d.yaw = normalizeAngle(d.yaw + correction.yaw);
}

PoseGraph PoseGraph::fromParts(PoseGraphConfig config, std::vector<PoseGraphNode> nodes,
                               std::vector<PoseGraphEdge> edges) {
  PoseGraph graph(config);
  graph.nodes_ = std::move(nodes);
  graph.edges_ = std::move(edges);
  int max_session = 0;
  for (const auto& node : graph.nodes_) max_session = std::max(max_session, node.session);
  graph.drift_.resize(static_cast<std::size_t>(max_session) + 1);
  graph.updateDrifts();
  return graph;
}

}  // namespace supervins::loop
