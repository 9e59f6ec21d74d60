#include "commands/run_loop.h"

#include <filesystem>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "commands/option_checks.h"
#include "supervins/io/trajectory_io.h"
#include "supervins/loop/loop_output.h"
#include "supervins/loop/shipped_models.h"

namespace supervins::app {

void addLoopOptions(CLI::App& cmd, LoopArguments& args) {
  args.vocabulary = loop::shippedVocabularyPath().string();
  args.extractor.name = "superpoint";
  args.extractor.weights = loop::shippedSuperPointWeightsPath();
  // VINS-Fusion describes 500 extra corners per keyframe for its bag of words; SuperPoint's
  // strongest 600 cost about the same time here and leave room for the tracked features.
  args.extractor.max_features = 600;
  cmd.add_option("--out-loop", args.out_loop,
                 "Also run loop closure and write the loop-corrected trajectory here (TUM, beside --out)")
      ->check(writableOutputFile());
  cmd.add_option("--loop-events", args.loop_events,
                 "Loop events as CSV (default with --out-loop: its name with .loops.csv)")
      ->check(writableOutputFile());
  cmd.add_option("--vocabulary", args.vocabulary, "Bag-of-words vocabulary for loop closure (supervins vocab train)")
      ->capture_default_str();
  cmd.add_option("--loop-extractor", args.extractor.name, "Descriptor extractor for loop closure")
      ->check(CLI::IsMember(loop::descriptorExtractorNames()))
      ->capture_default_str();
  cmd.add_option("--loop-weights", args.extractor.weights, "Weights of the loop extractor (safetensors)")
      ->capture_default_str();
  cmd.add_option("--loop-features", args.extractor.max_features, "Keypoints per keyframe for loop closure")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd.add_option("--loop-queries", args.loop_queries,
                 "Every loop keyframe's database query (best place, score, outcome) as CSV (bench/loop_recall.py)")
      ->check(writableOutputFile());
  cmd.add_option("--loop-min-distance", args.thinning.min_distance_m,
                 "Keyframe thinning: metres from the last loop keyframe before the next one (or --loop-min-angle)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd.add_option("--loop-min-angle", args.thinning.min_angle_deg,
                 "Keyframe thinning: degrees turned from the last loop keyframe before the next one")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd.add_option("--loop-min-interval", args.thinning.min_interval_s,
                 "Keyframe thinning: seconds after the last loop keyframe before the next one (0 with the other two: "
                 "every keyframe)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd.add_option("--loop-min-inliers", args.min_inliers, "PnP inliers a loop needs")
      ->check(CLI::Range(6, 1000))
      ->capture_default_str();
  cmd.add_option("--loop-ratio", args.ratio, "Lowe's ratio of the putative matches (best < ratio x second best)")
      ->check(CLI::Range(0.5, 1.0))
      ->capture_default_str();
  cmd.add_option("--loop-edge-sigma", args.loop_sigma_m,
                 "Translation sigma of a loop edge in the pose graph [m] (yaw: 10 deg per m of it)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd.add_option("--loop-weighting", args.loop_weighting,
                 "How loop edges are weighted in the pose graph: covariance (PnP's, plus --loop-min-sigma) or fixed "
                 "(--loop-edge-sigma)")
      ->check(CLI::IsMember({"covariance", "fixed"}))
      ->capture_default_str();
  cmd.add_option("--loop-min-sigma", args.loop_min_sigma_m,
                 "Covariance weighting: translation sigma [m] added to PnP's (yaw: 10 deg per m of it)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd.add_option("--loop-pixel-sigma", args.loop_pixel_sigma_px,
                 "Covariance weighting: smallest image noise [px] PnP's covariance assumes")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd.add_option("--loop-point-sigma", args.loop_point_sigma,
                 "Covariance weighting: each candidate 3D point's sigma along its ray, as a fraction of its depth")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd.add_flag("--loop-both-directions", args.loop_both_directions,
               "Verify a loop in both directions (each keyframe's 3D points in the other's image) and fuse the poses");
  cmd.add_option("--loop-max-sigma", args.loop_max_sigma_m,
                 "Refuse a loop whose PnP translation sigma [m] exceeds this (0: no limit)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd.add_option("--loop-robust", args.loop_robust_sigmas,
                 "Cauchy kernel on loop edges at this many sigmas (0: none)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd.add_option("--loop-chi2", args.loop_chi2,
                 "Refuse a loop whose correction, whitened by its covariance plus the drift allowance, exceeds this "
                 "chi-square (4 dof; 0: no check)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd.add_option("--loop-drift-fraction", args.loop_drift_fraction,
                 "The chi-square check's VIO drift sigma per metre travelled since the graph was last tied down")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd.add_option("--loop-sequential-sigma", args.sequential_sigma_m,
                 "Translation sigma of the pose graph's sequential (VIO) edges [m] (yaw: 10 deg per m of it)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd.add_option("--loop-graph-share", args.graph_core_share,
                 "CPU budget of the pose-graph optimisations, as a share of one core: after a solve that took d, the "
                 "next waits d (1 / share - 1) (1: back to back)")
      ->check(CLI::Range(1e-3, 1.0))
      ->capture_default_str();
  cmd.add_option("--loop-match", args.match,
                 "Putative matches for verification: points (the candidate's 3D points against all query features), "
                 "direct-index (within vocabulary nodes, DBoW) or all (every pair)")
      ->check(CLI::IsMember({"points", "direct-index", "all"}))
      ->capture_default_str();
  cmd.add_option("--loop-describe", args.describe,
                 "Where loop keyframes' keypoints and descriptors come from: frontend (the learned front end's own, "
                 "--loop-features of them from its network pass, when they are in the vocabulary's descriptor space: "
                 "no second network pass; otherwise, as with KLT, the loop extractor) or extractor (always run the "
                 "loop extractor on the keyframe image)")
      ->check(CLI::IsMember({"frontend", "extractor"}))
      ->capture_default_str();
  cmd.add_option("--loop-descriptors", args.descriptors,
                 "How loop keyframes keep their descriptors: int8 (a quarter of float's memory) or float")
      ->check(CLI::IsMember({"int8", "float"}))
      ->capture_default_str();
  cmd.add_option("--load-map", args.load_map, "Map to relocalise into (written by --save-map)")
      ->check(CLI::ExistingFile);
  cmd.add_option("--save-map", args.save_map, "Write the pose graph and keyframe database here at the end")
      ->check(writableOutputFile());
}

std::filesystem::path loopEventsPath(const LoopArguments& args) {
  if (!args.loop_events.empty() || args.out_loop.empty()) return args.loop_events;
  return std::filesystem::path(args.out_loop).replace_extension(".loops.csv");
}

void checkLoopOutputs(const LoopArguments& args) {
  // The options themselves are checked as they are parsed; the default events file is not one.
  if (args.loop_events.empty() && !args.out_loop.empty()) requireWritableOutput(loopEventsPath(args), "--out-loop");
}

std::unique_ptr<LoopStage> makeLoopStage(const DatasetSource& dataset, const VinsConfig& config,
                                         const LoopArguments& args, bool deterministic) {
  LoopStageOptions options;
  options.vocabulary = args.vocabulary;
  options.extractor = args.extractor;
  options.load_map = args.load_map;
  options.deterministic = deterministic;
  options.thinning = args.thinning;
  options.use_frontend_features = args.describe == "frontend";
  options.loop.record_queries = !args.loop_queries.empty();
  options.loop.verifier.min_inliers = args.min_inliers;
  options.loop.matcher.ratio = args.ratio;
  options.loop.pose_graph.loop_translation_sigma_m = args.loop_sigma_m;
  options.loop.pose_graph.loop_yaw_sigma_deg = args.loop_sigma_m * 10.0;
  options.loop.pose_graph.loop_covariance = args.loop_weighting == "covariance";
  options.loop.pose_graph.loop_min_translation_sigma_m = args.loop_min_sigma_m;
  options.loop.pose_graph.loop_min_yaw_sigma_deg = args.loop_min_sigma_m * 10.0;
  options.loop.pose_graph.loop_robust_sigmas = args.loop_robust_sigmas;
  options.loop.pose_graph.consistency_chi2 = args.loop_chi2;
  options.loop.pose_graph.consistency_drift_fraction = args.loop_drift_fraction;
  options.loop.pose_graph.consistency_drift_yaw_deg_per_m = args.loop_drift_fraction * 10.0;
  options.loop.pose_graph.translation_sigma_m = args.sequential_sigma_m;
  options.loop.pose_graph.yaw_sigma_deg = args.sequential_sigma_m * 10.0;
  options.loop.optimisation_core_share = args.graph_core_share;
  options.loop.verifier.min_pixel_sigma_px = args.loop_pixel_sigma_px;
  options.loop.verifier.point_depth_sigma_fraction = args.loop_point_sigma;
  options.loop.both_directions = args.loop_both_directions;
  options.loop.verifier.max_translation_sigma_m = args.loop_max_sigma_m;
  options.loop.matcher.only_candidate_points = args.match == "points";
  options.loop.matcher.use_direct_index = args.match == "direct-index";
  options.loop.descriptor_storage =
      args.descriptors == "float" ? loop::DescriptorStorage::kFloat : loop::DescriptorStorage::kInt8;
  auto stage = std::make_unique<LoopStage>(dataset, config, options);
  spdlog::info("loop closure: vocabulary {}, {} descriptors", args.vocabulary, stage->kind().describe());
  return stage;
}

nlohmann::json loopStatsJson(const LoopStage& stage) {
  const loop::LoopClosureStats s = stage.stats();
  nlohmann::json j;
  j["keyframes"] = s.keyframes;
  j["map_keyframes"] = s.map_keyframes;
  j["thinned"] = stage.thinnedKeyframes();
  j["skipped"] = stage.skippedKeyframes();
  j["described_from_frontend"] = stage.describedFromFrontend();
  j["extracted"] = stage.extracted();
  j["frontend_ms_per_keyframe"] = stage.frontendMsPerKeyframe();
  j["extraction_ms_per_keyframe"] = stage.extractionMsPerKeyframe();
  j["detection_ms_per_keyframe"] =
      s.keyframes > 0 ? s.detection_ms_total / static_cast<double>(s.keyframes) : 0.0;
  j["candidates"] = s.candidates;
  j["accepted"] = s.accepted;
  j["implausible"] = s.implausible;
  j["optimisations"] = s.optimisations;
  j["last_optimisation_ms"] = s.last_optimisation_ms;
  j["optimisation_cpu_s"] = s.optimisation_cpu_ms_total / 1e3;
  j["descriptors"] = stage.kind().describe();
  return j;
}

void writeLoopOutputs(LoopStage& stage, const RunResult& result, const Trajectory& tracked, const LoopArguments& args) {
  const auto list = stage.events();
  const TimestampNs t0 = result.first_frame_t.value_or(0);
  for (const loop::LoopEvent& e : list) {
    // A map keyframe's time is of another recording: shown as it is, not relative to this run.
    const std::string candidate = e.candidate_session == 0
                                      ? fmt::format("map keyframe at {:.3f} s", toSeconds(e.candidate_t))
                                      : fmt::format("keyframe at t={:.2f} s", toSeconds(e.candidate_t - t0));
    spdlog::info("{} at t={:.2f} s with {}: {} inliers of {} matches, score {:.3f} ({:.2f} normalised)",
                 e.kind == loop::LoopEvent::Kind::kRelocalisation ? "relocalisation" : "loop",
                 toSeconds(e.query_t - t0), candidate, e.inliers, e.matches, e.score, e.normalised_score);
  }
  fmt::print("{}\n", stage.summary());
  if (!args.out_loop.empty()) {
    const Trajectory corrected = stage.correctedTrajectory(tracked);
    writeTum(args.out_loop, corrected);
    fmt::print("wrote {} ({} poses, loop-corrected)\n", args.out_loop, corrected.size());
  }
  const std::filesystem::path events = loopEventsPath(args);
  if (!events.empty()) {
    loop::writeLoopEvents(events, list);
    fmt::print("wrote {} ({} loop events)\n", events.string(), list.size());
  }
  if (!args.loop_queries.empty()) {
    const auto records = stage.queryRecords();
    loop::writeLoopQueries(args.loop_queries, records);
    fmt::print("wrote {} ({} loop queries)\n", args.loop_queries, records.size());
  }
  if (!args.save_map.empty()) {
    stage.saveMap(args.save_map);
    fmt::print("wrote {} (map: {} keyframes)\n", args.save_map, stage.stats().keyframes + stage.stats().map_keyframes);
  }
}

}  // namespace supervins::app
