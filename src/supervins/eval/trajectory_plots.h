#pragma once
// Trajectory views shared by the pages that show several trajectories on the same axes (the run
// report: estimate, loop-corrected and ground truth; the comparison of several estimates).

#include <string>
#include <vector>

#include "supervins/common/pose.h"
#include "supervins/eval/svg_plot.h"

namespace supervins::eval {

struct PlottedTrajectory {
  std::string label;
  std::string color;
  const Trajectory* poses = nullptr;
  double stroke_width = 1.5;
  std::string dash;
};

/// Axes `a`, `b` (0 x, 1 y, 2 z) of every trajectory, equal aspect, the first pose of the first
/// trajectory marked "start".
SvgPlot trajectoryView(const std::vector<PlottedTrajectory>& trajectories, int a, int b, const std::string& title,
                       const std::string& id, int width = 640, int height = 520);

/// The pose of `poses` nearest in time to t (poses sorted by time, not empty).
const StampedPose& nearestPose(const Trajectory& poses, TimestampNs t);

}  // namespace supervins::eval
