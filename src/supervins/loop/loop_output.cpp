#include "supervins/loop/loop_output.h"

#include <fmt/format.h>
#include <fmt/ostream.h>

#include "supervins/io/atomic_file.h"

namespace supervins::loop {

void writeLoopEvents(const std::filesystem::path& path, const std::vector<LoopEvent>& events) {
  writeFileAtomically(path, [&](std::ostream& out) {
    out << "kind,query_t,candidate_t,query,candidate,candidate_session,score,normalised_score,matches,inliers,"
           "x,y,z,qx,qy,qz,qw,sigma_x,sigma_y,sigma_z,sigma_yaw_deg,rms_px,status,reverse_inliers\n";
    for (const LoopEvent& e : events) {
      const Eigen::Quaterniond q(e.T_candidate_query.linear());
      const Eigen::Vector3d& t = e.T_candidate_query.translation();
      const Eigen::Vector4d sigma = e.covariance.diagonal().cwiseMax(0.0).cwiseSqrt();
      fmt::print(out,
                 "{},{},{},{},{},{},{:.6f},{:.6f},{},{},{:.6f},{:.6f},{:.6f},{:.9f},{:.9f},{:.9f},{:.9f},{:.6f},{:.6f},"
                 "{:.6f},{:.4f},{:.3f},{},{}\n",
                 e.kind == LoopEvent::Kind::kRelocalisation ? "relocalisation" : "loop", formatSeconds(e.query_t),
                 formatSeconds(e.candidate_t), e.query, e.candidate, e.candidate_session, e.score, e.normalised_score,
                 e.matches, e.inliers, t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w(), sigma[0], sigma[1], sigma[2],
                 sigma[3] * 180.0 / 3.14159265358979323846, e.rms_reprojection_px, e.rejected ? "rejected" : "used", e.reverse_inliers);
    }
  });
}

namespace {

const char* outcomeName(LoopQueryRecord::Outcome outcome) {
  switch (outcome) {
    case LoopQueryRecord::Outcome::kNoCandidate: return "none";
    case LoopQueryRecord::Outcome::kRejected: return "rejected";
    case LoopQueryRecord::Outcome::kImplausible: return "implausible";
    case LoopQueryRecord::Outcome::kAccepted: return "accepted";
  }
  return "none";
}

}  // namespace

void writeLoopQueries(const std::filesystem::path& path, const std::vector<LoopQueryRecord>& records) {
  writeFileAtomically(path, [&](std::ostream& out) {
    out << "query,query_t,queried,best,best_t,best_session,score,normalised_score,previous_score,consistent,outcome,"
           "matches,inliers\n";
    for (const LoopQueryRecord& r : records) {
      const LoopQueryResult& d = r.detection;
      fmt::print(out, "{},{},{},{},{},{},{:.6f},{:.6f},{:.6f},{},{},{},{}\n", r.query, formatSeconds(r.query_t),
                 d.queried ? 1 : 0, d.has_winner ? static_cast<long long>(d.keyframe) : -1LL,
                 d.has_winner ? formatSeconds(r.best_t) : std::string("nan"), r.best_session, d.score,
                 d.normalised_score, d.previous_score, d.consistent_queries, outcomeName(r.outcome), r.matches,
                 r.inliers);
    }
  });
}

}  // namespace supervins::loop
