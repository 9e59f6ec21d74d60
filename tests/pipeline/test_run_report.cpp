// `supervins run --report` (pipeline/run_html_report.h): the choice of the report's frames
// (track_snapshots.h) on hand-made frames, and the page of a real run on a short simulated
// sequence: its sections, plots, frames and numbers, loaded in headless Chromium; bad input (an
// unwritable page path, refused before the run; --gt without --report).

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "supervins/eval/trajectory_evaluation.h"
#include "supervins/io/trajectory_io.h"
#include "supervins/pipeline/run_html_report.h"
#include "supervins/pipeline/track_images.h"
#include "supervins/pipeline/track_snapshots.h"
#include "support/check_list.h"
#include "support/headless_browser.h"
#include "support/short_sequence.h"
#include "support/test_support.h"

namespace supervins {
namespace {

namespace fs = std::filesystem;

std::size_t countOf(const std::string& text, const std::string& needle) {
  std::size_t n = 0;
  for (std::size_t pos = text.find(needle); pos != std::string::npos; pos = text.find(needle, pos + 1)) ++n;
  return n;
}

// Frame k holds features k .. k + 19 (each feature lives 20 frames), at u = 10 * id + k (it moves
// 1 px a frame), v = id; frame 12 has only its first 5 features.
FeatureFrame handMadeFrame(int k) {
  FeatureFrame f;
  f.t = fromSeconds(0.05 * k);
  const int count = k == 12 ? 5 : 20;
  for (int id = k; id < k + count; ++id) {
    FeatureObservation o;
    o.id = static_cast<FeatureId>(id);
    o.uv = {10.0 * id + k, static_cast<double>(id)};
    f.observations.push_back(o);
    o.camera = 1;  // right-image observations are not drawn
    f.observations.push_back(o);
  }
  return f;
}

TEST(TrackSnapshots, EvenlySpacedFramesAndTheWorstMomentsWithTheirTracks) {
  constexpr int kFrames = 30;
  TrackSnapshotSelector selector(kFrames);
  for (int k = 0; k < kFrames; ++k) {
    const FeatureFrame frame = handMadeFrame(k);
    FrameRecord r;
    r.t = frame.t;
    r.estimated = true;
    r.features = static_cast<int>(frame.observations.size() / 2);
    // Initialising for frames 0-4 (frame 0 has the fewest features of those: not counted),
    // tracking, lost at 20 and 21, tracking again.
    r.status = k < 5 ? EstimatorStatus::kInitialising
                     : (k == 20 || k == 21 ? EstimatorStatus::kReinitialising : EstimatorStatus::kTracking);
    r.has_pose = k >= 5;
    r.landmarks = k == 17 ? 3 : 15;
    r.latency_ms = k == 8 ? 90.0f : 20.0f;
    if (k == 0) r.features = 1;
    selector.observe(frame, r, static_cast<std::size_t>(k));
  }
  const std::vector<TrackSnapshot> snapshots = selector.snapshots();
  std::vector<std::pair<int, std::vector<SnapshotReason>>> got;
  for (const TrackSnapshot& s : snapshots)
    got.emplace_back(static_cast<int>(std::lround(toSeconds(s.t) / 0.05)), s.reasons);
  using R = SnapshotReason;
  const std::vector<std::pair<int, std::vector<SnapshotReason>>> expected = {
      {8, {R::kHighestLatency}},
      {10, {R::kOneThird}},
      {12, {R::kFewestFeatures}},
      {17, {R::kFewestLandmarks}},
      {20, {R::kTwoThirds, R::kFirstTrackingLoss}}};
  ASSERT_EQ(got.size(), expected.size());
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].first, expected[i].first) << i;
    auto a = got[i].second, b = expected[i].second;
    std::sort(a.begin(), a.end());
    std::sort(b.begin(), b.end());
    EXPECT_EQ(a, b) << "frame " << got[i].first;
  }
  // Frame 17's tracks (left observations only): ids 17..36. Going back through the ring (frames
  // 10..16), feature `id` is in frame k when k >= id - 19, and frame 12 holds only ids 12..16: so
  // each track reaches back to frame max(13, id - 19), and id 36 is new.
  const TrackSnapshot& s17 = snapshots[3];
  ASSERT_EQ(s17.tracks.size(), 20u);
  for (const SnapshotTrack& t : s17.tracks) {
    const int id = static_cast<int>(t.id);
    const int first = std::max(13, id - 19);
    EXPECT_EQ(t.length, 17 - first + 1) << "feature " << id;
    for (int k = 0; k < t.length; ++k)
      EXPECT_EQ(t.uv[static_cast<std::size_t>(k)], Eigen::Vector2f(10.0f * id + (17 - k), static_cast<float>(id)))
          << "feature " << id << " " << k;
  }
}

