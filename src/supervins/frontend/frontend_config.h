#pragma once
// Settings of the front end, named after the VINS-Fusion / SuperVINS config keys they come from
// (src/supervins/config reads them from those files as they are). Defaults are VINS-Fusion's
// EuRoC values.

#include <string>

#include "supervins/frontend/learned_tracker_config.h"

namespace supervins {

struct FrontendConfig {
  // --- VINS-Fusion keys ---------------------------------------------------------------------
  /// `max_cnt`: most features tracked at once; new corners are detected to top up to it.
  int max_cnt = 150;
  /// `min_dist` [px]: no two tracked features closer than this (the spread mask's radius).
  double min_dist = 30.0;
  /// `F_threshold` [px of a virtual 460 px focal length]: fundamental-matrix RANSAC inlier
  /// threshold between consecutive frames. 0 disables the test.
  double f_threshold = 1.0;
  /// `flow_back`: track every point back and keep only those that return.
  bool flow_back = true;

  /// `equalize` (VINS-Mono's key; VINS-Fusion dropped it): contrast-limited histogram
  /// equalisation (CLAHE, clip 3, 8x8 tiles, as VINS-Mono) of every image before detection and
  /// tracking. Helps dark and low-contrast images, and stereo pairs whose exposures differ.
  bool equalize = false;

  // --- Our settings (not in VINS' files; keys as written here) ------------------------------
  /// `klt_window` [px]: KLT search window side.
  int klt_window = 21;
  /// `klt_levels`: pyramid levels above the base.
  int klt_levels = 3;
  /// `flow_back_max_error` [px]: largest forward-backward distance a kept point may have.
  double flow_back_max_error_px = 0.5;
  /// `klt_anchor_refine`: after each frame-to-frame KLT step, refine every track against the
  /// patch it had where it was first seen (affine ECC alignment; features/anchor_patch_refiner.h)
  /// and drop the tracks whose patch no longer correlates with it. Stops KLT's error from growing
  /// with the track's age.
  bool klt_anchor_refine = false;
  /// `klt_anchor_window` [px]: side of the anchor patch.
  int klt_anchor_window = 21;
  /// `klt_anchor_min_correlation`: a track whose patch correlates less with its anchor is dropped.
  double klt_anchor_min_correlation = 0.7;
  /// `klt_anchor_max_shift` [px]: a refinement moving a point farther from KLT's position is not
  /// applied; the track is re-anchored where KLT put it.
  double klt_anchor_max_shift_px = 2.0;
  /// `shi_tomasi_quality`: corners weaker than this fraction of the strongest are skipped.
  double shi_tomasi_quality = 0.01;
  /// `stereo_epipolar_threshold` [px of the virtual focal length]: left-right matches farther
  /// than this from the calibrated epipolar line are dropped. 0 disables the test. 2 px leaves
  /// room for KLT's error and a slightly wrong extrinsic calibration.
  double stereo_epipolar_threshold_px = 2.0;
  /// Focal length [px] of the virtual camera in which F_threshold and the epipolar threshold
  /// are measured; VINS' FOCAL_LENGTH.
  double virtual_focal_px = 460.0;

  // --- SuperVINS keys, kept for the learned front end ---------------------------------------
  /// `matche_score_threshold` (SuperVINS' spelling): LightGlue matches below it are dropped.
  double match_score_threshold = 0.7;
  /// `ransacReprojThreshold` [px]: the matching enhancement's strict RANSAC threshold.
  double ransac_reproj_threshold = 1.0;
  /// `extractor_weight_path`, `matcher_weight_path`: network weights, resolved against the
  /// config file's folder when relative. Empty when the config does not name them.
  std::string extractor_weight_path;
  std::string matcher_weight_path;
  /// The learned front end's own settings (learned_tracker_config.h).
  LearnedTrackerConfig learned;

  /// Throws ConfigError(source, key, what) for the first out-of-range value, naming its key.
  void validate(const std::string& source = "front end config") const;
};

/// The keys above (and the learned tracker's, learnedTrackerOptionTable()), one row each: what
/// the config reader reads and validate() checks. max_cnt, min_dist, F_threshold and flow_back
/// are required (VINS-Fusion's files have them); weight paths are resolved against the file's
/// folder. `virtual_focal_px` is no key: the reader sets it from `estimator.focal_length`.
const OptionTable<FrontendConfig>& frontendOptionTable();

}  // namespace supervins
