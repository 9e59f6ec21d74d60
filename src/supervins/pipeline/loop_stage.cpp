#include "supervins/pipeline/loop_stage.h"

#include <algorithm>
#include <chrono>
#include <limits>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "supervins/camera/camera_factory.h"
#include "supervins/common/error.h"
#include "supervins/loop/four_dof.h"
#include "supervins/loop/vocabulary.h"
#include "supervins/nn/superpoint.h"

namespace supervins {

namespace {

std::shared_ptr<const loop::Vocabulary> loadVocabulary(const std::filesystem::path& path) {
  if (path.empty()) throw ConfigError("command line", "vocabulary", "loop closure needs a vocabulary file");
  return std::make_shared<const loop::Vocabulary>(loop::Vocabulary::load(path));
}

}  // namespace

LoopStage::LoopStage(const DatasetSource& dataset, const VinsConfig& config, LoopStageOptions options)
    : dataset_(dataset),
      cam0_calibration_(config.cameras.at(0)),
      options_(std::move(options)),
      thinning_(options_.thinning) {
  cam0_ = camera::makeCameraModel(cam0_calibration_);
  T_body_cam_ = config.estimator.T_body_cam.at(0);
  window_frames_ = static_cast<std::size_t>(std::max(config.estimator.window_size, 0)) + 1;
  auto vocabulary = loadVocabulary(options_.vocabulary);
  extractor_ = loop::makeDescriptorExtractor(options_.extractor);
  if (!(vocabulary->kind() == extractor_->kind()))
    throw InputError(options_.vocabulary.string(), 0,
                     fmt::format("the vocabulary was trained on {} descriptors, but the loop extractor gives {}; "
                                 "train one for it with `supervins vocab train` or pass the matching --vocabulary",
                                 vocabulary->kind().describe(), extractor_->kind().describe()));

  loop::LoopClosureConfig loop_config = options_.loop;
  loop_config.asynchronous = !options_.deterministic;
  const Eigen::Vector4d& k = cam0_calibration_.intrinsics;
  loop_config.verifier.focal_length_px = 0.5 * (k[0] + k[1]);
  loop_ = std::make_unique<loop::LoopClosure>(std::move(vocabulary), loop_config);
  if (!options_.load_map.empty()) {
    loop_->loadMap(options_.load_map);
    spdlog::info("loop: loaded map {} ({} keyframes)", options_.load_map.string(), loop_->stats().map_keyframes);
  }
  if (options_.use_frontend_features) frame_features_ = std::make_shared<FrameFeatureRing>();
  if (!options_.deterministic) {
    queue_.emplace(options_.queue_capacity);
    worker_ = std::thread([this] { workerLoop(); });
  }
}

LoopStage::~LoopStage() {
  if (worker_.joinable()) {
    queue_->abandon();
    worker_.join();
  }
}

void LoopStage::observe(const EstimatorUpdate& update) {
  if (finished_) return;
  rethrowWorkerError();
  if (update.status != EstimatorStatus::kTracking || update.window.empty()) {
    // No trustworthy window (initialising, or a failure: its poses are dead reckoning). The
    // keyframes of the last good window that were never marginalised are dropped with it.
    previous_window_.clear();
    retainFrontendFeatures(update);
    return;
  }
  T_body_cam_ = update.T_body_cam0;
  emitLeaving(previous_window_, update.window.front().t);
  previous_window_ = update.window;  // copy-assignment reuses the elements' storage
  retainFrontendFeatures(update);  // after emitLeaving: the leaving keyframes needed theirs
}

void LoopStage::retainFrontendFeatures(const EstimatorUpdate& update) {
  if (!frame_features_) return;
  // Needed: the features of every frame the window holds (any may become a loop keyframe when it
  // leaves; while initialising the update names them without a window) and of those the front
  // end is ahead with. An update that names none (a failure): as many of the newest frames as the
  // window holds, and the front end's lead.
  if (update.window_times.empty()) {
    frame_features_->retainNewest(window_frames_ + kFrontendLead);
  } else {
    frame_features_->retain(update.window_times, update.t - 1);
  }
}

void LoopStage::emitLeaving(const std::vector<WindowKeyframe>& previous, TimestampNs oldest_now) {
  for (const WindowKeyframe& keyframe : previous) {
    if (keyframe.t >= oldest_now) break;  // oldest first: the rest are still in the window
    submit(keyframe, true);
  }
}

void LoopStage::submit(const WindowKeyframe& keyframe, bool may_drop) {
  if (keyframe.t <= last_submitted_t_) return;
  last_submitted_t_ = keyframe.t;
  StampedPose pose = keyframe.T_world_body;
  pose.t = keyframe.t;
  if (!thinning_.keep(pose)) {
    ++thinned_;
    return;
  }
  std::shared_ptr<const FrameFeatures> features;
  if (frame_features_) {
    features = frame_features_->find(keyframe.t);
    if (features && !usable(*features)) {
      ++not_usable_;
      features.reset();
    }
  }
  if (options_.deterministic) {
    describe(PendingKeyframe{keyframe, T_body_cam_, std::move(features)});
    return;
  }
  // The VIO must not wait for loop closure: when the worker is a full queue behind, this
  // keyframe is skipped (the pose graph links the neighbours it does get with their VIO
  // relative pose, which stays right). Only the final flush waits.
  if (may_drop && in_flight_.load(std::memory_order_acquire) >= options_.queue_capacity) {
    if (dropped_++ == 0)
      spdlog::warn(
          "loop closure: keyframe extraction is {} keyframes behind; skipping keyframes so that VIO "
          "does not wait",
          options_.queue_capacity);
    return;
  }
  in_flight_.fetch_add(1, std::memory_order_acq_rel);
  if (!queue_->push(PendingKeyframe{keyframe, T_body_cam_, std::move(features)})) rethrowWorkerError();
}

void LoopStage::finish() {
  if (finished_) return;
  finished_ = true;
  rethrowWorkerError();
  for (const WindowKeyframe& keyframe : previous_window_) submit(keyframe, false);
  if (worker_.joinable()) {
    queue_->close();
    worker_.join();
  }
  rethrowWorkerError();
  loop_->flush();
}

void LoopStage::workerLoop() {
  try {
    while (auto pending = queue_->pop()) {
      describe(*pending);
      in_flight_.fetch_sub(1, std::memory_order_acq_rel);
    }
  } catch (...) {
    worker_error_ = std::current_exception();
    worker_failed_.store(true, std::memory_order_release);  // publishes worker_error_
    queue_->abandon();
  }
}

void LoopStage::rethrowWorkerError() {
  if (!worker_failed_.load(std::memory_order_acquire)) return;
  if (worker_.joinable()) worker_.join();
  std::rethrow_exception(worker_error_);
}

const CameraFrameRef& LoopStage::frameAt(TimestampNs t) const {
  const auto& frames = dataset_.frames();
  auto it = std::lower_bound(frames.begin(), frames.end(), t,
                             [](const CameraFrameRef& f, TimestampNs value) { return f.t < value; });
  if (it == frames.end() || it->t != t)
    throw std::logic_error(fmt::format("loop: keyframe t = {} ns is not a frame of the dataset", t));
  return *it;
}

bool LoopStage::usable(const FrameFeatures& features) {
  if (features.weights == checked_weights_ && !checked_weights_.empty()) return checked_usable_;
  checked_weights_ = features.weights;
  const loop::DescriptorKind& kind = extractor_->kind();
  std::error_code error;
  const bool same_weights =
      !options_.extractor.weights.empty() &&
      std::filesystem::equivalent(features.weights, options_.extractor.weights, error) && !error;
  const loop::DescriptorKind front_end{features.extractor, features.descriptor_dim};
  checked_usable_ = front_end == kind && same_weights;
  if (checked_usable_) {
    spdlog::info("loop closure: keyframes are described with the front end's {} features ({}), no second extraction",
                 kind.describe(), features.weights);
  } else {
    spdlog::info(
        "loop closure: the front end's features are {} from {}, the vocabulary's space is {} from {}: keyframes "
        "are extracted again",
        front_end.describe(), features.weights, kind.describe(), options_.extractor.weights.string());
  }
  return checked_usable_;
}

void LoopStage::describe(const PendingKeyframe& pending) {
  const auto start = std::chrono::steady_clock::now();
  const WindowKeyframe& keyframe = pending.keyframe;
  landmark_pixels_.clear();
  for (const WindowLandmarkObservation& o : keyframe.landmarks) landmark_pixels_.push_back(o.uv.cast<float>());

  if (const FrameFeatures* f = pending.features.get()) {
    // The front end's network output: keypoints already in original pixels; the landmarks are
    // sampled in its dense map, whose pixels are the network image's (u = (x + 0.5) W / w - 0.5).
    const double sx = static_cast<double>(f->network_size.x()) / f->image_size.x();
    const double sy = static_cast<double>(f->network_size.y()) / f->image_size.y();
    bool sampled = false;
    if (f->hasDenseMap()) {
      network_pixels_.resize(landmark_pixels_.size());
      for (std::size_t j = 0; j < landmark_pixels_.size(); ++j)
        network_pixels_[j] = Eigen::Vector2f(static_cast<float>((landmark_pixels_[j].x() + 0.5) * sx - 0.5),
                                             static_cast<float>((landmark_pixels_[j].y() + 0.5) * sy - 0.5));
      landmark_descriptors_.resize(network_pixels_.size() * static_cast<std::size_t>(f->descriptor_dim));
      nn::sampleDenseDescriptors(f->dense.data(), f->cells_high, f->cells_wide, f->descriptor_dim,
                                 f->network_size.x(), f->network_size.y(), network_pixels_.data(),
                                 network_pixels_.size(), landmark_descriptors_.data());
      sampled = true;
    }
    // The duplicate radius is one descriptor cell: 8 network pixels, more original ones when
    // the network saw a downscaled image.
    const double cell_scale = std::max(1.0, 1.0 / std::min(sx, sy));
    buildInput(pending, f->image_size, f->keypoints, f->descriptors.data(), sampled,
               options_.duplicate_radius_px * cell_scale);
    spdlog::debug("loop: keyframe t = {} from the front end: {} keypoints, {} landmarks, {} features", keyframe.t,
                  f->size(), keyframe.landmarks.size(), input_.pixels.size());
  } else {
    image_ = dataset_.loadFrameImage(frameAt(keyframe.t), 0, cam0_calibration_);
    extractor_->extract(image_, features_);
    const bool sampled = extractor_->describeAt(landmark_pixels_, landmark_descriptors_);
    buildInput(pending, Eigen::Vector2i(image_.cols, image_.rows), features_.keypoints, features_.descriptors.data(),
               sampled, options_.duplicate_radius_px);
  }
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  if (pending.features) {
    frontend_ms_total_ += ms;
    from_frontend_.fetch_add(1, std::memory_order_relaxed);
  } else {
    extraction_ms_total_ += ms;
    extracted_.fetch_add(1, std::memory_order_relaxed);
  }
  loop_->addKeyframe(input_);
  keyframe_vio_.push_back(keyframe.T_world_body);
  keyframe_vio_.back().t = keyframe.t;
}

void LoopStage::buildInput(const PendingKeyframe& pending, Eigen::Vector2i image_size,
                           const std::vector<Eigen::Vector2f>& keypoints, const float* descriptors, bool sampled,
                           double duplicate_radius_px) {
  const WindowKeyframe& keyframe = pending.keyframe;
  const int dim = extractor_->kind().dimension;
  const auto descriptor = [&](std::size_t i) { return descriptors + i * static_cast<std::size_t>(dim); };

  loop::LoopKeyframeInput& in = input_;
  in.t = keyframe.t;
  in.T_world_body = keyframe.T_world_body.isometry();
  in.T_body_cam = pending.T_body_cam;
  in.image_size = image_size;
  in.pixels.clear();
  in.normalized.clear();
  in.points_world.clear();
  std::vector<float>& rows = rows_;
  rows.clear();
  const double r2 = duplicate_radius_px * duplicate_radius_px;
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

  // Keypoints within the radius of a landmark are dropped (duplicates of it), and the nearest
  // one lends its descriptor to the landmark when the extractor cannot describe arbitrary points.
  std::vector<int>& nearest = nearest_;
  std::vector<char>& taken = taken_;
  nearest.assign(keyframe.landmarks.size(), -1);
  taken.assign(keypoints.size(), 0);
  for (std::size_t j = 0; j < keyframe.landmarks.size(); ++j) {
    double best = r2;
    for (std::size_t i = 0; i < keypoints.size(); ++i) {
      const double d2 = (keypoints[i] - landmark_pixels_[j]).cast<double>().squaredNorm();
      if (d2 > r2) continue;
      taken[i] = 1;
      if (d2 <= best) {
        best = d2;
        nearest[j] = static_cast<int>(i);
      }
    }
  }

  for (std::size_t j = 0; j < keyframe.landmarks.size(); ++j) {
    const WindowLandmarkObservation& o = keyframe.landmarks[j];
    const float* d = nullptr;
    if (sampled) {
      d = landmark_descriptors_.data() + j * static_cast<std::size_t>(dim);
    } else if (nearest[j] >= 0) {
      d = descriptor(static_cast<std::size_t>(nearest[j]));
    } else {
      continue;  // nothing describes this spot
    }
    if (!o.p_world.allFinite()) continue;
    in.pixels.push_back(o.uv.cast<float>());
    in.normalized.push_back(o.xy);
    in.points_world.push_back(o.p_world);
    rows.insert(rows.end(), d, d + dim);
  }
  for (std::size_t i = 0; i < keypoints.size(); ++i) {
    if (taken[i] != 0) continue;
    const Eigen::Vector3d ray = cam0_->unproject(keypoints[i].cast<double>());
    if (!(ray.z() > 1e-6)) continue;  // not on the normalised plane (wide fisheye edge)
    in.pixels.push_back(keypoints[i]);
    in.normalized.push_back(ray.head<2>() / ray.z());
    in.points_world.emplace_back(kNaN, kNaN, kNaN);
    const float* d = descriptor(i);
    rows.insert(rows.end(), d, d + dim);
  }
  in.descriptors =
      Eigen::Map<const loop::DescriptorMatrix>(rows.data(), static_cast<Eigen::Index>(in.pixels.size()), dim);
}

Trajectory LoopStage::correctedTrajectory(const Trajectory& vio) const {
  const Trajectory corrected = loop_->keyframeTrajectory();
  if (corrected.empty() || keyframe_vio_.empty()) return vio;
  // Per keyframe: the transform taking its VIO pose to its corrected one (4-DoF by the pose
  // graph's construction), looked up by time.
  std::vector<std::pair<TimestampNs, Eigen::Isometry3d>> deltas;
  deltas.reserve(corrected.size());
  std::size_t j = 0;
  for (const StampedPose& c : corrected) {
    while (j < keyframe_vio_.size() && keyframe_vio_[j].t < c.t) ++j;
    if (j == keyframe_vio_.size() || keyframe_vio_[j].t != c.t) continue;
    deltas.emplace_back(c.t, c.isometry() * keyframe_vio_[j].isometry().inverse());
  }
  if (deltas.empty()) return vio;
  Trajectory out;
  out.reserve(vio.size());
  std::size_t k = 0;
  for (const StampedPose& pose : vio) {
    while (k + 1 < deltas.size() && deltas[k + 1].first <= pose.t) ++k;
    const Eigen::Isometry3d T = deltas[k].second * pose.isometry();
    StampedPose p;
    p.t = pose.t;
    p.p = T.translation();
    p.q = Eigen::Quaterniond(T.linear()).normalized();
    out.push_back(p);
  }
  return out;
}

double LoopStage::frontendMsPerKeyframe() const {
  const std::size_t n = from_frontend_.load();
  return n > 0 ? frontend_ms_total_ / static_cast<double>(n) : 0.0;
}

double LoopStage::extractionMsPerKeyframe() const {
  const std::size_t n = extracted_.load();
  return n > 0 ? extraction_ms_total_ / static_cast<double>(n) : 0.0;
}

std::string LoopStage::summary() const {
  const loop::LoopClosureStats s = loop_->stats();
  const double per_keyframe = s.keyframes > 0 ? s.detection_ms_total / static_cast<double>(s.keyframes) : 0.0;
  const std::size_t described = from_frontend_.load() + extracted_.load();
  return fmt::format(
      "loop closure: {} keyframes{}{}, {} candidates, {} loops accepted, {} implausible rejected, {} pose-graph "
      "optimisations (last {:.1f} ms, {:.1f} s CPU in all), {:.1f} ms extraction + {:.1f} ms detection per keyframe{}{}, {:.1f} MB of "
      "keyframes ({} descriptors), {} described from the front end's features, {} extracted",
      s.keyframes, s.map_keyframes > 0 ? fmt::format(" (+{} from the map)", s.map_keyframes) : "",
      thinned_ > 0 ? fmt::format(" ({} thinned out)", thinned_) : "", s.candidates,
      s.accepted, s.implausible, s.optimisations, s.last_optimisation_ms, s.optimisation_cpu_ms_total / 1e3,
      described > 0 ? (frontend_ms_total_ + extraction_ms_total_) / static_cast<double>(described) : 0.0, per_keyframe,
      dropped_ > 0 ? fmt::format(", {} keyframes skipped (extraction behind)", dropped_) : "",
      options_.load_map.empty() ? "" : (loop_->relocalised() ? ", relocalised in the map" : ", NOT relocalised"),
      static_cast<double>(s.keyframe_bytes) / 1e6, loop::toString(options_.loop.descriptor_storage),
      from_frontend_.load(), extracted_.load());
}

}  // namespace supervins