TEST(TrackImages, Base64AsRfc4648) {
  const auto encode = [](const std::string& s) { return encodeBase64(std::vector<unsigned char>(s.begin(), s.end())); };
  EXPECT_EQ(encode(""), "");
  EXPECT_EQ(encode("f"), "Zg==");
  EXPECT_EQ(encode("fo"), "Zm8=");
  EXPECT_EQ(encode("foo"), "Zm9v");
  EXPECT_EQ(encode("foobar"), "Zm9vYmFy");
}

// A 10 s circle at 20 Hz, tracking lost from 4 to 5 s and re-initialised, two loop closures.
RunResult handMadeRun() {
  RunResult r;
  r.frontend = "klt";
  r.stereo = true;
  for (int k = 0; k <= 200; ++k) {
    FrameRecord f;
    f.t = fromSeconds(100.0 + 0.05 * k);
    f.estimated = true;
    f.status = k < 10 ? EstimatorStatus::kInitialising
                      : (k >= 80 && k < 100 ? EstimatorStatus::kReinitialising : EstimatorStatus::kTracking);
    f.has_pose = k >= 10;
    f.features = 120;
    f.landmarks = 80;
    r.frames.push_back(f);
    if (!f.has_pose) continue;
    StampedPose p;
    p.t = f.t;
    p.p = {2.0 * std::cos(0.05 * k), 2.0 * std::sin(0.05 * k), 1.0};
    r.trajectory.push_back(p);
  }
  r.frames_tracked = r.frames_estimated = r.frames.size();
  r.first_frame_t = r.frames.front().t;
  r.initialised_t = r.trajectory.front().t;
  r.failures = 1;
  r.reinitialisations = 1;
  r.final_status = EstimatorStatus::kTracking;
  r.events = {{fromSeconds(104.0), "tracking lost, re-initialising: too few landmarks", true},
              {fromSeconds(105.0), "re-initialised", false}};
  return r;
}

TEST(RunHtmlReport, MarksTrackingLossesAndLoopClosuresAndSaysWhyThereIsNoComparison) {
  const RunResult run = handMadeRun();
  RunReportContext c;
  c.command_line = "supervins run --report r.html";
  c.ground_truth = run.trajectory;
  c.ground_truth_source = "gt.tum";
  c.loop_enabled = true;
  c.loop_summary = "loop closure: 2 loops accepted";
  for (const double t : {107.0, 109.0}) {
    loop::LoopEvent e;
    e.query_t = fromSeconds(t);
    e.candidate_t = fromSeconds(101.0);
    e.inliers = 40;
    e.matches = 60;
    c.loop_events.push_back(e);
  }
  c.loop_corrected = run.trajectory;
  const std::string html = renderRunHtmlReport(run, c);
  // The status timeline tells the four states apart, and the events are listed at their times.
  for (const char* state : {"initialising", "tracking", "lost, re-initialising", "tracking (re-initialised)"})
    EXPECT_NE(html.find(fmt::format(">{}</text>", state)), std::string::npos) << state;
  EXPECT_NE(html.find("<tr><td>4.00</td><td class=\"l\"><b style=\"color:#d62728\">tracking lost, re-initialising: too "
                      "few landmarks</b>"),
            std::string::npos);
  EXPECT_NE(html.find("<tr><td>7.00</td><td class=\"l\">loop closure with the keyframe at t = 1.00 s: 40 inliers of 60 "
                      "matches</td></tr>"),
            std::string::npos);
  // On both trajectory views: the two loop closures and the one loss as markers.
  EXPECT_EQ(countOf(html, ">loop closures (2)</text>"), 2u);
  EXPECT_EQ(countOf(html, "r=\"5\" fill=\"#9467bd\"/>"), 2u * 2u);  // (the legend's circle has r 4)
  // In the legends of the 2 views (a marker) and of the 5 time plots (the event's line).
  EXPECT_EQ(countOf(html, ">tracking lost</text>"), 2u + 5u);
  EXPECT_NE(html.find("loop-corrected ATE translation [m]"), std::string::npos);
  EXPECT_NE(html.find("<p id=\"loop-summary\">loop closure: 2 loops accepted</p>"), std::string::npos);

  // A ground truth of another time: the page says so instead of a table.
  RunReportContext elsewhere = c;
  for (StampedPose& p : *elsewhere.ground_truth) p.t += fromSeconds(500.0);
  const std::string other = renderRunHtmlReport(run, elsewhere);
  EXPECT_NE(other.find("could not be compared with the ground truth <code>gt.tum</code>"), std::string::npos);
  EXPECT_EQ(other.find("id=\"ate-table\""), std::string::npos);
  EXPECT_NE(other.find("id=\"plot-top\""), std::string::npos);  // the estimate is still drawn
}

