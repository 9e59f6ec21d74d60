#include "supervins/io/pose_status.h"

#include <cmath>

#include <fmt/format.h>

#include "supervins/common/text_file.h"
#include "supervins/io/atomic_file.h"

namespace supervins {

std::filesystem::path poseStatusPath(const std::filesystem::path& trajectory) {
  return std::filesystem::path(trajectory.string() + ".status.csv");
}

void writePoseStatus(const std::filesystem::path& path, const std::vector<PoseWithStatus>& poses) {
  writeFileAtomically(path, [&](std::ostream& os) {
    os << "# t_ns,status,x,y,z,qx,qy,qz,qw  (status: tracking, or lost = dead reckoning while re-initialising; "
          "the TUM trajectory beside this file holds the tracking poses only)\n";
    for (const PoseWithStatus& s : poses) {
      const StampedPose& p = s.pose;
      os << fmt::format("{},{},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g}\n", p.t,
                        s.tracking ? "tracking" : "lost", p.p.x(), p.p.y(), p.p.z(), p.q.x(), p.q.y(), p.q.z(),
                        p.q.w());
    }
  });
}

std::vector<PoseWithStatus> readPoseStatus(const std::filesystem::path& path) {
  TextRowReader rows(path);
  std::vector<PoseWithStatus> out;
  while (rows.next()) {
    rows.expectFields(9);
    PoseWithStatus s;
    s.pose.t = rows.integer(0);
    const std::string_view status = rows.field(1);
    if (status == "tracking") {
      s.tracking = true;
    } else if (status == "lost") {
      s.tracking = false;
    } else {
      rows.fail(fmt::format("status '{}' is neither 'tracking' nor 'lost'", status));
    }
    s.pose.p = {rows.number(2), rows.number(3), rows.number(4)};
    s.pose.q = Eigen::Quaterniond(rows.number(8), rows.number(5), rows.number(6), rows.number(7));
    if (std::abs(s.pose.q.norm() - 1.0) > 1e-3) rows.fail("the quaternion is not of unit length");
    s.pose.q.normalize();
    if (!out.empty() && s.pose.t <= out.back().pose.t) rows.fail("time stamps must increase");
    out.push_back(s);
  }
  return out;
}

}  // namespace supervins
