#include "supervins/loop/loop_closure.h"

#include <algorithm>
#include <chrono>
#include <ctime>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "supervins/common/error.h"
#include "supervins/loop/map_file.h"

namespace supervins::loop {

namespace {

constexpr int kRunSession = 1;
constexpr int kMapSession = 0;

double threadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double millisecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

LoopClosure::LoopClosure(std::shared_ptr<const Vocabulary> vocabulary, LoopClosureConfig config,
                         std::unique_ptr<KeyframeMatcher> matcher)
    : vocabulary_(std::move(vocabulary)),
      config_(config),
      matcher_(matcher ? std::move(matcher) : std::make_unique<NearestNeighbourMatcher>(config.matcher)),
      detector_(config.detector),
      verifier_(config.verifier),
      graph_(config.pose_graph) {
  if (!vocabulary_) throw std::invalid_argument("LoopClosure needs a vocabulary");
  if (!(config_.optimisation_core_share > 0.0 && config_.optimisation_core_share <= 1.0)) {
    throw std::invalid_argument(
        fmt::format("loop closure: optimisation_core_share must be in (0, 1], got {}", config_.optimisation_core_share));
  }
  if (config_.asynchronous) {
    detection_thread_ = std::thread([this] { detectionLoop(); });
    optimisation_thread_ = std::thread([this] { optimisationLoop(); });
  }
}

LoopClosure::~LoopClosure() {
  {
    std::lock_guard lock(state_mutex_);
    stop_ = true;
  }
  work_cv_.notify_all();
  if (detection_thread_.joinable()) detection_thread_.join();
  if (optimisation_thread_.joinable()) optimisation_thread_.join();
}

void LoopClosure::rethrowWorkerError() {
  std::lock_guard lock(state_mutex_);
  if (worker_error_) std::rethrow_exception(worker_error_);
}

void LoopClosure::addKeyframe(const LoopKeyframeInput& keyframe) {
  if (!config_.asynchronous) {
    process(keyframe);
    bool optimise = false;
    {
      std::lock_guard lock(state_mutex_);
      optimise = std::exchange(optimise_requested_, false);
    }
    if (optimise) optimiseNow();
    return;
  }
  std::unique_lock lock(state_mutex_);
  if (worker_error_) std::rethrow_exception(worker_error_);
  idle_cv_.wait(lock, [&] { return queue_.size() < config_.queue_capacity || worker_error_ || stop_; });
  if (worker_error_) std::rethrow_exception(worker_error_);
  queue_.push_back(keyframe);
  lock.unlock();
  work_cv_.notify_all();
}

void LoopClosure::flush() {
  if (config_.asynchronous) {
    std::unique_lock lock(state_mutex_);
    ++flushing_;
    work_cv_.notify_all();  // an optimisation waiting out its budget pause starts now
    idle_cv_.wait(lock, [&] {
      return (queue_.empty() && !detecting_ && !optimise_requested_ && !optimising_) || worker_error_ != nullptr;
    });
    --flushing_;
  }
  rethrowWorkerError();
}

void LoopClosure::detectionLoop() {
  for (;;) {
    LoopKeyframeInput keyframe;
    {
      std::unique_lock lock(state_mutex_);
      work_cv_.wait(lock, [&] { return stop_ || (!queue_.empty() && !worker_error_); });
      if (stop_) return;
      keyframe = std::move(queue_.front());
      queue_.pop_front();
      detecting_ = true;
    }
    idle_cv_.notify_all();  // room in the queue
    try {
      process(keyframe);
    } catch (...) {
      std::lock_guard lock(state_mutex_);
      worker_error_ = std::current_exception();
    }
    {
      std::lock_guard lock(state_mutex_);
      detecting_ = false;
    }
    work_cv_.notify_all();
    idle_cv_.notify_all();
  }
}

void LoopClosure::requestOptimisation() {
  {
    std::lock_guard lock(state_mutex_);
    optimise_requested_ = true;
  }
  work_cv_.notify_all();
}

void LoopClosure::optimisationLoop() {
  auto not_before = std::chrono::steady_clock::time_point::min();
  for (;;) {
    {
      std::unique_lock lock(state_mutex_);
      work_cv_.wait(lock, [&] { return stop_ || optimise_requested_; });
      if (stop_) return;
      // The CPU budget (LoopClosureConfig::optimisation_core_share): wait out the pause the last
      // optimisation earned, unless someone is waiting for the result.
      work_cv_.wait_until(lock, not_before, [&] { return stop_ || flushing_ > 0; });
      if (stop_) return;
      optimise_requested_ = false;
      optimising_ = true;
    }
    double cpu = 0.0;
    try {
      cpu = optimiseNow();
    } catch (...) {
      std::lock_guard lock(state_mutex_);
      worker_error_ = std::current_exception();
    }
    not_before = std::chrono::steady_clock::now() +
                 std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                     std::chrono::duration<double>(cpu * (1.0 / config_.optimisation_core_share - 1.0)));
    {
      std::lock_guard lock(state_mutex_);
      optimising_ = false;
    }
    idle_cv_.notify_all();
  }
}

double LoopClosure::optimiseNow() {
  // Optimise a copy so that keyframes keep arriving meanwhile; merge unless a relocalisation
  // moved the session in between (then the copy is stale: optimise again).
  PoseGraph snapshot;
  std::uint64_t generation = 0;
  {
    std::lock_guard lock(graph_mutex_);
    snapshot = graph_;
    generation = graph_generation_;
  }
  const auto start = std::chrono::steady_clock::now();
  const double cpu_start = threadCpuSeconds();
  const PoseGraphSummary summary = snapshot.optimize();
  const double ms = millisecondsSince(start);
  const double cpu_ms = 1e3 * (threadCpuSeconds() - cpu_start);
  bool stale = false;
  {
    std::lock_guard lock(graph_mutex_);
    if (generation == graph_generation_) {
      graph_.adopt(snapshot);
      ++stats_.optimisations;
      stats_.last_optimisation_ms = ms;
    } else {
      stale = true;
    }
    stats_.optimisation_cpu_ms_total += cpu_ms;
  }
  spdlog::debug("loop: pose graph of {} nodes optimised in {:.1f} ms ({:.1f} ms CPU, {} iterations, {}, cost {:.3g} -> "
                "{:.3g}){}",
                snapshot.size(), ms, cpu_ms, summary.iterations, summary.iterative ? "CGNR" : "Cholesky",
                summary.initial_cost, summary.final_cost, stale ? ", discarded (relocalised meanwhile)" : "");
  if (stale) {
    if (config_.asynchronous) {
      requestOptimisation();
    } else {
      return cpu_ms / 1e3 + optimiseNow();
    }
  }
  return cpu_ms / 1e3;
}

KeyframeIndex LoopClosure::eligibleBefore(TimestampNs t) const {
  // This run's keyframes are keyframes_[session_start_ ..), in time order.
  const TimestampNs limit = t - static_cast<TimestampNs>(config_.exclude_recent_s * 1e9);
  const auto first = keyframes_.begin() + session_start_;
  const auto it = std::upper_bound(first, keyframes_.end(), limit,
                                   [](TimestampNs value, const LoopKeyframe& kf) { return value < kf.t; });
  return static_cast<KeyframeIndex>(it - keyframes_.begin());
}

void LoopClosure::process(const LoopKeyframeInput& input) {
  const auto start = std::chrono::steady_clock::now();
  std::lock_guard data_lock(data_mutex_);
  LoopKeyframe keyframe = makeLoopKeyframe(input, vocabulary_->dimension(), config_.descriptor_storage);
  if (keyframes_.size() > session_start_ && input.t <= keyframes_.back().t) {
    throw InputError(fmt::format("loop keyframe at t = {} is not after the previous one ({})", formatSeconds(input.t),
                                 formatSeconds(keyframes_.back().t)));
  }
  BowVector bow;
  FeatureVector direct;
  vocabulary_->transform(input.descriptors, bow, &direct, config_.direct_index_level);

  const auto index = static_cast<KeyframeIndex>(keyframes_.size());
  keyframe.index = index;
  keyframe.session = kRunSession;
  {
    std::lock_guard lock(graph_mutex_);
    graph_.addNode(input.t, kRunSession, input.T_world_body);
    ++stats_.keyframes;
    stats_.keyframe_bytes += keyframe.memoryBytes();
  }
  const double previous_score = index > session_start_ ? l1Score(bow, database_.bow(index - 1)) : 0.0;
  const std::optional<LoopCandidate> candidate =
      detector_.detect(database_, bow, previous_score, index, eligibleBefore(input.t));
  LoopQueryRecord record;
  record.query = index;
  record.query_t = input.t;
  record.detection = detector_.lastQuery();
  if (record.detection.has_winner) {
    record.best_t = keyframes_[record.detection.keyframe].t;
    record.best_session = keyframes_[record.detection.keyframe].session;
  }
  database_.add(std::move(bow), std::move(direct));
  keyframes_.push_back(std::move(keyframe));
  const LoopKeyframe& query = keyframes_.back();

  if (candidate) {
    const LoopKeyframe& old = keyframes_[candidate->keyframe];
    matcher_->match(query, database_.direct(index), old, database_.direct(candidate->keyframe), matches_);
    Eigen::Matrix3d R_query, R_old;
    {
      std::lock_guard lock(graph_mutex_);
      R_query = graph_.node(index).T_world_body_vio.linear();
      R_old = graph_.node(candidate->keyframe).T_world_body_vio.linear();
      ++stats_.candidates;
    }
    VerificationOutcome outcome = verifier_.verify(query, old, matches_, R_query, R_old);
    if (outcome.loop && config_.both_directions) {
      matcher_->match(old, database_.direct(candidate->keyframe), query, database_.direct(index), reverse_matches_);
      const VerificationOutcome reverse = verifier_.verify(old, query, reverse_matches_, R_old, R_query);
      double chi2 = 0.0;
      std::optional<VerifiedLoop> fused;
      if (reverse.loop)
        fused = fuseDirections(*outcome.loop, *reverse.loop, R_query, R_old, config_.max_direction_chi2, &chi2);
      if (fused) {
        outcome.loop = std::move(fused);
      } else {
        spdlog::debug("loop: keyframe {} vs {}: reverse direction {}; forward pose kept", index, candidate->keyframe,
                      reverse.loop ? fmt::format("disagrees (chi2 {:.1f})", chi2) : reverse.rejection);
      }
    }
    record.matches = outcome.matches;
    record.inliers = outcome.inliers;
    record.outcome = LoopQueryRecord::Outcome::kRejected;
    if (!outcome.loop) {
      spdlog::debug("loop: candidate {} (t={:.3f}) for keyframe {} (t={:.3f}) rejected, {} putative matches: {}",
                    candidate->keyframe, toSeconds(old.t), index, toSeconds(query.t), matches_.size(),
                    outcome.rejection);
    } else {
      LoopEvent event;
      event.query = index;
      event.candidate = candidate->keyframe;
      event.query_t = query.t;
      event.candidate_t = old.t;
      event.candidate_session = old.session;
      event.score = candidate->score;
      event.normalised_score = candidate->normalised_score;
      event.matches = outcome.matches;
      event.inliers = outcome.inliers;
      event.T_candidate_query = outcome.loop->T_candidate_query;
      event.covariance = outcome.loop->covariance;
      event.rms_reprojection_px = outcome.loop->rms_reprojection_px;
      event.reverse_inliers = outcome.loop->reverse_inliers;
      std::optional<std::string> implausible;
      {
        std::lock_guard lock(graph_mutex_);
        if (old.session == kMapSession && !graph_.sessionAnchored(kRunSession)) {
          // First loop into the loaded map: move the whole run there at once (the optimiser
          // would otherwise have to pull it from wherever the VIO started).
          const Eigen::Isometry3d in_map = graph_.pose(candidate->keyframe) * event.T_candidate_query;
          graph_.transformSession(kRunSession, FourDofTransform::between(graph_.pose(index), in_map));
          ++graph_generation_;
          event.kind = LoopEvent::Kind::kRelocalisation;
        } else {
          implausible = graph_.implausibleLoop(candidate->keyframe, index, event.T_candidate_query, event.covariance);
        }
        if (!implausible) {
          graph_.addLoopEdge(candidate->keyframe, index, event.T_candidate_query, event.covariance);
          events_.push_back(event);
          ++stats_.accepted;
          record.outcome = LoopQueryRecord::Outcome::kAccepted;
        } else {
          ++stats_.implausible;
          record.outcome = LoopQueryRecord::Outcome::kImplausible;
        }
      }
      if (implausible) {
        spdlog::info("loop: keyframe {} matches keyframe {} ({} inliers), but {}: ignored", index, candidate->keyframe,
                     outcome.inliers, *implausible);
      } else {
        spdlog::info("loop: keyframe {} ({}) matches {} keyframe {} ({}): {} inliers of {} matches, score {:.3f}",
                     index, formatSeconds(query.t), old.session == kMapSession ? "map" : "earlier", candidate->keyframe,
                     formatSeconds(old.t), outcome.inliers, outcome.matches, candidate->normalised_score);
        requestOptimisation();
      }
    }
  }
  std::lock_guard lock(graph_mutex_);
  stats_.detection_ms_total += millisecondsSince(start);
  if (config_.record_queries) query_records_.push_back(record);
}

FourDofTransform LoopClosure::correction() const {
  std::lock_guard lock(graph_mutex_);
  return graph_.drift(kRunSession);
}

Trajectory LoopClosure::keyframeTrajectory() const {
  std::lock_guard lock(graph_mutex_);
  Trajectory trajectory;
  for (const PoseGraphNode& node : graph_.nodes()) {
    if (node.session != kRunSession) continue;
    const Eigen::Isometry3d T = node.pose();
    StampedPose pose;
    pose.t = node.t;
    pose.p = T.translation();
    pose.q = Eigen::Quaterniond(T.linear()).normalized();
    trajectory.push_back(pose);
  }
  return trajectory;
}

std::vector<LoopEvent> LoopClosure::events() const {
  std::lock_guard lock(graph_mutex_);
  std::vector<LoopEvent> events = events_;
  // Which loop edges the graph has switched off since (matched by their two nodes).
  for (LoopEvent& e : events) {
    for (const PoseGraphEdge& edge : graph_.edges()) {
      if (edge.loop && edge.from == e.candidate && edge.to == e.query) e.rejected = edge.rejected;
    }
  }
  return events;
}

std::vector<LoopQueryRecord> LoopClosure::queryRecords() const {
  std::lock_guard lock(graph_mutex_);
  return query_records_;
}

LoopClosureStats LoopClosure::stats() const {
  std::lock_guard lock(graph_mutex_);
  return stats_;
}

bool LoopClosure::relocalised() const {
  std::lock_guard lock(graph_mutex_);
  return graph_.sessionAnchored(kRunSession);
}

PoseGraph LoopClosure::poseGraph() const {
  std::lock_guard lock(graph_mutex_);
  return graph_;
}

void LoopClosure::loadMap(const std::filesystem::path& path) {
  flush();
  MapContents map = readMap(path);
  if (map.kind != vocabulary_->kind()) {
    throw InputError(path.string(), 0,
                     fmt::format("this map was made with {} descriptors, but this run uses {}; it cannot be reused",
                                 map.kind.describe(), vocabulary_->kind().describe()));
  }
  std::lock_guard data_lock(data_mutex_);
  if (!keyframes_.empty()) throw std::logic_error("LoopClosure::loadMap must come before the first keyframe");
  if (map.vocabulary_fingerprint != vocabulary_->fingerprint() ||
      map.direct_index_level != config_.direct_index_level) {
    // Another vocabulary (or level) indexed it: index the stored descriptors again.
    spdlog::info("loop: map {} was indexed with another vocabulary; re-indexing its {} keyframes", path.string(),
                 map.keyframes.size());
    DescriptorMatrix floats;
    for (std::size_t k = 0; k < map.keyframes.size(); ++k) {
      map.keyframes[k].descriptors.toFloat(floats);
      vocabulary_->transform(floats, map.bows[k], &map.directs[k], config_.direct_index_level);
    }
  }
  for (std::size_t k = 0; k < map.keyframes.size(); ++k) {
    CompactDescriptors& d = map.keyframes[k].descriptors;
    if (d.storage() != config_.descriptor_storage) d = CompactDescriptors::fromFloat(d.toFloat(), config_.descriptor_storage);
    database_.add(std::move(map.bows[k]), std::move(map.directs[k]));
    keyframes_.push_back(std::move(map.keyframes[k]));
  }
  session_start_ = static_cast<KeyframeIndex>(keyframes_.size());
  std::lock_guard lock(graph_mutex_);
  graph_ = PoseGraph::fromParts(config_.pose_graph, std::move(map.nodes), std::move(map.edges));
  stats_.map_keyframes = keyframes_.size();
  for (const LoopKeyframe& kf : keyframes_) stats_.keyframe_bytes += kf.memoryBytes();
  spdlog::info("loop: loaded map {} with {} keyframes", path.string(), keyframes_.size());
}

void LoopClosure::saveMap(const std::filesystem::path& path) {
  flush();
  std::lock_guard data_lock(data_mutex_);
  MapContents map;
  map.kind = vocabulary_->kind();
  map.vocabulary_fingerprint = vocabulary_->fingerprint();
  map.direct_index_level = config_.direct_index_level;
  std::vector<std::uint32_t> new_index(keyframes_.size(), std::numeric_limits<std::uint32_t>::max());
  {
    std::lock_guard lock(graph_mutex_);
    // A run that loaded a map but never relocalised lives in another frame: keep it out.
    const bool keep_run = session_start_ == 0 || graph_.sessionAnchored(kRunSession);
    if (!keep_run) {
      spdlog::warn("loop: this run never relocalised into the loaded map; the saved map holds only the loaded one");
    }
    for (std::size_t k = 0; k < keyframes_.size(); ++k) {
      if (k >= session_start_ && !keep_run) break;
      new_index[k] = static_cast<std::uint32_t>(map.keyframes.size());
      map.keyframes.push_back(keyframes_[k]);
      map.bows.push_back(database_.bow(static_cast<KeyframeIndex>(k)));
      map.directs.push_back(database_.direct(static_cast<KeyframeIndex>(k)));
      // The corrected pose becomes the keyframe's pose for good.
      PoseGraphNode node = graph_.node(static_cast<NodeIndex>(k));
      node.T_world_body_vio = node.pose();
      map.nodes.push_back(node);
    }
    for (const PoseGraphEdge& e : graph_.edges()) {
      if (new_index[e.from] == std::numeric_limits<std::uint32_t>::max() ||
          new_index[e.to] == std::numeric_limits<std::uint32_t>::max()) {
        continue;
      }
      PoseGraphEdge kept = e;
      kept.from = new_index[e.from];
      kept.to = new_index[e.to];
      map.edges.push_back(kept);
    }
  }
  writeMap(path, map);
}

}  // namespace supervins::loop
