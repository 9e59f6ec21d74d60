#pragma once
// The loop-closure part of `supervins run`: its options, building the stage, and its outputs
// (the loop-corrected trajectory, the loop events, the map). Loop closure runs when any of its
// outputs or a map is asked for; a plain run stays pure VIO.

#include <filesystem>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "supervins/config/vins_config.h"
#include "supervins/io/euroc_dataset.h"
#include "supervins/loop/descriptor_extractor.h"
#include "supervins/pipeline/loop_stage.h"
#include "supervins/pipeline/vio_pipeline.h"

namespace supervins::app {

struct LoopArguments {
  std::string vocabulary;  ///< default: the shipped one (set by addLoopOptions)
  loop::DescriptorExtractorOptions extractor;
  std::string out_loop;
  std::string loop_events;
  std::string load_map;
  std::string save_map;
  std::string loop_queries;  ///< every keyframe's query record as CSV (the recall benchmark)
  loop::KeyframeThinningConfig thinning;
  int min_inliers = loop::GeometricVerifierConfig{}.min_inliers;
  float ratio = loop::NearestNeighbourMatcherConfig{}.ratio;
  /// Loop edges' translation sigma [m]; their yaw sigma keeps the default ratio (0.1 deg per cm).
  double loop_sigma_m = loop::PoseGraphConfig{}.loop_translation_sigma_m;
  /// covariance: loop edges weighted by their PnP covariance (plus --loop-min-sigma); fixed: by --loop-edge-sigma.
  std::string loop_weighting = loop::PoseGraphConfig{}.loop_covariance ? "covariance" : "fixed";
  double loop_min_sigma_m = loop::PoseGraphConfig{}.loop_min_translation_sigma_m;
  double loop_robust_sigmas = loop::PoseGraphConfig{}.loop_robust_sigmas;
  double loop_chi2 = loop::PoseGraphConfig{}.consistency_chi2;
  double loop_drift_fraction = loop::PoseGraphConfig{}.consistency_drift_fraction;
  double sequential_sigma_m = loop::PoseGraphConfig{}.translation_sigma_m;
  double graph_core_share = loop::LoopClosureConfig{}.optimisation_core_share;
  double loop_pixel_sigma_px = loop::GeometricVerifierConfig{}.min_pixel_sigma_px;
  bool loop_both_directions = loop::LoopClosureConfig{}.both_directions;
  double loop_max_sigma_m = loop::GeometricVerifierConfig{}.max_translation_sigma_m;
  double loop_point_sigma = loop::GeometricVerifierConfig{}.point_depth_sigma_fraction;
  std::string match = "points";  ///< putative matches: points, direct-index or all (--loop-match)
  /// Where keyframe descriptors come from (--loop-describe): frontend (the default: the learned
  /// front end's, --loop-features of them from its pass, where they are in the vocabulary's
  /// space; else, and with KLT, the extractor) or extractor (the loop extractor on the keyframe
  /// image). On the two-lap circle the front end's 600 recalled the places the extractor did
  /// with no wrong loop and a better ATE, its 300 tracking keypoints did not (docs/benchmarks.md).
  std::string describe = "frontend";
  std::string descriptors = "int8";  ///< how keyframes keep their descriptors: int8 or float (--loop-descriptors)
  bool enabled() const { return !out_loop.empty() || !loop_events.empty() || !load_map.empty() || !save_map.empty() || !loop_queries.empty();
  }
};

void addLoopOptions(CLI::App& cmd, LoopArguments& args);
/// --loop-events, or its default beside --out-loop; empty when neither is given.
std::filesystem::path loopEventsPath(const LoopArguments& args);
/// Throws CLI::ValidationError when an output the options imply (the default events file) cannot
/// be written; call before the run.
void checkLoopOutputs(const LoopArguments& args);
std::unique_ptr<LoopStage> makeLoopStage(const DatasetSource& dataset, const VinsConfig& config,
                                         const LoopArguments& args, bool deterministic);
/// Prints the summary line and writes --out-loop, the events CSV and --save-map.
/// `tracked`: the run's tracked poses (the ones written to --out), which the loop-corrected
/// trajectory corrects.
/// The loop stage's figures for the run's --stats JSON ("loop").
nlohmann::json loopStatsJson(const LoopStage& stage);
void writeLoopOutputs(LoopStage& stage, const RunResult& result, const Trajectory& tracked, const LoopArguments& args);

}  // namespace supervins::app
