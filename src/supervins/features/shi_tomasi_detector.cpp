#include "supervins/features/shi_tomasi_detector.h"

#include <opencv2/imgproc.hpp>

namespace supervins::features {

void ShiTomasiDetector::detect(const cv::Mat& image, const cv::Mat& mask, int max_count, double min_distance,
                               std::vector<cv::Point2f>& corners) {
  if (max_count <= 0) return;
  found_.clear();
  cv::goodFeaturesToTrack(image, found_, max_count, options_.quality_level, min_distance, mask, options_.block_size,
                          /*useHarrisDetector=*/false);
  corners.insert(corners.end(), found_.begin(), found_.end());
}

}  // namespace supervins::features
