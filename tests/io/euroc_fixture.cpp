#include "io/euroc_fixture.h"

#include <fmt/format.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "supervins/common/time.h"
#include "support/test_support.h"

namespace supervins::test {

namespace fs = std::filesystem;

namespace {
const char* kTransform =
    "T_BS:\n  cols: 4\n  rows: 4\n  data: [1.0, 0.0, 0.0, 0.0,\n         0.0, 1.0, 0.0, 0.0,\n"
    "         0.0, 0.0, 1.0, 0.0,\n         0.0, 0.0, 0.0, 1.0]\n";
}

fs::path writeTinyEuroc(const fs::path& dir, const TinyEurocOptions& options) {
  const fs::path mav0 = dir / "mav0";
  const TimestampNs t0 = 1'000'000'000'000LL;
  const TimestampNs frame_dt = 50'000'000;
  const TimestampNs imu_dt = 5'000'000;
  for (const std::string cam : {"cam0", "cam1"}) {
    if (cam == "cam1" && !options.stereo) continue;
    fs::create_directories(mav0 / cam / "data");
    writeText(mav0 / cam / "sensor.yaml",
              fmt::format("%YAML:1.0\nsensor_type: camera\ncomment: tiny\n{}rate_hz: 20\nresolution: [{}, {}]\n"
                          "camera_model: pinhole\nintrinsics: [10.0, 10.0, 8.0, 6.0]\n"
                          "distortion_model: radial-tangential\ndistortion_coefficients: [0.01, -0.01, 0.0, 0.0]\n",
                          kTransform, options.width, options.height));
    std::string csv = "#timestamp [ns],filename\n";
    for (int i = 0; i < options.frames; ++i) {
      const TimestampNs t = t0 + i * frame_dt;
      csv += fmt::format("{},{}.png\n", t, t);
      cv::Mat image(options.height, options.width, CV_8UC1, cv::Scalar(10 * i));
      cv::imwrite((mav0 / cam / "data" / fmt::format("{}.png", t)).string(), image);
    }
    writeText(mav0 / cam / "data.csv", csv);
  }
  fs::create_directories(mav0 / "imu0");
  writeText(mav0 / "imu0" / "sensor.yaml",
            fmt::format("%YAML:1.0\nsensor_type: imu\n{}rate_hz: 200\ngyroscope_noise_density: 1.6968e-04\n"
                        "gyroscope_random_walk: 1.9393e-05\naccelerometer_noise_density: 2.0000e-3\n"
                        "accelerometer_random_walk: 3.0000e-3\n",
                        kTransform));
  std::string imu =
      "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],"
      "a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]\n";
  for (int i = 0; i < options.imu_samples; ++i)
    imu += fmt::format("{},0.01,0.02,0.03,0.1,0.2,9.81\n", t0 - 10 * imu_dt + i * imu_dt);
  writeText(mav0 / "imu0" / "data.csv", imu);
  fs::create_directories(mav0 / "state_groundtruth_estimate0");
  std::string gt = "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z []\n";
  for (int i = 0; i < options.frames; ++i) gt += fmt::format("{},{},0,0,1,0,0,0\n", t0 + i * frame_dt, 0.1 * i);
  writeText(mav0 / "state_groundtruth_estimate0" / "data.csv", gt);
  return dir;
}

}  // namespace supervins::test
