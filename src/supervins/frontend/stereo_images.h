#pragma once
// What a front end receives per camera instant: the decoded left image and, in stereo, the
// right one taken at the same time. The arrow Source -> Frontend in the data flow.

#include <opencv2/core.hpp>

#include "supervins/common/time.h"

namespace supervins {

struct StereoImages {
  TimestampNs t = 0;
  cv::Mat left;   ///< 8-bit grey, cam0's calibrated size
  cv::Mat right;  ///< empty for monocular input
};

}  // namespace supervins
