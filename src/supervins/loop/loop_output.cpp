#include "supervins/loop/loop_output.h"

#include <fmt/format.h>
#include <fmt/ostream.h>

#include "supervins/io/atomic_file.h"

namespace supervins::loop {

void writeLoopEvents(const std::filesystem::path& path, const std::vector<LoopEvent>& events) {
  writeFileAtomically(path, [&](std::ostream& out) {
    out << "kind,query_t,candidate_t,query,candidate,candidate_session,score,normalised_score,matches,inliers,"
           "x,y,z,qx,qy,qz,qw\n";
    for (const LoopEvent& e : events) {
      const Eigen::Quaterniond q(e.T_candidate_query.linear());
      const Eigen::Vector3d& t = e.T_candidate_query.translation();
      fmt::print(out, "{},{},{},{},{},{},{:.6f},{:.6f},{},{},{:.6f},{:.6f},{:.6f},{:.9f},{:.9f},{:.9f},{:.9f}\n",
                 e.kind == LoopEvent::Kind::kRelocalisation ? "relocalisation" : "loop", formatSeconds(e.query_t),
                 formatSeconds(e.candidate_t), e.query, e.candidate, e.candidate_session, e.score, e.normalised_score,
                 e.matches, e.inliers, t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w());
    }
  });
}

}  // namespace supervins::loop
