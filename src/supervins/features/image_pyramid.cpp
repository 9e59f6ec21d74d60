#include "supervins/features/image_pyramid.h"

#include <opencv2/video/tracking.hpp>

namespace supervins::features {

void ImagePyramid::build(const cv::Mat& image, int window, int max_level) {
  // tryReuseInputImage = false: level 0 is copied into our own padded buffer, so the pyramid
  // stays valid after the caller releases the image, and the buffer is reused next frame.
  max_level_ = cv::buildOpticalFlowPyramid(image, levels_, cv::Size(window, window), max_level,
                                           /*withDerivatives=*/true, cv::BORDER_REFLECT_101, cv::BORDER_CONSTANT,
                                           /*tryReuseInputImage=*/false);
  size_ = image.size();
}

}  // namespace supervins::features
