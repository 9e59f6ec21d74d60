#include "supervins/io/trajectory_io.h"

#include <cmath>
#include <fstream>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "supervins/common/error.h"
#include "supervins/common/text_file.h"
#include "supervins/io/atomic_file.h"

namespace supervins {

namespace {

// Quaternions in files are rounded; accept small deviations from unit length and normalise,
// but reject values that cannot be a rotation (zero, or far from unit length).
Eigen::Quaterniond checkedQuaternion(const TextRowReader& rows, double w, double x, double y, double z) {
  Eigen::Quaterniond q(w, x, y, z);
  const double n = q.norm();
  if (!(n > 0.9 && n < 1.1)) rows.fail(fmt::format("quaternion has norm {:.6f}, expected 1", n));
  q.normalize();
  return q;
}

// Positions farther than this from the origin [m] are not a trajectory: Earth-fixed (ECEF, UTM)
// coordinates stay below 1e7 m; 1e8 m is a quarter of the way to the Moon. Beyond it the
// squares the evaluation sums overflow (1e300 gave an infinite ATE, reported as a result).
constexpr double kMaxCoordinateM = 1e8;

Eigen::Vector3d checkedPosition(const TextRowReader& rows, double x, double y, double z) {
  for (const double v : {x, y, z})
    if (!(std::abs(v) <= kMaxCoordinateM))
      rows.fail(
          fmt::format("position coordinate {} is beyond {:g} m from the origin; is it in metres?", v, kMaxCoordinateM));
  return {x, y, z};
}

void appendChecked(const TextRowReader& rows, Trajectory& trajectory, const StampedPose& pose, std::size_t& repeated) {
  if (!trajectory.empty()) {
    if (pose.t == trajectory.back().t) {
      trajectory.back() = pose;
      ++repeated;
      return;
    }
    if (pose.t < trajectory.back().t)
      rows.fail(fmt::format("time stamp {} s is earlier than the previous line's {} s", formatSeconds(pose.t),
                            formatSeconds(trajectory.back().t)));
  }
  trajectory.push_back(pose);
}

void warnRepeated(const std::string& path, std::size_t repeated) {
  if (repeated > 0)
    spdlog::warn("{}: {} lines repeat the previous time stamp; the last of each kept (as the TUM tools do)", path,
                 repeated);
}

}  // namespace

Trajectory readTum(const std::filesystem::path& path) {
  TextRowReader rows(path);
  Trajectory trajectory;
  std::size_t repeated = 0;
  while (rows.next()) {
    rows.expectFields(8);
    StampedPose pose;
    pose.t = rows.seconds(0);
    pose.p = checkedPosition(rows, rows.number(1), rows.number(2), rows.number(3));
    pose.q = checkedQuaternion(rows, rows.number(7), rows.number(4), rows.number(5), rows.number(6));
    appendChecked(rows, trajectory, pose, repeated);
  }
  warnRepeated(rows.path(), repeated);
  if (trajectory.empty()) throw InputError(rows.path(), 0, "no poses in file");
  return trajectory;
}

void writeTum(const std::filesystem::path& path, const Trajectory& trajectory) {
  writeFileAtomically(path, [&](std::ostream& out) {
    out << "# timestamp[s] tx ty tz qx qy qz qw\n";
    for (const auto& pose : trajectory) {
      out << fmt::format("{} {} {} {} {} {} {} {}\n", formatSeconds(pose.t), pose.p.x(), pose.p.y(), pose.p.z(),
                         pose.q.x(), pose.q.y(), pose.q.z(), pose.q.w());
    }
  });
}

std::vector<GroundTruthState> readEurocStates(const std::filesystem::path& path) {
  TextRowReader rows(path);
  std::vector<GroundTruthState> states;
  std::size_t columns = 0;
  std::size_t repeated = 0;
  while (rows.next()) {
    if (columns == 0) {
      columns = rows.fieldCount();
      if (columns != 8 && columns != 17)
        rows.fail(fmt::format("expected 8 (t, p, q) or 17 (t, p, q, v, b_g, b_a) fields, found {}", columns));
    }
    rows.expectFields(columns);
    GroundTruthState s;
    s.pose.t = rows.integer(0);
    s.pose.p = checkedPosition(rows, rows.number(1), rows.number(2), rows.number(3));
    s.pose.q = checkedQuaternion(rows, rows.number(4), rows.number(5), rows.number(6), rows.number(7));
    if (columns == 17) {
      s.velocity = {rows.number(8), rows.number(9), rows.number(10)};
      s.gyro_bias = {rows.number(11), rows.number(12), rows.number(13)};
      s.accel_bias = {rows.number(14), rows.number(15), rows.number(16)};
      s.has_velocity_and_biases = true;
    }
    if (!states.empty() && s.pose.t <= states.back().pose.t) {
      if (s.pose.t == states.back().pose.t) {
        states.back() = s;
        ++repeated;
        continue;
      }
      rows.fail(
          fmt::format("time stamp {} ns is earlier than the previous line's {} ns", s.pose.t, states.back().pose.t));
    }
    states.push_back(s);
  }
  warnRepeated(rows.path(), repeated);
  if (states.empty()) throw InputError(rows.path(), 0, "no poses in file");
  return states;
}

Trajectory readEurocTrajectory(const std::filesystem::path& path) {
  const auto states = readEurocStates(path);
  Trajectory trajectory;
  trajectory.reserve(states.size());
  for (const auto& s : states) trajectory.push_back(s.pose);
  return trajectory;
}

void writeEurocStates(const std::filesystem::path& path, const std::vector<GroundTruthState>& states) {
  writeFileAtomically(path, [&](std::ostream& out) {
    out << "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z [], "
           "v_RS_R_x [m s^-1], v_RS_R_y [m s^-1], v_RS_R_z [m s^-1], b_w_RS_S_x [rad s^-1], b_w_RS_S_y [rad s^-1], "
           "b_w_RS_S_z [rad s^-1], b_a_RS_S_x [m s^-2], b_a_RS_S_y [m s^-2], b_a_RS_S_z [m s^-2]\n";
    for (const auto& s : states) {
      const auto& p = s.pose.p;
      const auto& q = s.pose.q;
      out << fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n", s.pose.t, p.x(), p.y(), p.z(), q.w(),
                         q.x(), q.y(), q.z(), s.velocity.x(), s.velocity.y(), s.velocity.z(), s.gyro_bias.x(),
                         s.gyro_bias.y(), s.gyro_bias.z(), s.accel_bias.x(), s.accel_bias.y(), s.accel_bias.z());
    }
  });
}

