// YAML inputs: EuRoC sensor.yaml (camera and IMU), VINS-Fusion camera calibration files, and
// VINS-Fusion / SuperVINS configs (with a fixed, valid calibration file beside them).
#include "fuzz_support.h"
#include "supervins/config/vins_camera_calib.h"
#include "supervins/config/vins_config.h"
#include "supervins/io/euroc_sensor_yaml.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace supervins;
  if (size < 1) return 0;
  static const bool calib_written = [] {
    fuzz::writeText(fuzz::scratchDir() / "cfg" / "cam0.yaml",
                    "%YAML:1.0\n---\nmodel_type: PINHOLE\ncamera_name: camera\nimage_width: 752\nimage_height: 480\n"
                    "distortion_parameters:\n   k1: -2.917e-01\n   k2: 8.228e-02\n   p1: 5.333e-05\n   p2: -1.578e-04\n"
                    "projection_parameters:\n   fx: 4.616e+02\n   fy: 4.603e+02\n   cx: 3.630e+02\n   cy: 2.481e+02\n");
    return true;
  }();
  (void)calib_written;
  const int which = data[0] % 4;
  const char* names[] = {"cfg/sensor_cam.yaml", "cfg/sensor_imu.yaml", "cfg/calib.yaml", "cfg/config.yaml"};
  const auto path = fuzz::writeInput(data + 1, size - 1, names[which]);
  SUPERVINS_FUZZ_EXPECTED_ERRORS({
    switch (which) {
      case 0: readCameraSensorYaml(path); break;
      case 1: readImuSensorYaml(path); break;
      case 2: readVinsCameraCalib(path); break;
      default: readVinsConfig(path); break;
    }
  });
}
