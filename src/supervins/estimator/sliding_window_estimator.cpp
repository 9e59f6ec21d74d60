#include "supervins/estimator/sliding_window_estimator.h"

#include <algorithm>
#include <chrono>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "supervins/common/error.h"
#include "supervins/estimator/failure_monitor.h"
#include "supervins/estimator/feature_manager.h"
#include "supervins/estimator/imu_stream.h"
#include "supervins/estimator/window_initialiser.h"
#include "supervins/estimator/window_problem.h"
#include "supervins/estimator/window_state.h"

namespace supervins {

const char* toString(EstimatorStatus status) {
  switch (status) {
    case EstimatorStatus::kInitialising:
      return "initialising";
    case EstimatorStatus::kTracking:
      return "tracking";
    case EstimatorStatus::kReinitialising:
      return "reinitialising";
  }
  return "unknown";
}

namespace {

using Clock = std::chrono::steady_clock;
using Eigen::Quaterniond;
using Eigen::Vector3d;

double millisecondsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

}  // namespace

/// The orchestrator: the stage, the IMU gap accounting and one frame's steps over the units
/// (IMU stream, window state, feature tracks, problem builder, initialiser, failure monitor;
/// docs/architecture.md).
struct SlidingWindowEstimator::Impl {
  enum class Stage { kInitialising, kTracking };

  explicit Impl(const EstimatorConfig& c)
      : config(c),
        gravity(0.0, 0.0, -c.g_norm),
        state(c.window_size + 1),
        features(config),
        problem(config),
        initialiser(config),
        monitor(config),
        imu(config.imu_faults) {
    state.resetCalibration(config);
  }

  EstimatorConfig config;
  Vector3d gravity;
  WindowState state;
  FeatureManager features;
  WindowProblem problem;
  WindowInitialiser initialiser;
  FailureMonitor monitor;
  Stage stage = Stage::kInitialising;
  std::string event;

  ImuStream imu;
  EstimatorFaultCounts faults;
  bool previous_interval_in_gap = false;
  bool have_previous_frame = false;
  TimestampNs previous_frame_t = 0;

  void resetWindow() {
    state.clear();
    features.clear();
    problem.reset();
    stage = Stage::kInitialising;
    monitor.resetWindow();
    initialiser.reset();
  }

  void resetAll() {
    resetWindow();
    imu.reset();
    have_previous_frame = false;
    monitor.reset();
    state.resetCalibration(config);
  }

  // ---- one frame's steps -----------------------------------------------------------------

  void validateFrame(const FeatureFrame& frame) const {
    if (have_previous_frame && frame.t <= previous_frame_t) {
      throw InputError(fmt::format("feature frame at t = {} s does not come after the previous one (t = {} s)",
                                   formatSeconds(frame.t), formatSeconds(previous_frame_t)));
    }
    for (const FeatureObservation& o : frame.observations) {
      if (!o.xy.allFinite() || !o.uv.allFinite() || !o.velocity.allFinite()) {
        throw InputError(fmt::format("feature frame at t = {} s: feature {} has non-finite coordinates",
                                     formatSeconds(frame.t), o.id));
      }
      if (o.camera != 0 && o.camera != 1) {
        throw InputError(fmt::format("feature frame at t = {} s: feature {} has camera {} (expected 0 or 1)",
                                     formatSeconds(frame.t), o.id, o.camera));
      }
    }
  }

  void beginUpdate(const FeatureFrame& frame, EstimatorUpdate& u) {
    event.clear();
    u.t = frame.t;
    u.has_pose = false;
    u.is_keyframe = false;
    u.num_tracked_landmarks = 0;
    u.solver_iterations = 0;
    u.timings = EstimatorTimings{};
    u.num_features = 0;
    u.window_times.clear();
    for (std::size_t i = 0; i < frame.observations.size(); ++i) {
      if (frame.observations[i].camera == 0 && (i == 0 || frame.observations[i - 1].id != frame.observations[i].id)) {
        ++u.num_features;
      }
    }
  }

  /// A hole in the IMU stream since the previous frame: bridged (tracking, short) or the window
  /// restarts. Returns whether the interval to this frame is whole.
  bool screenInterval(const FeatureFrame& frame, TimestampNs t_imu) {
    if (!config.use_imu || !have_previous_frame) return true;
    const TimestampNs hole = imu.holeBefore(t_imu);
    const bool ok = !(hole > imu.gapThreshold());
    if (!ok) handleImuHole(frame, toSeconds(hole));
    previous_interval_in_gap = !ok;
    return ok;
  }