void writeEurocImu(const std::filesystem::path& path, const std::vector<ImuSample>& samples) {
  writeFileAtomically(path, [&](std::ostream& out) {
    out << "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],"
           "a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]\n";
    for (const auto& s : samples)
      out << fmt::format("{},{},{},{},{},{},{}\n", s.t, s.gyro.x(), s.gyro.y(), s.gyro.z(), s.accel.x(), s.accel.y(),
                         s.accel.z());
  });
}

Trajectory readKitti(const std::filesystem::path& path, const std::optional<std::filesystem::path>& times) {
  std::vector<TimestampNs> stamps;
  if (times) {
    TextRowReader time_rows(*times);
    while (time_rows.next()) {
      time_rows.expectFields(1);
      stamps.push_back(time_rows.seconds(0));
      if (stamps.size() > 1 && stamps.back() <= stamps[stamps.size() - 2]) time_rows.fail("time stamps must increase");
    }
  }
  TextRowReader rows(path);
  Trajectory trajectory;
  while (rows.next()) {
    rows.expectFields(12);
    Eigen::Matrix3d R;
    Eigen::Vector3d t;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) R(r, c) = rows.number(static_cast<std::size_t>(r * 4 + c));
      t(r) = rows.number(static_cast<std::size_t>(r * 4 + 3));
    }
    const double det = R.determinant();
    if (!(det > 0.9 && det < 1.1)) rows.fail(fmt::format("rotation block has determinant {:.6f}, expected 1", det));
    StampedPose pose;
    const std::size_t index = trajectory.size();
    if (times) {
      if (index >= stamps.size()) rows.fail(fmt::format("more poses than time stamps in {}", times->string()));
      pose.t = stamps[index];
    } else {
      pose.t = static_cast<TimestampNs>(index) * kNsPerSecond;
    }
    pose.p = checkedPosition(rows, t.x(), t.y(), t.z());
    pose.q = Eigen::Quaterniond(R).normalized();
    trajectory.push_back(pose);
  }
  if (trajectory.empty()) throw InputError(rows.path(), 0, "no poses in file");
  if (times && stamps.size() != trajectory.size())
    throw InputError(times->string(), 0,
                     fmt::format("{} time stamps for {} poses in {}", stamps.size(), trajectory.size(), rows.path()));
  return trajectory;
}

TrajectoryFormat detectTrajectoryFormat(const std::filesystem::path& path) {
  TextRowReader probe(path);
  if (!probe.next()) throw InputError(probe.path(), 0, "no poses in file");
  const std::size_t fields = probe.fieldCount();
  const bool is_csv = path.extension() == ".csv";
  if (fields == 12) return TrajectoryFormat::kKitti;
  if (fields == 17 || (fields == 8 && is_csv)) return TrajectoryFormat::kEurocCsv;
  if (fields == 8) return TrajectoryFormat::kTum;
  probe.fail(
      fmt::format("cannot tell the trajectory format: {} fields (TUM has 8, KITTI 12, EuRoC CSV 8 or 17)", fields));
}

Trajectory readTrajectory(const std::filesystem::path& path) {
  switch (detectTrajectoryFormat(path)) {
    case TrajectoryFormat::kKitti:
      return readKitti(path);
    case TrajectoryFormat::kEurocCsv:
      return readEurocTrajectory(path);
    case TrajectoryFormat::kTum:
      break;
  }
  return readTum(path);
}

}  // namespace supervins
