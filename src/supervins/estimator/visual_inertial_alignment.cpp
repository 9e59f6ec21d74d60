#include "supervins/estimator/visual_inertial_alignment.h"

#include <cmath>
#include <vector>

#include <Eigen/Cholesky>
#include <fmt/format.h>

#include "supervins/common/so3.h"

namespace supervins {

using Eigen::Matrix3d;
using Eigen::Vector3d;

Vector3d solveGyroscopeBias(std::vector<AlignmentFrame>& frames, const Vector3d& gyro_bias) {
  using P = ImuPreintegration;
  Matrix3d A = Matrix3d::Zero();
  Vector3d b = Vector3d::Zero();
  for (std::size_t k = 1; k < frames.size(); ++k) {
    const P& pre = *frames[k].preintegration;
    const Eigen::Quaterniond q_ij(frames[k - 1].R_c0_body.transpose() * frames[k].R_c0_body);
    // dq Exp(J dbg) = q_ij  =>  J dbg = Log(dq^-1 q_ij)
    const Matrix3d J = pre.jacobian().block<3, 3>(P::kR, P::kBg);
    const Vector3d r = so3::log(Eigen::Quaterniond(pre.delta().q.conjugate() * q_ij));
    A += J.transpose() * J;
    b += J.transpose() * r;
  }
  const Vector3d bias = gyro_bias + A.ldlt().solve(b);
  for (std::size_t k = 1; k < frames.size(); ++k) {
    P& pre = *frames[k].preintegration;
    pre.repropagate(pre.linearizedAccelBias(), bias);
  }
  return bias;
}

namespace {

// The two tangent directions of the sphere of radius |g| at g.
Eigen::Matrix<double, 3, 2> gravityTangentBasis(const Vector3d& g) {
  const Vector3d a = g.normalized();
  Vector3d tmp(0.0, 0.0, 1.0);
  if (std::abs(a.dot(tmp)) > 0.9) tmp = Vector3d(1.0, 0.0, 0.0);
  const Vector3d b1 = (tmp - a * a.dot(tmp)).normalized();
  const Vector3d b2 = a.cross(b1);
  Eigen::Matrix<double, 3, 2> B;
  B << b1, b2;
  return B;
}

// Rows of one frame pair (i, j = i + 1) over [v_i, v_j, g, 100 s]; derivation with gravity
// g (pointing down) in the SfM frame and body positions p_b = s p_c - R_b t_bc:
//   dp = R_i^T (s (p_j - p_i) - R_j t_bc + R_i t_bc) - v_i T - 1/2 R_i^T g T^2
//   dv = R_i^T R_j v_j - v_i - R_i^T g T
// (v in each frame's own body axes). The scale column is divided by 100 to keep the normal
// equations balanced (metric scale O(1), velocities O(1), gravity O(10)). Rows are not
// whitened with the pre-integration covariance: the SfM positions' errors, which that
// covariance does not contain, dominate the position rows (whitening made the simulated scale
// error 2-3x worse). The accelerometer bias is left out as in VINS-Mono: over the first window it
// is hardly separable from gravity and scale, so it goes into the window solve that follows,
// under a prior.
void pairRows(const AlignmentFrame& fi, const AlignmentFrame& fj, const Vector3d& t_bc,
              Eigen::Matrix<double, 6, 10>& A, Eigen::Matrix<double, 6, 1>& b) {
  const ImuPreintegration& pre = *fj.preintegration;
  const double T = pre.sumDt();
  const Matrix3d Ri_T = fi.R_c0_body.transpose();
  A.setZero();
  A.block<3, 3>(0, 0) = -T * Matrix3d::Identity();
  A.block<3, 3>(0, 6) = -0.5 * T * T * Ri_T;
  A.block<3, 1>(0, 9) = Ri_T * (fj.p_c0_cam - fi.p_c0_cam) / 100.0;
  b.head<3>() = pre.delta().p + Ri_T * fj.R_c0_body * t_bc - t_bc;
  A.block<3, 3>(3, 0) = -Matrix3d::Identity();
  A.block<3, 3>(3, 3) = Ri_T * fj.R_c0_body;
  A.block<3, 3>(3, 6) = -T * Ri_T;
  b.tail<3>() = pre.delta().v;
}

// Normal equations over [v_0 .. v_{n-1}, gravity (gdim), 100 s].
struct AlignmentSystem {
  int n = 0, gdim = 3;
  Eigen::MatrixXd H;
  Eigen::VectorXd g;
  int dim() const { return 3 * n + gdim + 1; }
  int gravityCol() const { return 3 * n; }
  int scaleCol() const { return 3 * n + gdim; }
  void reset() {
    H.setZero(dim(), dim());
    g.setZero(dim());
  }
  // Adds rows whose columns are [v_i(3) v_j(3) gravity(gdim) scale(1)].
  void add(int i, const Eigen::MatrixXd& A, const Eigen::VectorXd& b) {
    std::vector<int> cols;
    for (int k = 0; k < 6; ++k) cols.push_back(3 * i + k);
    for (int k = 0; k < gdim; ++k) cols.push_back(gravityCol() + k);
    cols.push_back(scaleCol());
    const Eigen::MatrixXd AtA = A.transpose() * A;
    const Eigen::VectorXd Atb = A.transpose() * b;
    for (std::size_t r = 0; r < cols.size(); ++r) {
      g[cols[r]] += Atb[static_cast<Eigen::Index>(r)];
      for (std::size_t c = 0; c < cols.size(); ++c) {
        H(cols[r], cols[c]) += AtA(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c));
      }
    }
  }
};

}  // namespace