  void handleImuHole(const FeatureFrame& frame, double hole_s) {
    faults.longest_imu_gap_s = std::max(faults.longest_imu_gap_s, hole_s);
    // Frames that arrived during one hole all have intervals in it: count the hole once.
    const bool new_gap = !previous_interval_in_gap;
    if (stage == Stage::kTracking && state.count() > 0 && hole_s <= config.imu_faults.max_bridged_gap_s) {
      faults.imu_gaps_bridged += new_gap ? 1 : 0;
      event = fmt::format("IMU gap of {:.0f} ms bridged (no IMU factor across it; pose from the landmarks)",
                          hole_s * 1e3);
    } else if (stage == Stage::kTracking) {
      faults.imu_gap_restarts += new_gap ? 1 : 0;
      enterFailure(fmt::format("IMU gap of {:.2f} s (longer than imu_max_bridged_gap {:.2f} s)", hole_s,
                               config.imu_faults.max_bridged_gap_s),
                   frame.t, nullptr);
    } else {
      // The window being initialised needs an unbroken IMU chain: start it again here.
      if (state.count() > 0 && new_gap) ++faults.imu_gap_restarts;
      if (monitor.reinitialising()) monitor.coast(frame.t);
      resetWindow();
      event = fmt::format("IMU gap of {:.2f} s while initialising: window restarted", hole_s);
    }
  }

  void enterFailure(const std::string& reason, TimestampNs now, const ImuPreintegration* interval) {
    event = monitor.enter(reason, now, interval, state);
    resetWindow();
  }

  /// Pre-integrates the interval to slot k (the new frame) and predicts its state from slot k - 1.
  void preintegrate(int k, TimestampNs t_imu, bool interval_ok) {
    FrameState& s = state.frame(k);
    ImuPreintegration& pre = state.preintegration(k);
    const Vector3d ba = k > 0 ? state.frame(k - 1).accel_bias : monitor.initialAccelBias();
    const Vector3d bg = k > 0 ? state.frame(k - 1).gyro_bias : monitor.initialGyroBias();
    imu.integrateTo(t_imu, config.imu_noise, ba, bg, pre);
    if (k > 0) {
      const FrameState& before = state.frame(k - 1);
      FrameState p = before;
      propagate(p, pre, gravity);
      s.T_world_body.p = interval_ok ? p.T_world_body.p
                                     : Vector3d(before.T_world_body.p + before.velocity * toSeconds(s.t - before.t));
      s.T_world_body.q = p.T_world_body.q;
      s.velocity = interval_ok ? p.velocity : before.velocity;
      s.accel_bias = p.accel_bias;
      s.gyro_bias = p.gyro_bias;
    }
    if (monitor.reinitialising() && have_previous_frame && pre.sumDt() > 0.0 && interval_ok) monitor.carry(pre, s.t);
  }

  /// The first frame of a window: from the dead-reckoned state when recovering, else at the
  /// origin, gravity aligned with zero yaw.
  void startWindow(TimestampNs t_imu) {
    FrameState& s = state.frame(0);
    if (monitor.reinitialising() && monitor.plausible(monitor.deadReckoning())) {
      s.T_world_body = monitor.deadReckoning().T_world_body;
      s.velocity = monitor.deadReckoning().velocity;
    } else {
      s.T_world_body.p.setZero();
      s.T_world_body.q = config.use_imu ? gravityAlignedOrientation(imu.buffer(), t_imu) : Quaterniond::Identity();
      s.velocity.setZero();
    }
    s.accel_bias = monitor.initialAccelBias();
    s.gyro_bias = monitor.initialGyroBias();
  }

  /// Takes the next slot for the frame and predicts its state; returns the slot.
  int addFrameState(const FeatureFrame& frame, TimestampNs t_imu, bool interval_ok) {
    const int k = state.append();
    state.frame(k).t = frame.t;
    state.setImuOk(k, interval_ok);
    if (config.use_imu) {
      preintegrate(k, t_imu, interval_ok);
    } else if (k > 0) {
      state.frame(k).T_world_body = state.frame(k - 1).T_world_body;
    }
    if (k == 0) startWindow(t_imu);
    have_previous_frame = true;
    previous_frame_t = frame.t;
    return k;
  }

  /// Adds the frame's features; returns whether the frame before it stays as a keyframe.
  bool keyframeDecision(const FeatureFrame& frame, int k) {
    bool keep_previous = features.addFrame(k, frame, state.td());
    if (stage == Stage::kInitialising && config.num_cameras == 1 && k >= 2 &&
        toSeconds(state.frame(k - 1).t - state.frame(k - 2).t) < config.init.min_keyframe_interval) {
      keep_previous = false;  // spread the initialisation window over time
    }
    return keep_previous;
  }

