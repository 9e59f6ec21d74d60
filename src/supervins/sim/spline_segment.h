#pragma once
// Locating a time on a uniform spline: which segment it falls in and where inside it.

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace supervins::sim {

struct SplineSegment {
  std::size_t index = 0;  ///< first control point of the segment
  double u = 0.0;         ///< local time in [0, 1]
};

/// Clamps t to the `segments` segments of spacing dt that start at t0; the last segment is
/// closed, so t at the end maps to u = 1 of the last segment.
inline SplineSegment locateSegment(double t, double t0, double dt, std::size_t segments) {
  const double s = std::clamp((t - t0) / dt, 0.0, static_cast<double>(segments));
  std::size_t index = static_cast<std::size_t>(std::floor(s));
  if (index >= segments) index = segments - 1;
  return {index, s - static_cast<double>(index)};
}

}  // namespace supervins::sim
