#pragma once
// Central-difference Jacobians of a Ceres cost function on the tangent spaces of its blocks
// (PoseManifold for 7-blocks, Euclidean otherwise), to check analytic Jacobians against.

#include <vector>

#include <ceres/cost_function.h>

#include <Eigen/Core>

#include "supervins/estimator/pose_manifold.h"

namespace supervins::test {

using RowMatrixXd = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

inline Eigen::VectorXd evaluateResidual(const ceres::CostFunction& f, const std::vector<std::vector<double>>& x) {
  std::vector<const double*> ptrs;
  for (const auto& b : x) ptrs.push_back(b.data());
  Eigen::VectorXd r(f.num_residuals());
  f.Evaluate(ptrs.data(), r.data(), nullptr);
  return r;
}

/// Analytic Jacobians as the cost function reports them, reduced to tangent columns (the
/// first 6 of a pose block's lifted 7); `seventh_column_norm` collects the unused columns.
inline std::vector<Eigen::MatrixXd> analyticJacobians(const ceres::CostFunction& f,
                                                      const std::vector<std::vector<double>>& x,
                                                      double* seventh_column_norm = nullptr) {
  const int m = f.num_residuals();
  std::vector<const double*> ptrs;
  std::vector<RowMatrixXd> J;
  std::vector<double*> jptrs;
  for (const auto& b : x) {
    ptrs.push_back(b.data());
    J.emplace_back(m, static_cast<int>(b.size()));
  }
  for (auto& j : J) jptrs.push_back(j.data());
  Eigen::VectorXd r(m);
  f.Evaluate(ptrs.data(), r.data(), jptrs.data());
  std::vector<Eigen::MatrixXd> out;
  double extra = 0.0;
  for (std::size_t k = 0; k < x.size(); ++k) {
    if (x[k].size() == 7) {
      out.push_back(J[k].leftCols(6));
      extra += J[k].col(6).norm();
    } else {
      out.push_back(J[k]);
    }
  }
  if (seventh_column_norm != nullptr) *seventh_column_norm = extra;
  return out;
}

inline std::vector<Eigen::MatrixXd> numericJacobians(const ceres::CostFunction& f,
                                                     const std::vector<std::vector<double>>& x, double h = 1e-6) {
  const PoseManifold pose;
  std::vector<Eigen::MatrixXd> out;
  for (std::size_t k = 0; k < x.size(); ++k) {
    const int n = x[k].size() == 7 ? 6 : static_cast<int>(x[k].size());
    Eigen::MatrixXd J(f.num_residuals(), n);
    for (int i = 0; i < n; ++i) {
      auto plus = x, minus = x;
      if (x[k].size() == 7) {
        Eigen::Matrix<double, 6, 1> d = Eigen::Matrix<double, 6, 1>::Zero();
        d[i] = h;
        pose.Plus(x[k].data(), d.data(), plus[k].data());
        d[i] = -h;
        pose.Plus(x[k].data(), d.data(), minus[k].data());
      } else {
        plus[k][i] += h;
        minus[k][i] -= h;
      }
      J.col(i) = (evaluateResidual(f, plus) - evaluateResidual(f, minus)) / (2.0 * h);
    }
    out.push_back(J);
  }
  return out;
}

/// max |analytic - numeric| / max(1, max |numeric|) over all blocks.
inline double relativeJacobianError(const std::vector<Eigen::MatrixXd>& a, const std::vector<Eigen::MatrixXd>& b) {
  double worst = 0.0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    const double scale = std::max(1.0, b[k].cwiseAbs().maxCoeff());
    worst = std::max(worst, (a[k] - b[k]).cwiseAbs().maxCoeff() / scale);
  }
  return worst;
}

}  // namespace supervins::test
