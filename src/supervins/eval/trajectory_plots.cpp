#include "supervins/eval/trajectory_plots.h"

#include <algorithm>

namespace supervins::eval {

SvgPlot trajectoryView(const std::vector<PlottedTrajectory>& trajectories, int a, int b, const std::string& title,
                       const std::string& id, int width, int height) {
  static constexpr const char* kAxes[] = {"x [m]", "y [m]", "z [m]"};
  SvgPlot plot(title, kAxes[a], kAxes[b], width, height);
  plot.setEqualAspect(true);
  plot.setId(id);
  for (const PlottedTrajectory& t : trajectories) {
    if (t.poses == nullptr || t.poses->empty()) continue;
    std::vector<double> x, y;
    x.reserve(t.poses->size());
    y.reserve(t.poses->size());
    for (const StampedPose& pose : *t.poses) {
      x.push_back(pose.p[a]);
      y.push_back(pose.p[b]);
    }
    plot.addLine(x, y, t.color, t.label, t.stroke_width, t.dash);
  }
  for (const PlottedTrajectory& t : trajectories) {
    if (t.poses == nullptr || t.poses->empty()) continue;
    plot.addMarker(t.poses->front().p[a], t.poses->front().p[b], "#2ca02c", "start");
    break;
  }
  return plot;
}

const StampedPose& nearestPose(const Trajectory& poses, TimestampNs t) {
  const auto it = std::lower_bound(poses.begin(), poses.end(), t,
                                   [](const StampedPose& p, TimestampNs value) { return p.t < value; });
  if (it == poses.end()) return poses.back();
  if (it == poses.begin()) return *it;
  const auto before = std::prev(it);
  return (t - before->t) <= (it->t - t) ? *before : *it;
}

}  // namespace supervins::eval
