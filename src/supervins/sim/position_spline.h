#pragma once
// A uniform quintic B-spline in R^3: the position of the simulated body. Quintic (order 6)
// makes position C^4, so velocity and acceleration -- what the accelerometer sees -- are exact
// and themselves smooth (acceleration is C^2).

#include <vector>

#include <Eigen/Core>

namespace supervins::sim {

class PositionSpline {
 public:
  static constexpr int kOrder = 6;

  /// Segment i covers [t0 + i dt, t0 + (i + 1) dt) and uses control points i .. i + 5; with
  /// M control points the spline is defined on [t0, t0 + (M - 5) dt].
  PositionSpline(double t0, double dt, std::vector<Eigen::Vector3d> control);

  /// Least-squares fit to samples (times in seconds, increasing) on [times.front(), times.back()].
  /// `smoothing` weights a penalty on third differences of the control points, relative to the
  /// data term; a tiny value only keeps knots without data (gaps) well defined.
  static PositionSpline fit(const std::vector<double>& times, const std::vector<Eigen::Vector3d>& positions,
                            double knot_spacing, double smoothing = 1e-6);

  double startTime() const { return t0_; }
  double endTime() const { return t0_ + static_cast<double>(control_.size() - kOrder + 1) * dt_; }
  double knotSpacing() const { return dt_; }
  const std::vector<Eigen::Vector3d>& controlPoints() const { return control_; }

  /// The value (derivative 0) or a time derivative of order 1..5, in m/s^derivative. Times
  /// outside the range are clamped to it.
  Eigen::Vector3d evaluate(double t, int derivative = 0) const;

 private:
  double t0_;
  double dt_;
  std::vector<Eigen::Vector3d> control_;
};

}  // namespace supervins::sim
