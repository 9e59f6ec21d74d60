#pragma once
// The report's pictures of the tracking: each snapshot's left image, read again from the
// dataset by its time stamp (track_snapshots.h says why not during the run), downscaled, with
// every feature's track of the last few frames drawn, encoded as a JPEG data URI so that the
// page stays one file.

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "supervins/io/euroc_dataset.h"
#include "supervins/pipeline/track_snapshots.h"

namespace supervins {

struct SnapshotImage {
  std::string data_uri;  ///< "data:image/jpeg;base64,..."; empty when the image could not be read
  std::string error;     ///< why not
  int width = 0;
  int height = 0;
};

/// One per snapshot, in order. `cam0` is the calibration the run used (checks the image size).
std::vector<SnapshotImage> renderSnapshotImages(const DatasetSource& dataset, const CameraCalibration& cam0,
                                                const std::vector<TrackSnapshot>& snapshots, int max_width = 480);

/// `grey` scaled by `scale` as a colour image with the tracks drawn: a line through each
/// feature's last positions (red for a feature new in this frame, turning green the longer it
/// has been tracked) and a dot at its position now.
cv::Mat drawTracks(const cv::Mat& grey, const TrackSnapshot& snapshot, double scale);

/// RFC 4648 base64 (with padding).
std::string encodeBase64(const std::vector<unsigned char>& bytes);

}  // namespace supervins