AlignmentResult alignVisualInertial(const std::vector<AlignmentFrame>& frames, const Vector3d& t_body_cam,
                                    const AlignmentOptions& options) {
  AlignmentResult result;
  const int n = static_cast<int>(frames.size());
  if (n < 3) {
    result.failure = "too few frames for alignment";
    return result;
  }
  AlignmentSystem sys;
  sys.n = n;
  Eigen::Matrix<double, 6, 10> A;
  Eigen::Matrix<double, 6, 1> b;
  auto columns = [&](const Eigen::Matrix<double, 6, 10>& Af, const Eigen::Matrix<double, 3, 2>* B) {
    // v_i, v_j, gravity (projected on the tangent basis B when refining), scale.
    Eigen::MatrixXd out(6, 6 + sys.gdim + 1);
    out.leftCols<6>() = Af.leftCols<6>();
    if (B != nullptr) {
      out.middleCols(6, 2) = Af.block<6, 3>(0, 6) * (*B);
    } else {
      out.middleCols(6, 3) = Af.block<6, 3>(0, 6);
    }
    out.col(6 + sys.gdim) = Af.col(9);
    return out;
  };

  sys.gdim = 3;
  sys.reset();
  for (int i = 0; i + 1 < n; ++i) {
    pairRows(frames[i], frames[i + 1], t_body_cam, A, b);
    sys.add(i, columns(A, nullptr), b);
  }
  Eigen::VectorXd x = sys.H.ldlt().solve(sys.g);
  double s = x(sys.scaleCol()) / 100.0;
  Vector3d g = x.segment<3>(sys.gravityCol());
  if (!std::isfinite(s) || !g.allFinite()) {
    result.failure = "linear alignment is singular";
    return result;
  }
  if (std::abs(g.norm() - options.g_norm) > options.max_gravity_norm_error || s <= 0.0) {
    result.failure = fmt::format("linear alignment implausible: |g| = {:.3f} (expected {:.3f}), scale {:.4f}", g.norm(),
                                 options.g_norm, s);
    return result;
  }

  // Refine gravity with |g| fixed: g = g0 + B w, the g0 part moves to the right-hand side.
  sys.gdim = 2;
  for (int iter = 0; iter < 4; ++iter) {
    const Vector3d g0 = g.normalized() * options.g_norm;
    const Eigen::Matrix<double, 3, 2> B = gravityTangentBasis(g0);
    sys.reset();
    for (int i = 0; i + 1 < n; ++i) {
      pairRows(frames[i], frames[i + 1], t_body_cam, A, b);
      sys.add(i, columns(A, &B), b - A.block<6, 3>(0, 6) * g0);
    }
      x = sys.H.ldlt().solve(sys.g);
    g = (g0 + B * x.segment<2>(sys.gravityCol())).normalized() * options.g_norm;
    s = x(sys.scaleCol()) / 100.0;
  }
  if (!std::isfinite(s) || s <= 0.0 || s > options.max_scale) {
    result.failure = fmt::format("gravity refinement gave scale {:.4f}", s);
    return result;
  }
  result.ok = true;
  result.scale = s;
  result.gravity_c0 = g;
  result.velocity_body.resize(n);
  for (int i = 0; i < n; ++i) result.velocity_body[i] = x.segment<3>(3 * i);
  return result;
}

Matrix3d rotationGravityToWorld(const Vector3d& gravity) {
  return Eigen::Quaterniond::FromTwoVectors(gravity.normalized(), Vector3d(0.0, 0.0, -1.0)).toRotationMatrix();
}

double yawOf(const Matrix3d& R) { return std::atan2(R(1, 0), R(0, 0)); }

}  // namespace supervins
