#include "supervins/sim/semi_real.h"

#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

#include "supervins/common/error.h"
#include "supervins/io/atomic_file.h"
#include "supervins/io/euroc_dataset.h"
#include "supervins/io/euroc_sensor_yaml.h"
#include "supervins/io/trajectory_io.h"

namespace supervins::sim {

namespace fs = std::filesystem;

namespace {

void writeText(const fs::path& path, const std::string& text) {
  writeFileAtomically(path,
                      [&](std::ostream& out) { out.write(text.data(), static_cast<std::streamsize>(text.size())); });
}

void copyFile(const fs::path& from, const fs::path& to) {
  std::error_code ec;
  fs::create_directories(to.parent_path(), ec);
  fs::copy_file(from, to, fs::copy_options::overwrite_existing, ec);
  if (ec) throw InputError(to.string(), 0, fmt::format("cannot copy {} here: {}", from.string(), ec.message()));
}

/// True when `inner` is `outer` or lies inside it.
bool isWithin(const fs::path& inner, const fs::path& outer) {
  const fs::path a = fs::weakly_canonical(inner);
  const fs::path b = fs::weakly_canonical(outer);
  auto ia = a.begin();
  for (auto ib = b.begin(); ib != b.end(); ++ib, ++ia) {
    if (ib->empty()) continue;  // trailing separator
    if (ia == a.end() || *ia != *ib) return false;
  }
  return true;
}

}  // namespace

SemiRealSummary addSyntheticImu(const fs::path& source, const fs::path& out, const SemiRealOptions& options) {
  if (!(options.rate_hz > 0.0)) throw std::invalid_argument("addSyntheticImu: rate_hz must be positive");
  EurocDatasetOptions dataset_options;
  dataset_options.use_cam1 = false;
  dataset_options.require_imu = false;
  const EurocDataset dataset(source, dataset_options);
  const fs::path gt_file = dataset.root() / "state_groundtruth_estimate0" / "data.csv";
  if (!dataset.groundTruth())
    throw InputError(gt_file.string(), 0, "missing: the synthetic IMU is made from the ground truth");
  const std::vector<GroundTruthState>& states = *dataset.groundTruth();
  if (states.size() < 10) throw InputError(gt_file.string(), 0, "fewer than 10 ground-truth poses");

  std::error_code ec;
  const fs::path mav0 = out / "mav0";
  if (isWithin(out, dataset.root().parent_path()))
    throw InputError(out.string(), 0,
                     fmt::format("the output must lie outside the source dataset {}", dataset.root().string()));
  if (fs::exists(mav0, ec)) {
    if (!options.overwrite)
      throw InputError(mav0.string(), 0, "already exists; pass --overwrite to replace it (or choose another --out)");
    fs::remove_all(mav0, ec);
    if (ec) throw InputError(mav0.string(), 0, fmt::format("cannot remove: {}", ec.message()));
  }

  // The IMU span: lead_s either side of the images, on a grid of the IMU period from its start.
  const auto& frames = dataset.frames();
  const auto period = static_cast<TimestampNs>(std::llround(1e9 / options.rate_hz));
  const TimestampNs lead = fromSeconds(options.lead_s);
  ImuTiming timing;
  timing.start = frames.front().t - lead;
  timing.period = period;
  const TimestampNs span = frames.back().t + lead - timing.start;
  timing.count = static_cast<std::size_t>(span / period) + 1;
  const TimestampNs imu_end = timing.start + static_cast<TimestampNs>(timing.count - 1) * period;
  if (states.front().pose.t > timing.start || states.back().pose.t < imu_end)
    throw InputError(gt_file.string(), 0,
                     fmt::format("the ground truth covers {} .. {} s, but an IMU from {} s before the first image to "
                                 "{} s after the last needs {} .. {} s",
                                 formatSeconds(states.front().pose.t), formatSeconds(states.back().pose.t),
                                 options.lead_s, options.lead_s, formatSeconds(timing.start), formatSeconds(imu_end)));

  Trajectory trajectory;
  trajectory.reserve(states.size());
  for (const auto& s : states) trajectory.push_back(s.pose);
  const double duration_s = toSeconds(imu_end - timing.start);
  std::optional<BodyMotion> motion;
  try {
    motion.emplace(BodyMotion::fitTrajectory(trajectory, toSeconds(timing.start - trajectory.front().t), duration_s,
                                             1.0, options.knot_spacing_s));
  } catch (const std::invalid_argument& e) {
    throw InputError(gt_file.string(), 0, fmt::format("cannot fit the motion splines: {}", e.what()));
  }
  const SyntheticImu imu = synthesizeImu(*motion, timing, options.noise, options.gravity, options.seed);

  SemiRealSummary summary;
  summary.frames = frames.size();
  summary.imu_samples = imu.samples.size();
  summary.imu_start = timing.start;
  summary.imu_end = imu_end;
  // How closely the splines (what the IMU measures) follow the ground truth (what the images saw).
  std::size_t compared = 0;
  double position_sq = 0.0, rotation_sq = 0.0;
  for (const auto& s : states) {
    if (s.pose.t < timing.start || s.pose.t > imu_end) continue;
    const Eigen::Isometry3d T = motion->pose(toSeconds(s.pose.t - timing.start));
    const double dp = (T.translation() - s.pose.p).norm();
    const double dr =
        Eigen::AngleAxisd(Eigen::Quaterniond(T.linear()).inverse() * s.pose.q.normalized()).angle() * 180.0 / M_PI;
    position_sq += dp * dp;
    rotation_sq += dr * dr;
    summary.fit_max_position_m = std::max(summary.fit_max_position_m, dp);
    summary.fit_max_rotation_deg = std::max(summary.fit_max_rotation_deg, dr);
    ++compared;
  }
  if (compared > 0) {
    summary.fit_rms_position_m = std::sqrt(position_sq / static_cast<double>(compared));
    summary.fit_rms_rotation_deg = std::sqrt(rotation_sq / static_cast<double>(compared));
  }

  // Images: hard links where the file system allows them, copies elsewhere.
  const fs::path cam0 = mav0 / "cam0";
  fs::create_directories(cam0 / "data", ec);
  if (ec) throw InputError((cam0 / "data").string(), 0, fmt::format("cannot create: {}", ec.message()));
  std::string list = "#timestamp [ns],filename\n";
  for (const auto& frame : frames) {
    const fs::path target = cam0 / "data" / frame.left.filename();
    fs::create_hard_link(frame.left, target, ec);
    if (ec) {
      copyFile(frame.left, target);
      ++summary.images_copied;
    } else {
      ++summary.images_linked;
    }
    list += fmt::format("{},{}\n", frame.t, frame.left.filename().string());
  }

  // Ground truth as it is (the images were taken at those poses), then the synthetic IMU.
  const fs::path gt_folder = mav0 / "state_groundtruth_estimate0";
  copyFile(gt_file, gt_folder / "data.csv");
  if (fs::is_regular_file(dataset.root() / "state_groundtruth_estimate0" / "sensor.yaml", ec))
    copyFile(dataset.root() / "state_groundtruth_estimate0" / "sensor.yaml", gt_folder / "sensor.yaml");
  writeEurocImu(mav0 / "imu0" / "data.csv", imu.samples);
  ImuCalibration calibration;
  calibration.rate_hz = options.rate_hz;
  calibration.gyroscope_noise_density = options.noise.gyroscope_noise_density;
  calibration.gyroscope_random_walk = options.noise.gyroscope_random_walk;
  calibration.accelerometer_noise_density = options.noise.accelerometer_noise_density;
  calibration.accelerometer_random_walk = options.noise.accelerometer_random_walk;
  const std::string what = options.noise.enabled
                               ? fmt::format("with EuRoC ADIS16448 noise and biases, seed {}", options.seed)
                               : std::string("noise-free and bias-free");
  writeImuSensorYaml(
      mav0 / "imu0" / "sensor.yaml", calibration,
      fmt::format("SYNTHETIC IMU (not measured), made by supervins add-imu from the ground truth {}", what));
  writeText(
      out / "SYNTHETIC_IMU.md",
      fmt::format("# Semi-real sequence: real images, SYNTHETIC IMU\n\n"
                  "The images, cam0 calibration and ground truth are copied (images hard-linked where possible) "
                  "from `{}`.\n"
                  "`mav0/imu0/` is NOT measured: `supervins add-imu` synthesised it from the ground truth with "
                  "the simulator's IMU model (motion splines fitted with {} s knots, then "
                  "omega = omega_body + b_g + n_g, f = R^T (a - g) + b_a + n_a), {}, at {} Hz from {} to {} s "
                  "({} samples).\n\n"
                  "The splines the IMU measures are within {:.4f} m RMS ({:.4f} m max) and {:.4f} deg RMS "
                  "({:.4f} deg max) of the ground truth.\n",
                  dataset.root().string(), options.knot_spacing_s, what, options.rate_hz, formatSeconds(timing.start),
                  formatSeconds(imu_end), imu.samples.size(), summary.fit_rms_position_m, summary.fit_max_position_m,
                  summary.fit_rms_rotation_deg, summary.fit_max_rotation_deg));
  // The camera's calibration and list last: an interrupted run leaves no dataset that looks complete.
  copyFile(dataset.root() / "cam0" / "sensor.yaml", cam0 / "sensor.yaml");
  writeText(cam0 / "data.csv", list);
  return summary;
}

}  // namespace supervins::sim
