// Trajectory files: TUM, EuRoC CSV (states and poses), KITTI, with format detection; the run's
// pose status file and the camera exposure side file.
#include "fuzz_support.h"
#include "supervins/io/camera_exposure.h"
#include "supervins/io/pose_status.h"
#include "supervins/io/trajectory_io.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace supervins;
  if (size < 1) return 0;
  const int which = data[0] % 7;
  const char* names[] = {"t.tum", "t.txt", "t.csv", "s.csv", "k.txt", "p.status.csv", "e.csv"};
  const auto path = fuzz::writeInput(data + 1, size - 1, names[which]);
  SUPERVINS_FUZZ_EXPECTED_ERRORS({
    switch (which) {
      case 0: readTum(path); break;
      case 1: readTrajectory(path); break;
      case 2: readEurocTrajectory(path); break;
      case 3: readEurocStates(path); break;
      case 4: readKitti(path); break;
      case 5: readPoseStatus(path); break;
      default: readCameraExposures(path); break;
    }
  });
}