  void initialiseStep(const FeatureFrame& frame, int k, bool keep_previous, EstimatorUpdate& u) {
    const auto t_init = Clock::now();
    const bool initialised = initialiser.step(state, features, frame.t, event);
    u.timings.initialisation_ms = millisecondsSince(t_init);
    if (!initialised) return;
    stage = Stage::kTracking;
    if (config.use_imu) problem.setBiasPrior(state, features);
    // The first solve starts from the linear initialisation, far from converged: give it the
    // initialisation's own budget.
    const auto t_solve = Clock::now();
    u.solver_iterations =
        problem.solve(state, features, keep_previous, config.init.max_ba_iterations, config.init.max_ba_seconds);
    u.timings.optimisation_ms = millisecondsSince(t_solve);
    features.removeOutliers(state.geometry());
    if (monitor.reinitialising()) reanchor(frame, k);
  }

  /// Continues the output trajectory from where dead reckoning got to (after the solve, so that
  /// the frame reported now is the one anchored); from the last good pose if the dead reckoning
  /// is not a state a vehicle can be in.
  void reanchor(const FeatureFrame& frame, int k) {
    const bool dr_ok = monitor.plausible(monitor.deadReckoning());
    if (dr_ok || monitor.hasLastOutput()) anchorTo(state, k, dr_ok ? monitor.deadReckoning() : monitor.lastOutput());
    event += fmt::format("; re-initialised {:.2f} s after the failure, anchored to the {}",
                         toSeconds(frame.t - monitor.failureTime()),
                         dr_ok ? "IMU-propagated last good pose" : "last good pose (dead reckoning implausible)");
    monitor.recovered();
  }

  /// Solves the tracked window; false when it failed (the window restarted).
  bool trackStep(const FeatureFrame& frame, int k, bool keep_previous, bool interval_ok, EstimatorUpdate& u) {
    if (!config.use_imu || !interval_ok) {
      if (poseByPnP(state, k, features) && !interval_ok && k > 0) {
        FrameState& s = state.frame(k);
        const FrameState& before = state.frame(k - 1);
        const double dt = toSeconds(s.t - before.t);
        if (dt > 0.0) s.velocity = (s.T_world_body.p - before.T_world_body.p) / dt;
      }
    }
    features.triangulate(state.geometry());
    const auto t_solve = Clock::now();
    u.solver_iterations = problem.solve(state, features, keep_previous && state.full());
    u.timings.optimisation_ms = millisecondsSince(t_solve);
    const std::string failure = monitor.detect(state, k, features);
    if (!failure.empty()) {
      enterFailure(failure, frame.t, &state.preintegration(k));
      return false;
    }
    features.removeOutliers(state.geometry());
    return true;
  }

  void fillOutput(EstimatorUpdate& u, int k) {
    u.faults = faults;
    u.status = stage == Stage::kTracking    ? EstimatorStatus::kTracking
               : monitor.reinitialising() ? EstimatorStatus::kReinitialising
                                          : EstimatorStatus::kInitialising;
    u.T_body_cam0 = Eigen::Isometry3d::Identity();
    u.T_body_cam0.linear() = state.bodyCamera(0).q.toRotationMatrix();
    u.T_body_cam0.translation() = state.bodyCamera(0).p;
    u.td = state.td();
    const FrameState* s = nullptr;
    if (stage == Stage::kTracking) {
      s = &state.frame(k);
      u.num_tracked_landmarks = features.trackedLandmarksIn(k);
      monitor.recordOutput(*s);
    } else if (monitor.reinitialising()) {
      s = &monitor.deadReckoning();
    }
    if (s == nullptr) return;
    u.has_pose = true;
    u.T_world_body.t = stage == Stage::kTracking ? s->t : u.t;
    u.T_world_body.p = s->T_world_body.p;
    u.T_world_body.q = s->T_world_body.q;
    u.velocity = s->velocity;
    u.accel_bias = s->accel_bias;
    u.gyro_bias = s->gyro_bias;
  }

