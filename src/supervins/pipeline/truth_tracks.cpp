#include "supervins/pipeline/truth_tracks.h"

#include <algorithm>
#include <array>
#include <cmath>

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <opencv2/imgcodecs.hpp>

#include "supervins/common/error.h"
#include "supervins/common/text_file.h"

namespace supervins {

namespace {

constexpr double kSmoothDepth = 0.02;   // the first observation's 3x3 depth spread, relative
constexpr double kVisibleDepth = 0.03;  // a later observation's depth against the image's, relative

double bilinear(const cv::Mat& depth, const Eigen::Vector2d& uv) {
  const int x0 = static_cast<int>(std::floor(uv.x())), y0 = static_cast<int>(std::floor(uv.y()));
  const double ax = uv.x() - x0, ay = uv.y() - y0;
  const auto at = [&](int y, int x) { return static_cast<double>(depth.at<float>(y, x)); };
  return at(y0, x0) * (1 - ax) * (1 - ay) + at(y0, x0 + 1) * ax * (1 - ay) + at(y0 + 1, x0) * (1 - ax) * ay +
         at(y0 + 1, x0 + 1) * ax * ay;
}

}  // namespace

TruthTrackTracker::TruthTrackTracker(std::unique_ptr<FeatureTracker> inner, const TrackerCameras& cameras,
                                     const std::filesystem::path& mav0, const TruthTrackOptions& options)
    : inner_(std::move(inner)), cameras_(cameras), options_(options), rng_(options.seed) {
  if (!(options.noise_px >= 0.0) || !std::isfinite(options.noise_px))
    throw InputError(fmt::format("truth tracks: noise must be a finite number >= 0 px (got {})", options.noise_px));
  const int n = cameras.isStereo() ? 2 : 1;
  for (int c = 0; c < n; ++c) views_.push_back(readDepthList(mav0 / fmt::format("cam{}", c)));
  depth_.resize(n);
}

TruthTrackTracker::~TruthTrackTracker() {
  spdlog::info(
      "truth tracks ({}): {} observations; {} tracks from the depth image, {} dropped off a smooth surface, {} cut "
      "where hidden; {} cam1 observations hidden; mean distance of a cam0 pixel from the truth {:.3f} px (track "
      "ages 1-2: {:.3f} px over {}, ages >= {}: {:.3f} px over {})",
      options_.replace_pixels ? fmt::format("{:.2f} px noise", options_.noise_px) : "control: the pixels kept",
      stats_.observations, stats_.tracks_started, stats_.tracks_off_surface, stats_.tracks_hidden, stats_.cam1_dropped,
      stats_.meanCorrectionPx(), stats_.meanYoungPx(), stats_.young, TruthTrackStats::kOldTrackAge,
      stats_.meanOldPx(), stats_.old);
}

std::unordered_map<TimestampNs, TruthTrackTracker::DepthView> TruthTrackTracker::readDepthList(
    const std::filesystem::path& camera_dir) {
  const std::filesystem::path list = camera_dir / "depth" / "data.csv";
  if (!std::filesystem::is_regular_file(list))
    throw InputError(list.string(), 0, "no such file (write the sequence with `supervins sim --depth`)");
  std::unordered_map<TimestampNs, DepthView> views;
  TextRowReader rows(list);
  while (rows.next()) {
    rows.expectFields(9);
    DepthView view;
    view.image = camera_dir / "depth" / "data" / std::string(rows.field(1));
    const Eigen::Quaterniond q(rows.number(5), rows.number(6), rows.number(7), rows.number(8));
    if (std::abs(q.norm() - 1.0) > 1e-6) rows.fail("q_WC is not a unit quaternion");
    view.T_world_camera.linear() = q.toRotationMatrix();
    view.T_world_camera.translation() = Eigen::Vector3d(rows.number(2), rows.number(3), rows.number(4));
    if (!views.emplace(rows.integer(0), std::move(view)).second) rows.fail("a time stamp listed twice");
  }
  if (views.empty()) throw InputError(list.string(), 0, "no images listed");
  return views;
}

const TruthTrackTracker::DepthView& TruthTrackTracker::viewAt(int camera, TimestampNs t) const {
  const auto it = views_[camera].find(t);
  if (it == views_[camera].end())
    throw InputError(fmt::format("truth tracks: cam{}/depth/data.csv has no image at {} ns", camera, t));
  return it->second;
}

void TruthTrackTracker::loadDepth(int camera, const DepthView& view) {
  raw_ = cv::imread(view.image.string(), cv::IMREAD_UNCHANGED);
  if (raw_.empty() || raw_.type() != CV_16UC1)
    throw InputError(view.image.string(), 0, "cannot read it as a 16-bit depth image");
  const auto& model = camera == 0 ? cameras_.cam0 : cameras_.cam1;
  if (raw_.cols != model->width() || raw_.rows != model->height())
    throw InputError(
        view.image.string(), 0,
        fmt::format("{}x{}, the calibration says {}x{}", raw_.cols, raw_.rows, model->width(), model->height()));
  raw_.convertTo(depth_[camera], CV_32F, 1e-3);
}

bool TruthTrackTracker::visiblePixel(int camera, const DepthView& view, const Eigen::Vector3d& p_world,
                                     Eigen::Vector2d& uv) const {
  const auto& model = camera == 0 ? cameras_.cam0 : cameras_.cam1;
  const Eigen::Vector3d p_c = view.T_world_camera.inverse() * p_world;
  if (p_c.z() <= 0.0 || !model->project(p_c, uv) || !model->isInImage(uv)) return false;
  const int iu = static_cast<int>(std::lround(uv.x())), iv = static_cast<int>(std::lround(uv.y()));
  const float z = depth_[camera].at<float>(iv, iu);
  return z > 0.0f && std::abs(z - p_c.z()) < kVisibleDepth * p_c.z();
}

FeatureFrame TruthTrackTracker::track(const StereoImages& images) {
  FeatureFrame frame = inner_->track(images);
  const int n = static_cast<int>(views_.size());
  std::array<const DepthView*, 2> views{};
  for (int c = 0; c < n; ++c) {
    views[c] = &viewAt(c, frame.t);
    loadDepth(c, *views[c]);
  }
  const cv::Mat& depth0 = depth_[0];
  std::size_t kept = 0;
  for (std::size_t i = 0; i < frame.observations.size(); ++i) {
    FeatureObservation obs = frame.observations[i];
    if (obs.camera >= n) continue;
    auto it = tracks_.find(obs.id);
    if (obs.camera == 0 && it == tracks_.end()) {
      // A new track: its 3-D point from the depth image, on a smooth surface only.
      Track track;
      const int iu = static_cast<int>(std::lround(obs.uv.x())), iv = static_cast<int>(std::lround(obs.uv.y()));
      if (iu >= 1 && iv >= 1 && iu < depth0.cols - 2 && iv < depth0.rows - 2) {
        double lo = 1e30, hi = 0.0;
        for (int y = iv - 1; y <= iv + 1; ++y)
          for (int x = iu - 1; x <= iu + 1; ++x) {
            lo = std::min(lo, static_cast<double>(depth0.at<float>(y, x)));
            hi = std::max(hi, static_cast<double>(depth0.at<float>(y, x)));
          }
        const double z = depth0.at<float>(iv, iu);
        if (z > 0.0 && lo > 0.0 && hi - lo <= kSmoothDepth * z) {
          const Eigen::Vector3d ray = cameras_.cam0->unproject(obs.uv);
          track.alive = true;
          track.p_world = views[0]->T_world_camera * (bilinear(depth0, obs.uv) * ray / ray.z());
        }
      }
      ++(track.alive ? stats_.tracks_started : stats_.tracks_off_surface);
      it = tracks_.emplace(obs.id, track).first;
    }
    if (it == tracks_.end() || !it->second.alive) continue;  // a cam1 observation without cam0, or dropped
    Eigen::Vector2d uv;
    if (!visiblePixel(obs.camera, *views[obs.camera], it->second.p_world, uv)) {
      if (obs.camera == 0) {
        it->second.alive = false;  // the rest of the track goes
        ++stats_.tracks_hidden;
      } else {
        ++stats_.cam1_dropped;
      }
      continue;
    }
    if (obs.camera == 0) {
      const double distance = (uv - obs.uv).norm();
      stats_.correction_sum_px += distance;
      ++stats_.corrected;
      const int age = ++it->second.age;
      if (age >= 1 && age <= 2) {
        stats_.young_sum_px += distance;
        ++stats_.young;
      } else if (age >= TruthTrackStats::kOldTrackAge) {
        stats_.old_sum_px += distance;
        ++stats_.old;
      }
    }
    if (options_.replace_pixels) {
      uv += options_.noise_px * Eigen::Vector2d(noise_(rng_), noise_(rng_));
    } else {
      uv = obs.uv;
    }
    const auto& model = obs.camera == 0 ? cameras_.cam0 : cameras_.cam1;
    obs.uv = uv;
    obs.xy = model->liftToNormalizedPlane(uv);
    frame.observations[kept++] = obs;
  }
  frame.observations.resize(kept);
  stats_.observations += kept;
  return frame;
}

}  // namespace supervins
