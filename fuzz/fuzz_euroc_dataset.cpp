// The EuRoC/ASL folder reader: a fixed small dataset in which one of its CSV files is the input
// (cam0 / cam1 image lists, the IMU, the ground truth).
#include "fuzz_support.h"
#include "supervins/io/euroc_dataset.h"

namespace {

const std::filesystem::path& dataset() {
  static const std::filesystem::path root = [] {
    namespace fz = supervins::fuzz;
    const auto mav0 = fz::scratchDir() / "ds" / "mav0";
    const std::string cam_yaml =
        "sensor_type: camera\nrate_hz: 20\nresolution: [752, 480]\ncamera_model: pinhole\n"
        "intrinsics: [458.654, 457.296, 367.215, 248.375]\ndistortion_model: radial-tangential\n"
        "distortion_coefficients: [-0.28, 0.07, 0.0002, 0.00002]\n"
        "T_BS:\n  cols: 4\n  rows: 4\n  data: [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]\n";
    for (const char* cam : {"cam0", "cam1"}) {
      fz::writeText(mav0 / cam / "sensor.yaml", cam_yaml);
      fz::writeText(mav0 / cam / "data" / "1000000000.png", "");
      fz::writeText(mav0 / cam / "data" / "1050000000.png", "");
      fz::writeText(mav0 / cam / "data.csv", "#timestamp [ns],filename\n1000000000,1000000000.png\n1050000000,1050000000.png\n");
    }
    fz::writeText(mav0 / "imu0" / "sensor.yaml",
                  "sensor_type: imu\nrate_hz: 200\ngyroscope_noise_density: 1.6968e-04\n"
                  "gyroscope_random_walk: 1.9393e-05\naccelerometer_noise_density: 2.0000e-3\n"
                  "accelerometer_random_walk: 3.0000e-3\n"
                  "T_BS:\n  cols: 4\n  rows: 4\n  data: [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]\n");
    fz::writeText(mav0 / "imu0" / "data.csv", "#t,wx,wy,wz,ax,ay,az\n999000000,0,0,0,0,0,9.8\n1100000000,0,0,0,0,0,9.8\n");
    fz::writeText(mav0 / "state_groundtruth_estimate0" / "data.csv",
                  "#t,px,py,pz,qw,qx,qy,qz,vx,vy,vz,bwx,bwy,bwz,bax,bay,baz\n"
                  "1000000000,0,0,0,1,0,0,0,0,0,0,0,0,0,0,0,0\n");
    return mav0.parent_path();
  }();
  return root;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace supervins;
  if (size < 1) return 0;
  const auto& root = dataset();
  const char* files[] = {"cam0/data.csv", "cam1/data.csv", "imu0/data.csv", "state_groundtruth_estimate0/data.csv",
                         "cam0/sensor.yaml", "imu0/sensor.yaml"};
  const int which = data[0] % 6;
  const std::filesystem::path target = root / "mav0" / files[which];
  std::ifstream in(target, std::ios::binary);
  const std::string original((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  in.close();
  { std::ofstream(target, std::ios::binary | std::ios::trunc).write(reinterpret_cast<const char*>(data + 1), static_cast<std::streamsize>(size - 1)); }
  try {
    const EurocDataset d(root);
    (void)d.frames().size();
  } catch (const std::exception&) {
  }
  std::ofstream(target, std::ios::binary | std::ios::trunc) << original;
  return 0;
}
