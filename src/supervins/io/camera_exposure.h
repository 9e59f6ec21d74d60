#pragma once
// Per-frame exposure time and gain of a camera, as a side file beside EuRoC's data.csv:
// `mav0/camN/exposure.csv` with rows `timestamp [ns],exposure [ns],gain` (TUM-VI records the
// exposure of every frame the same way; photometric methods need it). EuRoC readers that only
// read data.csv ignore it.

#include <filesystem>
#include <vector>

#include "supervins/common/time.h"

namespace supervins {

struct FrameExposure {
  TimestampNs t = 0;         ///< the image's stamp (mid-exposure)
  TimestampNs exposure = 0;  ///< exposure time [ns]
  double gain = 1.0;         ///< analog gain (1 = none)
};

/// Writes the file atomically.
void writeCameraExposures(const std::filesystem::path& path, const std::vector<FrameExposure>& rows);
/// Reads it; throws InputError naming the file and line for a malformed row, a non-positive
/// exposure or gain, or stamps that do not increase.
std::vector<FrameExposure> readCameraExposures(const std::filesystem::path& path);

}  // namespace supervins
