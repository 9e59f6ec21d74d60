#include "supervins/frontend/stereo_klt_match.h"

#include "supervins/frontend/track_arrays.h"

namespace supervins::frontend_detail {

void matchRightByKlt(features::PyramidalKlt& klt, const features::ImagePyramid& left,
                     const features::ImagePyramid& right, const std::vector<cv::Point2f>& left_uv,
                     const std::vector<Eigen::Vector2d>& left_xy, const camera::CameraModel& right_camera,
                     const features::StereoEpipolarCheck* epipolar, std::vector<cv::Point2f>& right_uv,
                     std::vector<Eigen::Vector2d>& right_xy, std::vector<std::uint8_t>& status, TrackingStats& stats) {
  const std::size_t n = left_uv.size();
  right_uv.resize(n);
  right_xy.resize(n);
  status.assign(n, 0);
  if (n == 0) return;
  klt.track(left, right, left_uv, right_uv, status);
  for (std::size_t i = 0; i < n; ++i) {
    if (!status[i]) continue;
    right_xy[i] = right_camera.liftToNormalizedPlane(toEigen(right_uv[i]));
    if (epipolar && !epipolar->accepts(left_xy[i], right_xy[i])) {
      status[i] = 0;
      ++stats.stereo_rejected;
      continue;
    }
    ++stats.stereo_matched;
  }
}

}  // namespace supervins::frontend_detail
