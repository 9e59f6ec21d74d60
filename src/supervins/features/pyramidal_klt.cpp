#include "supervins/features/pyramidal_klt.h"

#include <opencv2/video/tracking.hpp>

namespace supervins::features {

void PyramidalKlt::track(const ImagePyramid& from, const ImagePyramid& to, const std::vector<cv::Point2f>& from_points,
                         std::vector<cv::Point2f>& to_points, std::vector<std::uint8_t>& status,
                         bool use_initial_guess) {
  status.assign(from_points.size(), 0);
  if (from_points.empty()) {
    to_points.clear();
    return;
  }
  if (!use_initial_guess || to_points.size() != from_points.size()) {
    to_points = from_points;
    use_initial_guess = false;
  }
  const cv::Size window(options_.window, options_.window);
  const cv::TermCriteria criteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, options_.max_iterations,
                                  options_.epsilon);
  cv::calcOpticalFlowPyrLK(from.levels(), to.levels(), from_points, to_points, status, error_, window,
                           options_.max_level, criteria, use_initial_guess ? cv::OPTFLOW_USE_INITIAL_FLOW : 0);

  if (options_.backward_check) {
    // Starting from the original positions, the guess of a correct track is right to within the
    // tracking error, so one pyramid level is enough; starting from the tracked positions (no
    // guess) needs the full pyramid.
    back_points_ = options_.backward_from_original ? from_points : to_points;
    cv::calcOpticalFlowPyrLK(to.levels(), from.levels(), to_points, back_points_, back_status_, error_, window,
                             options_.backward_max_level, criteria, cv::OPTFLOW_USE_INITIAL_FLOW);
    const double max_error_sq = options_.max_backward_error_px * options_.max_backward_error_px;
    for (std::size_t i = 0; i < from_points.size(); ++i) {
      const cv::Point2f d = back_points_[i] - from_points[i];
      if (!back_status_[i] || static_cast<double>(d.dot(d)) > max_error_sq) status[i] = 0;
    }
  }

  const double border = options_.border_px;
  const double max_x = to.size().width - 1 - border;
  const double max_y = to.size().height - 1 - border;
  for (std::size_t i = 0; i < to_points.size(); ++i) {
    const cv::Point2f& p = to_points[i];
    // Also rejects NaN positions, which OpenCV can return for lost points.
    if (!(p.x >= border && p.y >= border && p.x <= max_x && p.y <= max_y)) status[i] = 0;
  }
}

}  // namespace supervins::features
