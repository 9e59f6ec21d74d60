#include "supervins/sim/body_motion.h"

#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

namespace supervins::sim {

BodyMotion::BodyMotion(PositionSpline position, So3Spline orientation, double start, double speed)
    : position_(std::move(position)), orientation_(std::move(orientation)), start_(start), speed_(speed) {
  if (!(speed_ > 0.0)) throw std::invalid_argument("BodyMotion: speed must be positive");
}

BodyMotion BodyMotion::fitTrajectory(const Trajectory& source, double start_offset_s, double duration_s, double speed,
                                     double knot_spacing_s) {
  if (source.size() < 10) throw std::invalid_argument("the trajectory has fewer than 10 poses");
  const TimestampNs t_first = source.front().t;
  const double available = toSeconds(source.back().t - t_first);
  const double begin = start_offset_s;
  const double end = start_offset_s + speed * duration_s;
  if (begin < 0.0 || end > available + 1e-9)
    throw std::invalid_argument(
        fmt::format("the trajectory covers {:.2f} s, but start {:.2f} s + speed {} x duration {:.2f} s needs {:.2f} s",
                    available, start_offset_s, speed, duration_s, end));
  // A few knots of data beyond each end keep the fit free of boundary effects inside the span.
  const double margin = 4.0 * knot_spacing_s;
  std::vector<double> times;
  std::vector<Eigen::Vector3d> positions;
  std::vector<Eigen::Quaterniond> orientations;
  for (const auto& pose : source) {
    const double t = toSeconds(pose.t - t_first);
    if (t < begin - margin || t > end + margin) continue;
    times.push_back(t);
    positions.push_back(pose.p);
    orientations.push_back(pose.q.normalized());
  }
  if (times.size() < 10) throw std::invalid_argument("fewer than 10 trajectory poses in the requested span");
  PositionSpline position = PositionSpline::fit(times, positions, knot_spacing_s);
  So3Spline orientation = So3Spline::fit(times, orientations, knot_spacing_s);
  return BodyMotion(std::move(position), std::move(orientation), begin, speed);
}

BodyState BodyMotion::state(double t) const {
  const double tau = sourceTime(t);
  BodyState s;
  s.position = position_.evaluate(tau, 0);
  s.velocity = speed_ * position_.evaluate(tau, 1);
  s.acceleration = speed_ * speed_ * position_.evaluate(tau, 2);
  s.orientation = orientation_.orientation(tau);
  s.angular_velocity = speed_ * orientation_.angularVelocity(tau);
  return s;
}

Eigen::Isometry3d BodyMotion::pose(double t) const {
  const double tau = sourceTime(t);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = orientation_.orientation(tau).toRotationMatrix();
  T.translation() = position_.evaluate(tau, 0);
  return T;
}

Eigen::Vector3d BodyMotion::positionDerivative(double t, int order) const {
  return std::pow(speed_, order) * position_.evaluate(sourceTime(t), order);
}

Eigen::Vector3d BodyMotion::angularAcceleration(double t) const {
  return speed_ * speed_ * orientation_.angularAcceleration(sourceTime(t));
}

}  // namespace supervins::sim
