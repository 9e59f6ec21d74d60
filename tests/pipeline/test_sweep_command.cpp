// `supervins sweep` (src/supervins/pipeline/parameter_sweep.h): the value lists, the choice of
// the best setting, the overrides reaching the run, and bad command lines, end to end on a short
// simulated sequence generated here.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "supervins/common/error.h"
#include "supervins/pipeline/parameter_sweep.h"
#include "supervins/sim/sim_config.h"
#include "support/short_sequence.h"
#include "support/test_support.h"

namespace supervins {
namespace {

namespace fs = std::filesystem;

std::string supervins() {
  return test::supervinsBinary().string();
}

TEST(SweepValues, ParsesCommaSeparatedNumbers) {
  EXPECT_EQ(parseSweepValues("10,20,30", "--radii"), (std::vector<double>{10, 20, 30}));
  EXPECT_EQ(parseSweepValues(" 0.5 , 2 ", "--thresholds"), (std::vector<double>{0.5, 2}));
  EXPECT_EQ(parseSweepValues("7", "--radii"), (std::vector<double>{7}));
}

TEST(SweepValues, BadListsNameTheOption) {
  for (const std::string bad : {"", " ", "10,,20", "10,", "abc", "10,2x", "nan", "inf", "10,10"}) {
    SCOPED_TRACE(bad);
    try {
      parseSweepValues(bad, "--radii");
      ADD_FAILURE() << "accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("--radii"), std::string::npos) << e.what();
    }
  }
}

TEST(SweepThresholdKey, AutoFollowsTheFrontEnd) {
  EXPECT_EQ(parseSweepThresholdKey("auto", "klt"), SweepThresholdKey::kFThreshold);
  EXPECT_EQ(parseSweepThresholdKey("auto", "superpoint"), SweepThresholdKey::kRansacReprojThreshold);
  EXPECT_EQ(parseSweepThresholdKey("F_threshold", "superpoint"), SweepThresholdKey::kFThreshold);
  EXPECT_THROW(parseSweepThresholdKey("min_dist", "klt"), std::invalid_argument);
}

TEST(SweepSetting, OverridesTheKeyAndValidates) {
  VinsConfig config;
  config.frontend.min_dist = 30;
  config.frontend.f_threshold = 1;
  config.frontend.ransac_reproj_threshold = 1;
  SweepGrid grid;
  grid.threshold_key = SweepThresholdKey::kFThreshold;
  VinsConfig out = applySweepSetting(config, grid, 12, 2.5);
  EXPECT_EQ(out.frontend.min_dist, 12);
  EXPECT_EQ(out.frontend.f_threshold, 2.5);
  EXPECT_EQ(out.frontend.ransac_reproj_threshold, 1);  // the other key is left alone
  grid.threshold_key = SweepThresholdKey::kRansacReprojThreshold;
  out = applySweepSetting(config, grid, 12, 2.5);
  EXPECT_EQ(out.frontend.ransac_reproj_threshold, 2.5);
  EXPECT_EQ(out.frontend.f_threshold, 1);
  // Out of range: the validation names the key.
  try {
    applySweepSetting(config, grid, -1, 2);
    ADD_FAILURE() << "a negative radius was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("'min_dist'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(applySweepSetting(config, grid, 10, 0), ConfigError);  // ransacReprojThreshold must be > 0
  // A radius beyond the camera's image (a hang at 1e9 before the bounds).
  CameraCalibration camera;
  camera.width = 752;
  camera.height = 480;
  config.cameras.push_back(camera);
  EXPECT_NO_THROW(applySweepSetting(config, grid, 752, 2));
  try {
    applySweepSetting(config, grid, 753, 2);
    ADD_FAILURE() << "a radius beyond the image was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("'min_dist': must be at most the image's longer side, 752 px"),
              std::string::npos)
        << e.what();
  }
}

SweepRow row(std::optional<double> ate, int failures, bool initialised = true) {
  SweepRow r;
  r.ate_m = ate;
  r.failures = failures;
  r.initialised = initialised;
  return r;
}

TEST(SweepBest, LowestAteAmongRunsWithoutFailure) {
  // The lowest ATE overall (0.001) lost tracking once: not eligible.
  EXPECT_EQ(bestSweepRow({row(0.05, 0), row(0.001, 1), row(0.02, 0), row(std::nullopt, 0, false)}), 2U);
  // Exact ties keep the earlier setting.
  EXPECT_EQ(bestSweepRow({row(0.03, 0), row(0.02, 0), row(0.02, 0)}), 1U);
  // None qualifies.
  EXPECT_FALSE(bestSweepRow({row(0.01, 2), row(std::nullopt, 0, false)}).has_value());
  EXPECT_FALSE(bestSweepRow({}).has_value());
}

/// A 3 s simulated stereo + IMU sequence at half EuRoC resolution.
fs::path shortSequence() { return test::halfResolutionSequence("sweep_sequence", 3.0); }

std::string kltStereoConfig() {
  return (test::sourceDir() / "config" / "sim_stereo_imu.yaml").string();
}

// Most points a W x H image can hold pairwise at least d apart: disks of radius d/2 around them
// are disjoint and lie in the (W + d) x (H + d) rectangle.
double packingBound(double width, double height, double d) {
  return (width + d) * (height + d) / (std::numbers::pi * d * d / 4.0);
}

TEST(SweepCommand, RunsEveryOverriddenSettingAndPicksTheBest) {
  const fs::path sequence = shortSequence();
  ASSERT_TRUE(fs::exists(sequence / "mav0" / "state_groundtruth_estimate0" / "data.csv"));
  const fs::path json_path = test::scratchDir("sweep_grid") / "sweep.json";
  const auto r = test::runCommand(fmt::format(
      "{} sweep --dataset {} --config {} --frontend klt --stereo --deterministic --max-frames 50 --radii 10,80 "
      "--thresholds 1,3 --json {}",
      supervins(), sequence.string(), kltStereoConfig(), json_path.string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("best: "), std::string::npos) << r.output;
  const auto j = nlohmann::json::parse(test::readText(json_path));
  EXPECT_EQ(j["threshold_key"], "F_threshold");  // auto, for klt
  ASSERT_EQ(j["rows"].size(), 4U) << j.dump(2);
  // Radii outer, thresholds inner, as given.
  const std::vector<std::pair<double, double>> expected = {{10, 1}, {10, 3}, {80, 1}, {80, 3}};
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(j["rows"][i]["min_dist"].get<double>(), expected[i].first);
    EXPECT_EQ(j["rows"][i]["threshold"].get<double>(), expected[i].second);
  }
  // The radius reached the front end: at 80 px no more features fit than the packing bound
  // (taken at 78 px: the mask is drawn on the integer pixel grid), at 10 px the image holds
  // several times that many (max_cnt 150 on a textured scene).
  const double bound = packingBound(376, 240, 78);
  for (std::size_t i = 0; i < 4; ++i) {
    const double features = j["rows"][i]["mean_features"].get<double>();
    EXPECT_GT(features, 0.0) << i;
    if (i >= 2)
      EXPECT_LE(features, bound) << i;
    else
      EXPECT_GT(features, 2.0 * bound) << i;
  }
  // The best row is the lowest-ATE row among those without tracking failure (worked out here).
  std::optional<std::size_t> best;
  for (std::size_t i = 0; i < 4; ++i) {
    const auto& row = j["rows"][i];
    if (row["ate_m"].is_null() || row["failures"].get<int>() != 0 || !row["initialised"].get<bool>()) continue;
    if (!best || row["ate_m"].get<double>() < j["rows"][*best]["ate_m"].get<double>()) best = i;
  }
  ASSERT_TRUE(best.has_value()) << "no stereo run initialised:\n" << r.output;
  ASSERT_FALSE(j["best_index"].is_null());
  EXPECT_EQ(j["best_index"].get<std::size_t>(), *best);
  EXPECT_EQ(j["best"]["min_dist"], j["rows"][*best]["min_dist"]);
  // The ATE is a VIO's on 2.5 s of flight: centimetres at most (the simulator's images are exact).
  EXPECT_LT(j["best"]["ate_m"].get<double>(), 0.05);
}

TEST(SweepCommand, BadOptionsFailNamingTheOption) {
  const fs::path dir = test::scratchDir("sweep_bad");
  const std::string base =
      fmt::format("{} sweep --config {} --json {}", supervins(), kltStereoConfig(), (dir / "s.json").string());
  const std::string dataset = " --dataset " + dir.string();  // exists: the option checks pass
  struct Case {
    std::string args;
    int exit_code;
    std::string names;
  };
  for (const Case& c : std::vector<Case>{
           {dataset + " --radii ''", 2, "--radii"},
           {dataset + " --radii 10,abc", 2, "--radii"},
           {dataset + " --thresholds 1,,2", 2, "--thresholds"},
           {dataset + " --thresholds 1,1", 2, "--thresholds"},
           {dataset + " --threshold-key min_dist", 2, "--threshold-key"},
           {dataset + " --align best", 2, "--align"},
           {" --dataset " + (dir / "absent").string(), 2, "--dataset"},
           {dataset + " --gt " + (dir / "absent.csv").string(), 2, "--gt"},
           // --json names a folder: found before the first run, not after the last.
           {dataset + " --json " + dir.string(), 2, "--json"},
       }) {
    SCOPED_TRACE(c.args);
    const auto r = test::runCommand(base + c.args);
    EXPECT_EQ(r.exit_code, c.exit_code) << r.output;
    EXPECT_NE(r.output.find(c.names), std::string::npos) << r.output;
  }
  EXPECT_FALSE(fs::exists(dir / "s.json"));
}

TEST(SweepCommand, ADatasetWithoutGroundTruthFailsAskingForGt) {
  const fs::path sequence = shortSequence();
  const fs::path dir = test::scratchDir("sweep_no_gt");
  // The same sequence without its ground truth.
  fs::copy(sequence, dir / "seq", fs::copy_options::recursive);
  fs::remove_all(dir / "seq" / "mav0" / "state_groundtruth_estimate0");
  const auto r = test::runCommand(fmt::format("{} sweep --dataset {} --config {} --frontend klt --json {}", supervins(),
                                              (dir / "seq").string(), kltStereoConfig(), (dir / "s.json").string()));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("--gt"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "s.json"));
}

}  // namespace
}  // namespace supervins