  void fillWindow(EstimatorUpdate& u, bool newest_minus_one_stays) {
    for (int k = 0; k < state.count(); ++k) u.window_times.push_back(state.frame(k).t);
    std::size_t n = 0;
    if (stage == Stage::kTracking) {
      const int keyframes = state.count() - 1 - (newest_minus_one_stays ? 0 : 1);
      const WindowGeometry g = state.geometry();
      u.window.resize(std::max(keyframes, 0));
      for (int k = 0; k < keyframes; ++k) {
        const FrameState& s = state.frame(k);
        WindowKeyframe& kf = u.window[n++];
        kf.t = s.t;
        kf.T_world_body = StampedPose{s.t, s.T_world_body.p, s.T_world_body.q};
        kf.landmarks.clear();
        for (const FeatureTrack& tr : features.tracks()) {
          if (!features.usable(tr)) continue;
          const TrackObservation* o = tr.in(k);
          if (o == nullptr) continue;
          kf.landmarks.push_back(WindowLandmarkObservation{tr.id, features.landmark(tr, g), o->left.xy, o->left_uv});
        }
      }
    }
    u.window.resize(n);
  }

  /// Marginalises (when tracking) and slides the full window.
  void marginaliseAndSlide(bool keep_previous, EstimatorUpdate& u) {
    const auto t_marg = Clock::now();
    if (stage == Stage::kTracking) {
      if (keep_previous) {
        problem.marginaliseOldest(state, features);
      } else {
        problem.marginaliseSecondNewest(state, features);
      }
      u.timings.marginalisation_ms = millisecondsSince(t_marg);
    }
    const auto t_slide = Clock::now();
    if (keep_previous) {
      const WindowGeometry g = state.geometry();
      features.removeOldest(stage == Stage::kTracking ? &g : nullptr);
      state.slideOldest();
    } else {
      features.removeSecondNewest(state.count() - 1, state.geometry());
      state.slideSecondNewest();
    }
    u.timings.marginalisation_ms += millisecondsSince(t_slide);
  }

  void process(const FeatureFrame& frame, EstimatorUpdate& u) {
    const auto start = Clock::now();
    validateFrame(frame);
    beginUpdate(frame, u);
    const TimestampNs t_imu = frame.t + fromSeconds(state.td());
    // A frame before the IMU stream starts has nothing to tie it to the others (holding the
    // first reading would claim the body stood still).
    if (config.use_imu && !imu.covers(t_imu)) {
      ++faults.frames_without_imu;
      u.event = "waiting for IMU samples";
      u.status = monitor.reinitialising() ? EstimatorStatus::kReinitialising : EstimatorStatus::kInitialising;
      u.faults = faults;
      u.timings.total_ms = millisecondsSince(start);
      return;
    }
    const bool interval_ok = screenInterval(frame, t_imu);
    const auto t_pre = Clock::now();
    const int k = addFrameState(frame, t_imu, interval_ok);
    u.timings.preintegration_ms = millisecondsSince(t_pre);
    const bool keep_previous = keyframeDecision(frame, k);
    const bool window_full = state.full();
    u.is_keyframe = keep_previous;
    bool tracked = true;
    if (stage == Stage::kInitialising) {
      initialiseStep(frame, k, keep_previous, u);
    } else {
      tracked = trackStep(frame, k, keep_previous, interval_ok, u);
    }
    fillOutput(u, k);
    if (!tracked) {
      u.window.clear();
    } else {
      if (config.report_window) fillWindow(u, keep_previous);
      if (window_full) marginaliseAndSlide(keep_previous, u);
    }
    u.event = event;
    u.timings.total_ms = millisecondsSince(start);
  }
};

SlidingWindowEstimator::SlidingWindowEstimator(const EstimatorConfig& config) {
  config.validate();
  impl_ = std::make_unique<Impl>(config);
}
SlidingWindowEstimator::~SlidingWindowEstimator() = default;
SlidingWindowEstimator::SlidingWindowEstimator(SlidingWindowEstimator&&) noexcept = default;
SlidingWindowEstimator& SlidingWindowEstimator::operator=(SlidingWindowEstimator&&) noexcept = default;

void SlidingWindowEstimator::addImu(const ImuSample& sample) {
  if (impl_->config.use_imu) impl_->imu.add(sample, impl_->faults);
}

EstimatorUpdate SlidingWindowEstimator::addFeatureFrame(const FeatureFrame& frame) {
  EstimatorUpdate update;
  addFeatureFrame(frame, update);
  return update;
}

void SlidingWindowEstimator::addFeatureFrame(const FeatureFrame& frame, EstimatorUpdate& update) {
  impl_->process(frame, update);
}

void SlidingWindowEstimator::reset() {
  impl_->resetAll();
}

const EstimatorConfig& SlidingWindowEstimator::config() const {
  return impl_->config;
}

PriorInspection SlidingWindowEstimator::inspectPrior() const {
  return impl_->problem.inspectPrior();
}

}  // namespace supervins
