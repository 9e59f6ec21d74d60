#include "supervins/sim/so3_spline.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <ceres/ceres.h>
#include <fmt/format.h>

#include "supervins/sim/spline_segment.h"
#include "supervins/sim/uniform_bspline.h"

namespace supervins::sim {

namespace {

const Eigen::Matrix4d& cumulativeBlend() {
  static const Eigen::Matrix4d kBlend = cumulativeBlendingMatrix<So3Spline::kOrder>();
  return kBlend;
}

/// Cumulative weights B~_1..3 (index 0 is always 1) or their u-derivative.
Eigen::Vector3d cumulativeWeights(double u, int derivative) {
  const Eigen::Vector4d w = cumulativeBlend().transpose() * powerVector<So3Spline::kOrder>(u, derivative);
  return w.tail<3>();
}

// Residual of one orientation sample: Log(R_measured^-1 R(t)) on the segment's four controls.
struct OrientationResidual {
  Eigen::Quaterniond measured_inverse;
  Eigen::Vector3d weights;

  template <typename T>
  bool operator()(const T* q0, const T* q1, const T* q2, const T* q3, T* residual) const {
    using Quaternion = Eigen::Quaternion<T>;
    const Quaternion c0{Eigen::Map<const Quaternion>{q0}}, c1{Eigen::Map<const Quaternion>{q1}},
        c2{Eigen::Map<const Quaternion>{q2}}, c3{Eigen::Map<const Quaternion>{q3}};
    const Quaternion q = So3Spline::evaluateSegment<T>(c0, c1, c2, c3, weights);
    const Eigen::Quaternion<T> error = measured_inverse.cast<T>() * q;
    Eigen::Map<Eigen::Matrix<T, 3, 1>> out(residual);
    out = so3::log(error);
    return true;
  }
};

Eigen::Quaterniond interpolateSamples(const std::vector<double>& times, const std::vector<Eigen::Quaterniond>& qs,
                                      double t) {
  if (t <= times.front()) return qs.front();
  if (t >= times.back()) return qs.back();
  const auto it = std::upper_bound(times.begin(), times.end(), t);
  const auto k = static_cast<std::size_t>(it - times.begin());
  const double a = (t - times[k - 1]) / (times[k] - times[k - 1]);
  return qs[k - 1].slerp(a, qs[k]);
}

}  // namespace

So3Spline::So3Spline(double t0, double dt, std::vector<Eigen::Quaterniond> control)
    : t0_(t0), dt_(dt), control_(std::move(control)) {
  if (!(dt_ > 0.0)) throw std::invalid_argument("So3Spline: knot spacing must be positive");
  if (control_.size() < static_cast<std::size_t>(kOrder))
    throw std::invalid_argument(fmt::format("So3Spline: needs at least {} control rotations", kOrder));
  for (auto& q : control_) q.normalize();
}

So3Spline::Derivatives So3Spline::evaluate(double t) const {
  const std::size_t segments = control_.size() - kOrder + 1;
  const SplineSegment seg = locateSegment(t, t0_, dt_, segments);
  const Eigen::Vector3d b = cumulativeWeights(seg.u, 0);
  const Eigen::Vector3d b1 = cumulativeWeights(seg.u, 1) / dt_;
  const Eigen::Vector3d b2 = cumulativeWeights(seg.u, 2) / (dt_ * dt_);
  Derivatives out;
  out.q = control_[seg.index];
  out.omega.setZero();
  out.omega_dot.setZero();
  // R = C_i A_1 A_2 A_3 with A_j = Exp(b_j d_j). For P_j = P_{j-1} A_j:
  //   omega_j = A_j^T omega_{j-1} + b_j' d_j
  //   omega_dot_j = A_j^T omega_dot_{j-1} + b_j'' d_j - (b_j' d_j) x (A_j^T omega_{j-1}).
  for (int j = 1; j < kOrder; ++j) {
    const Eigen::Quaterniond& prev = control_[seg.index + static_cast<std::size_t>(j) - 1];
    const Eigen::Quaterniond& next = control_[seg.index + static_cast<std::size_t>(j)];
    const Eigen::Vector3d d = so3::log(Eigen::Quaterniond(prev.conjugate() * next));
    const Eigen::Quaterniond a = so3::exp(Eigen::Vector3d(b[j - 1] * d));
    const Eigen::Matrix3d a_transpose = a.toRotationMatrix().transpose();
    const Eigen::Vector3d rotated_omega = a_transpose * out.omega;
    const Eigen::Vector3d rate = b1[j - 1] * d;
    out.omega_dot = a_transpose * out.omega_dot + b2[j - 1] * d - rate.cross(rotated_omega);
    out.omega = rotated_omega + rate;
    out.q = out.q * a;
  }
  out.q.normalize();
  return out;
}

Eigen::Quaterniond So3Spline::orientation(double t) const {
  return evaluate(t).q;
}
Eigen::Vector3d So3Spline::angularVelocity(double t) const {
  return evaluate(t).omega;
}
Eigen::Vector3d So3Spline::angularAcceleration(double t) const {
  return evaluate(t).omega_dot;
}

So3Spline So3Spline::fit(const std::vector<double>& times, const std::vector<Eigen::Quaterniond>& orientations,
                         double knot_spacing) {
  if (times.size() != orientations.size() || times.size() < 2)
    throw std::invalid_argument("So3Spline::fit: needs at least two samples with matching times");
  const double t0 = times.front();
  const double span = times.back() - t0;
  const auto segments = static_cast<std::size_t>(std::max(1.0, std::ceil(span / knot_spacing - 1e-9)));
  const std::size_t m = segments + kOrder - 1;

  // Control j shapes segments j-3 .. j, centred at t0 + (j - 1) dt: start it at the data there.
  std::vector<Eigen::Quaterniond> control(m);
  for (std::size_t j = 0; j < m; ++j)
    control[j] = interpolateSamples(times, orientations, t0 + (static_cast<double>(j) - 1.0) * knot_spacing);
  for (std::size_t j = 1; j < m; ++j)
    if (control[j].dot(control[j - 1]) < 0.0) control[j].coeffs() = -control[j].coeffs();

  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  ceres::EigenQuaternionManifold manifold;
  for (auto& q : control) problem.AddParameterBlock(q.coeffs().data(), 4, &manifold);
  for (std::size_t k = 0; k < times.size(); ++k) {
    const SplineSegment seg = locateSegment(times[k], t0, knot_spacing, segments);
    auto* cost = new ceres::AutoDiffCostFunction<OrientationResidual, 3, 4, 4, 4, 4>(
        new OrientationResidual{orientations[k].conjugate(), cumulativeWeights(seg.u, 0)});
    problem.AddResidualBlock(cost, nullptr, control[seg.index].coeffs().data(), control[seg.index + 1].coeffs().data(),
                             control[seg.index + 2].coeffs().data(), control[seg.index + 3].coeffs().data());
  }
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  if (!ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE))
    options.sparse_linear_algebra_library_type = ceres::EIGEN_SPARSE;
  options.max_num_iterations = 50;
  options.function_tolerance = 1e-14;
  options.gradient_tolerance = 1e-14;
  options.parameter_tolerance = 1e-12;
  options.num_threads = 1;  // one thread: the fit, and so the whole sequence, is bit-reproducible
  options.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  if (!summary.IsSolutionUsable())
    throw std::runtime_error(fmt::format("So3Spline::fit: Ceres failed: {}", summary.message));
  return So3Spline(t0, knot_spacing, std::move(control));
}

}  // namespace supervins::sim
