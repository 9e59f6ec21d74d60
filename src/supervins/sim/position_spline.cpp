#include "supervins/sim/position_spline.h"

#include <cmath>
#include <stdexcept>

#include <fmt/format.h>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include "supervins/sim/spline_segment.h"
#include "supervins/sim/uniform_bspline.h"

namespace supervins::sim {

PositionSpline::PositionSpline(double t0, double dt, std::vector<Eigen::Vector3d> control)
    : t0_(t0), dt_(dt), control_(std::move(control)) {
  if (!(dt_ > 0.0)) throw std::invalid_argument("PositionSpline: knot spacing must be positive");
  if (control_.size() < static_cast<std::size_t>(kOrder))
    throw std::invalid_argument(fmt::format("PositionSpline: needs at least {} control points", kOrder));
}

Eigen::Vector3d PositionSpline::evaluate(double t, int derivative) const {
  static const Eigen::Matrix<double, kOrder, kOrder> kBlend = uniformBlendingMatrix<kOrder>();
  const std::size_t segments = control_.size() - kOrder + 1;
  const SplineSegment seg = locateSegment(t, t0_, dt_, segments);
  const Eigen::Matrix<double, kOrder, 1> weights =
      kBlend.transpose() * powerVector<kOrder>(seg.u, derivative) / std::pow(dt_, derivative);
  Eigen::Vector3d value = Eigen::Vector3d::Zero();
  for (int j = 0; j < kOrder; ++j) value += weights[j] * control_[seg.index + static_cast<std::size_t>(j)];
  return value;
}

PositionSpline PositionSpline::fit(const std::vector<double>& times, const std::vector<Eigen::Vector3d>& positions,
                                   double knot_spacing, double smoothing) {
  if (times.size() != positions.size() || times.size() < 2)
    throw std::invalid_argument("PositionSpline::fit: needs at least two samples with matching times");
  const double t0 = times.front();
  const double span = times.back() - t0;
  const auto segments = static_cast<std::size_t>(std::max(1.0, std::ceil(span / knot_spacing - 1e-9)));
  const std::size_t m = segments + kOrder - 1;
  const Eigen::Matrix<double, kOrder, kOrder> blend = uniformBlendingMatrix<kOrder>();

  // Normal equations of the banded least-squares problem, assembled as triplets; each sample
  // touches kOrder consecutive control points.
  std::vector<Eigen::Triplet<double>> triplets;
  triplets.reserve(times.size() * kOrder * kOrder + m * 16);
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(m), 3);
  for (std::size_t k = 0; k < times.size(); ++k) {
    const SplineSegment seg = locateSegment(times[k], t0, knot_spacing, segments);
    const Eigen::Matrix<double, kOrder, 1> w = blend.transpose() * powerVector<kOrder>(seg.u, 0);
    for (int a = 0; a < kOrder; ++a) {
      const auto row = static_cast<Eigen::Index>(seg.index) + a;
      rhs.row(row) += w[a] * positions[k].transpose();
      for (int b = 0; b < kOrder; ++b)
        triplets.emplace_back(row, static_cast<Eigen::Index>(seg.index) + b, w[a] * w[b]);
    }
  }
  // Third-difference penalty, scaled by the samples per knot so that `smoothing` is relative.
  const double weight = smoothing * static_cast<double>(times.size()) / static_cast<double>(m);
  const double d3[4] = {-1.0, 3.0, -3.0, 1.0};
  for (std::size_t j = 0; j + 3 < m; ++j)
    for (int a = 0; a < 4; ++a)
      for (int b = 0; b < 4; ++b)
        triplets.emplace_back(static_cast<Eigen::Index>(j) + a, static_cast<Eigen::Index>(j) + b,
                              weight * d3[a] * d3[b]);

  Eigen::SparseMatrix<double> normal(static_cast<Eigen::Index>(m), static_cast<Eigen::Index>(m));
  normal.setFromTriplets(triplets.begin(), triplets.end());
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(normal);
  if (solver.info() != Eigen::Success) throw std::runtime_error("PositionSpline::fit: normal equations are singular");
  const Eigen::MatrixXd solution = solver.solve(rhs);
  std::vector<Eigen::Vector3d> control(m);
  for (std::size_t j = 0; j < m; ++j) control[j] = solution.row(static_cast<Eigen::Index>(j)).transpose();
  return PositionSpline(t0, knot_spacing, std::move(control));
}

}  // namespace supervins::sim