std::vector<unsigned char> decodeBase64(const std::string& text) {
  std::vector<unsigned char> out;
  unsigned value = 0;
  int bits = 0;
  for (const char c : text) {
    const char* alphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    const char* p = c == '\0' ? nullptr : std::strchr(alphabet, c);
    if (p == nullptr) break;  // '=' or the end of the URI
    value = (value << 6) | static_cast<unsigned>(p - alphabet);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(static_cast<unsigned char>((value >> bits) & 0xff));
    }
  }
  return out;
}

// A 3 s stereo + IMU flight at half EuRoC resolution (as the sweep tests use): a run takes seconds.
fs::path shortSequence() { return test::halfResolutionSequence("report_sequence", 3.0); }

std::string runCommandLine(const fs::path& sequence, const fs::path& out) {
  return fmt::format("{} run --dataset {} --config {} --stereo --deterministic --progress 0 --out {}",
                     test::supervinsBinary().string(), sequence.string(),
                     (test::sourceDir() / "config" / "sim_stereo_imu.yaml").string(), out.string());
}

// What the page must say and hold, checked against the run's own outputs.
::testing::AssertionResult pageShowsTheRun(const std::string& html, const nlohmann::json& stats, double ate_rmse,
                                           const std::string& commit) {
  test::CheckList checks;
  for (const char* id : {"section-run", "section-summary", "section-trajectory", "section-tracking", "section-status",
                         "section-frames", "run-info", "config-values", "timings", "ate-table", "events"})
    checks.expect(html.find(fmt::format("id=\"{}\"", id)) != std::string::npos, std::string("no id ") + id);
  for (const char* id :
       {"plot-top", "plot-side", "plot-ate-time", "plot-features", "plot-frame-time", "plot-latency", "plot-status"})
    checks.expect(
        html.find(fmt::format("<svg xmlns=\"http://www.w3.org/2000/svg\" id=\"{}\"", id)) != std::string::npos,
        std::string("no plot ") + id);
  checks.expect(html.find("<script") == std::string::npos, "the page has a script");
  checks.expect(html.find("http://www.w3.org/2000/svg\"") == html.find("http"), "the page links outside itself");
  // What ran.
  checks.expect(html.find("sim_stereo_imu.yaml") != std::string::npos, "the config file is not named");
  checks.expect(html.find("--deterministic") != std::string::npos, "the command line is not there");
  checks.expect(html.find("<code>max_cnt</code></td><td class=\"l\">150</td>") != std::string::npos,
                "the effective max_cnt (150) is not listed");
  checks.expect(html.find("commit <code>" + commit + "</code>") != std::string::npos,
                "the commit " + commit + " (supervins --version) is not there");
  checks.expect(html.find("logical cores") != std::string::npos, "the machine is not described");
  // The numbers are the run's.
  const std::string tracked = fmt::format("{} frames tracked", stats["frames_tracked"].get<int>());
  checks.expect(html.find(tracked) != std::string::npos, "no '" + tracked + "'");
  checks.expect(html.find(fmt::format("<td>{:.6f}</td>", ate_rmse)) != std::string::npos,
                fmt::format("the ATE {:.6f} m of the written trajectory is not in the table", ate_rmse));
  checks.expect(html.find("initialised after") != std::string::npos, "the initialisation event is not listed");
  // The frames: evenly spaced ones and the worst moments, each a JPEG that decodes.
  for (const char* reason : {"a third of the way", "two thirds of the way", "highest latency", "fewest features"})
    checks.expect(html.find(reason) != std::string::npos, std::string("no frame for ") + reason);
  int images = 0;
  for (std::size_t pos = html.find("<img id=\"frame-"); pos != std::string::npos;
       pos = html.find("<img id=\"frame-", pos + 1)) {
    ++images;
    const std::string marker = "src=\"data:image/jpeg;base64,";
    const auto src = html.find(marker, pos);
    const auto end = html.find('"', src + marker.size());
    const cv::Mat image =
        cv::imdecode(decodeBase64(html.substr(src + marker.size(), end - src - marker.size())), cv::IMREAD_COLOR);
    checks.expect(image.cols == 376 && image.rows == 240,
                  fmt::format("frame image {} decodes to {}x{}, not 376x240", images, image.cols, image.rows));
  }
  checks.expect(images >= 3 && images <= 6, fmt::format("{} frame images, not 3 to 6", images));
  return checks.result();
}

TEST(RunReport, ThePageOfARunShowsWhatRanHowItWentAndItsFrames) {
  const fs::path sequence = shortSequence();
  const fs::path dir = test::scratchDir("report");

  // An unwritable page is a wrong command line, refused before the run: nothing ran, no trajectory.
  test::writeText(dir / "a_file", "not a folder");
  const auto bad =
      test::runCommand(runCommandLine(sequence, dir / "t.tum") + " --report " + (dir / "a_file" / "r.html").string());
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_NE(bad.output.find("--report"), std::string::npos) << bad.output;
  EXPECT_NE(bad.output.find((dir / "a_file" / "r.html").string()), std::string::npos) << bad.output;
  EXPECT_EQ(bad.output.find("frames tracked"), std::string::npos) << "it ran first:\n" << bad.output;
  EXPECT_FALSE(fs::exists(dir / "t.tum"));
  // --gt belongs to --report.
  const auto gt_alone = test::runCommand(runCommandLine(sequence, dir / "t.tum") + " --gt " +
                                         (sequence / "mav0" / "state_groundtruth_estimate0" / "data.csv").string());
  EXPECT_EQ(gt_alone.exit_code, 2) << gt_alone.output;
  EXPECT_NE(gt_alone.output.find("--report"), std::string::npos) << gt_alone.output;

  const fs::path page = dir / "report.html";
  const auto run = test::runCommand(runCommandLine(sequence, dir / "t.tum") + " --report " + page.string() +
                                    " --stats " + (dir / "s.json").string());
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("wrote " + page.string() + " (run report)"), std::string::npos) << run.output;
  const auto stats = nlohmann::json::parse(test::readText(dir / "s.json"));
  // The ATE as `supervins eval` computes it by default (posyaw, the dataset's ground truth).
  const auto ate = eval::evaluateTrajectory(
      readEurocTrajectory(sequence / "mav0" / "state_groundtruth_estimate0" / "data.csv"), readTum(dir / "t.tum"), {});
  const std::string html = test::readText(page);
  // The binary's own commit ("supervins 0.1.0 (commit 1a2b3c4)"): the test may be built at another.
  const auto version = test::runCommand(test::supervinsBinary().string() + " --version");
  const auto open = version.output.find("(commit ");
  ASSERT_NE(open, std::string::npos) << version.output;
  const std::string commit = version.output.substr(open + 8, version.output.find(')', open) - open - 8);
  EXPECT_TRUE(pageShowsTheRun(html, stats, ate.ate_translation.rmse, commit));
  // Recording for the page changes nothing in the run: the same trajectory without --report.
  const auto plain = test::runCommand(runCommandLine(sequence, dir / "plain.tum"));
  ASSERT_EQ(plain.exit_code, 0) << plain.output;
  EXPECT_TRUE(test::readText(dir / "plain.tum") == test::readText(dir / "t.tum")) << "plain.tum and t.tum differ";

  SUPERVINS_REQUIRE_CHROMIUM(chromium);
  const test::BrowserReport report = test::loadInHeadlessChromium(chromium, page, dir);
  EXPECT_TRUE(test::loadedCleanlyWith(
      report,
      {"section-run", "section-summary", "section-trajectory", "section-tracking", "section-status", "section-frames",
       "frame-0", "frame-1", "frame-2"},
      {"plot-top", "plot-side", "plot-ate-time", "plot-features", "plot-frame-time", "plot-latency", "plot-status"}));
}

}  // namespace
}  // namespace supervins
