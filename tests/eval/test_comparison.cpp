// Several estimates against one ground truth (`supervins eval --est A --est B --est C`): the
// sub-trajectory errors and boxplot numbers on cases worked out by hand, the comparison page with
// three estimates (its numbers, and in headless Chromium its sections and plots), and the bad
// inputs (mismatched --est/--label, an estimate that does not overlap, an unwritable page path).
// (With one --est, eval's own tests cover the non-overlapping estimate and the output paths.)

#include <gtest/gtest.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "supervins/eval/comparison_report.h"
#include "supervins/eval/synthetic_drift.h"
#include "supervins/io/trajectory_io.h"
#include "support/check_list.h"
#include "support/headless_browser.h"
#include "support/test_support.h"

namespace supervins::eval {
namespace {

namespace fs = std::filesystem;

std::size_t countOf(const std::string& text, const std::string& needle) {
  std::size_t n = 0;
  for (std::size_t pos = text.find(needle); pos != std::string::npos; pos = text.find(needle, pos + 1)) ++n;
  return n;
}

// A straight flight along x, a pose every 0.25 m (exact in binary), and an estimate whose
// positions are scaled by `scale` about the origin.
std::pair<Trajectory, Trajectory> straightFlight(std::size_t poses, double scale) {
  Trajectory gt, est;
  for (std::size_t k = 0; k < poses; ++k) {
    StampedPose p;
    p.t = fromSeconds(static_cast<double>(k) * 0.1);
    p.p = {0.25 * static_cast<double>(k), 0.0, 1.0};
    gt.push_back(p);
    p.p.x() *= scale;
    est.push_back(p);
  }
  return {gt, est};
}

TEST(SubTrajectoryErrors, AScaleErrorGrowsWithTheLength) {
  const auto [gt, est] = straightFlight(41, 1.02);  // 10 m of path
  for (const double length : {2.0, 5.0}) {
    const SubTrajectoryErrors e = subTrajectoryErrors(gt, est, length);
    // Every start with a pose `length` metres on: 41 - length / 0.25 of them.
    ASSERT_EQ(e.translation_m.size(), 41u - static_cast<std::size_t>(length / 0.25)) << length;
    for (std::size_t i = 0; i < e.translation_m.size(); ++i) {
      EXPECT_NEAR(e.translation_m[i], 0.02 * length, 1e-12) << length << " " << i;
      EXPECT_NEAR(e.translation_percent[i], 2.0, 1e-9) << length << " " << i;
      EXPECT_NEAR(e.rotation_deg[i], 0.0, 1e-9) << length << " " << i;
    }
  }
  // Longer than the path: no sample.
  EXPECT_TRUE(subTrajectoryErrors(gt, est, 10.5).translation_m.empty());
  EXPECT_THROW(subTrajectoryErrors(gt, est, 0.0), std::invalid_argument);
  EXPECT_THROW(subTrajectoryErrors(gt, Trajectory(est.begin(), est.end() - 1), 1.0), std::invalid_argument);
}

TEST(SubTrajectoryErrors, DefaultLengthsAreTenToFiftyPercentOfThePath) {
  EXPECT_EQ(defaultSubTrajectoryLengths(40.0), (std::vector<double>{4, 8, 12, 16, 20}));
  // Two significant digits: 123.4 -> 120, 246.8 -> 250, 370.2 -> 370, 493.6 -> 490, 617 -> 620.
  EXPECT_EQ(defaultSubTrajectoryLengths(1234.0), (std::vector<double>{120, 250, 370, 490, 620}));
  EXPECT_TRUE(defaultSubTrajectoryLengths(0.0).empty());
}

TEST(BoxValues, QuartilesAsNumpyAndWhiskersWithinOneAndAHalfBoxes) {
  const BoxValues a = boxValues({10, 9, 8, 7, 6, 5, 4, 3, 2, 1});
  EXPECT_DOUBLE_EQ(a.q1, 3.25);
  EXPECT_DOUBLE_EQ(a.median, 5.5);
  EXPECT_DOUBLE_EQ(a.q3, 7.75);
  EXPECT_DOUBLE_EQ(a.whisker_low, 1.0);
  EXPECT_DOUBLE_EQ(a.whisker_high, 10.0);
  // 30 lies beyond q3 + 1.5 * (8.5 - 3.5) = 16: the whisker ends at 10.
  const BoxValues b = boxValues({1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 30});
  EXPECT_DOUBLE_EQ(b.q1, 3.5);
  EXPECT_DOUBLE_EQ(b.median, 6.0);
  EXPECT_DOUBLE_EQ(b.q3, 8.5);
  EXPECT_DOUBLE_EQ(b.whisker_high, 10.0);
  EXPECT_DOUBLE_EQ(b.whisker_low, 1.0);
  EXPECT_THROW(boxValues({}), std::invalid_argument);
}

class CompareCommand : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = test::scratchDir("compare");
    // One ground truth and three estimates of it whose drift grows 4x from each to the next
    // (the same random walk, scaled): their errors must come out in that order.
    for (std::size_t k = 0; k < 3; ++k) {
      SyntheticDriftOptions o;
      o.position_drift_m_per_sqrt_s = 0.005 * std::pow(4.0, static_cast<double>(k));
      const auto data = makeSyntheticDrift(o);
      if (k == 0) writeTum(dir_ / "gt.tum", data.ground_truth);
      writeTum(dir_ / fmt::format("est{}.tum", k), data.estimate);
      estimates_.push_back(data.estimate);
      ground_truth_ = data.ground_truth;
    }
  }
  std::string estimatesArgs() const {
    std::string args = " --gt " + (dir_ / "gt.tum").string();
    for (int k = 0; k < 3; ++k) args += " --est " + (dir_ / fmt::format("est{}.tum", k)).string();
    return args;
  }
  std::string eval() const { return test::supervinsBinary().string() + " eval"; }

  fs::path dir_;
  Trajectory ground_truth_;
  std::vector<Trajectory> estimates_;
};

// The page's numbers are each estimate's own evaluation, and its structure is complete.
::testing::AssertionResult comparisonPageMatches(const std::string& html, const nlohmann::json& j, const Trajectory& gt,
                                                 const std::vector<Trajectory>& estimates) {
  test::CheckList checks;
  const std::vector<std::string> labels = {"slow drift", "medium", "fast <drift>"};
  checks.expect(html.find("fast &lt;drift&gt;") != std::string::npos, "the third label is not on the page, escaped");
  checks.expect(html.find("<script") == std::string::npos, "the page has a script");
  checks.expect(html.find("http://www.w3.org/2000/svg\"") == html.find("http"), "the page links outside itself");
  for (const char* id :
       {"id=\"summary\"", "id=\"plot-top\"", "id=\"plot-side\"", "id=\"plot-ate-time\"", "id=\"plot-rpe-translation\"",
        "id=\"plot-rpe-rotation\"", "id=\"table-0\"", "id=\"table-1\"", "id=\"table-2\""})
    checks.expect(html.find(id) != std::string::npos, std::string("no ") + id);
  checks.expect(countOf(html, "<svg ") == 5, fmt::format("{} plots, not 5", countOf(html, "<svg ")));
  const std::size_t lengths = j["sub_trajectory_lengths_m"].size();
  checks.expect(lengths == 5, fmt::format("{} sub-trajectory lengths, not 5", lengths));
  checks.expect(j["estimates"].size() == 3, "the JSON does not hold three estimates");
  if (j["estimates"].size() != 3) return checks.result();
  std::vector<double> medians;
  for (std::size_t k = 0; k < 3; ++k) {
    const auto& e = j["estimates"][k];
    checks.expect(e["label"] == labels[k], fmt::format("estimate {} is labelled {}", k, e["label"].dump()));
    const EvaluationResult own = evaluateTrajectory(gt, estimates[k], EvaluationOptions{});
    const double rmse = e["ate"]["translation_m"]["rmse"].get<double>();
    checks.expect(
        std::abs(rmse - own.ate_translation.rmse) < 1e-12,
        fmt::format("estimate {}: ATE {} in the JSON, {} evaluated alone", k, rmse, own.ate_translation.rmse));
    checks.expect(html.find(fmt::format("{:.6f}", own.ate_translation.rmse)) != std::string::npos,
                  fmt::format("estimate {}: its ATE {:.6f} is not on the page", k, own.ate_translation.rmse));
    checks.expect(e["sub_trajectories"].size() == lengths, fmt::format("estimate {}: sub-trajectories", k));
    medians.push_back(e["sub_trajectories"].back()["translation_m"]["median"].get<double>());
  }
  // Two boxes (translation, rotation) per estimate and length: 3 x 5 x 2 medians drawn 2 px wide.
  checks.expect(countOf(html, "stroke-width=\"2\"/>") >= 30, "fewer than 30 boxes drawn");
  checks.expect(medians[0] < medians[1] && medians[1] < medians[2],
                fmt::format("the longest sub-trajectory's median errors {} {} {} do not grow with the drift",
                            medians[0], medians[1], medians[2]));
  return checks.result();
}

TEST_F(CompareCommand, ThreeEstimatesOnOnePage) {
  const fs::path page = dir_ / "compare.html";
  const auto r = test::runCommand(eval() + estimatesArgs() +
                                  " --label 'slow drift' --label medium --label 'fast <drift>' --html " +
                                  page.string() + " --json " + (dir_ / "compare.json").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("summary against"), std::string::npos) << r.output;
  EXPECT_EQ(countOf(r.output, "\nATE ("), 3u) << r.output;  // a table per estimate
  const std::string html = test::readText(page);
  const auto j = nlohmann::json::parse(test::readText(dir_ / "compare.json"));
  EXPECT_TRUE(comparisonPageMatches(html, j, ground_truth_, estimates_));

  SUPERVINS_REQUIRE_CHROMIUM(chromium);
  const test::BrowserReport report = test::loadInHeadlessChromium(chromium, page, dir_);
  EXPECT_TRUE(
      test::loadedCleanlyWith(report,
                              {"section-summary", "section-trajectories", "section-sub-trajectories",
                               "section-estimates", "summary", "table-0", "table-1", "table-2"},
                              {"plot-top", "plot-side", "plot-ate-time", "plot-rpe-translation", "plot-rpe-rotation"}));
}

// One --est: eval's page as before (its content is test_report.cpp's), and it renders cleanly.
TEST_F(CompareCommand, TheSingleEstimatePageRendersInChromium) {
  const fs::path page = dir_ / "one.html";
  const auto r = test::runCommand(eval() + " --gt " + (dir_ / "gt.tum").string() + " --est " +
                                  (dir_ / "est1.tum").string() + " --report " + page.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output.find("summary against"), std::string::npos) << r.output;  // not the comparison
  SUPERVINS_REQUIRE_CHROMIUM(chromium);
  const test::BrowserReport report = test::loadInHeadlessChromium(chromium, page, dir_);
  EXPECT_TRUE(test::loadedCleanlyWith(report, {}, {}));
  const nlohmann::json svgs = report.page.value("svgs", nlohmann::json::array());
  ASSERT_EQ(svgs.size(), 4u) << report.page.dump();
  for (const auto& svg : svgs) {
    EXPECT_GT(svg["width"].get<double>(), 100.0) << svg.dump();
    EXPECT_GT(svg["shapes"].get<int>(), 12) << svg.dump();
  }
}

TEST_F(CompareCommand, FixedSubTrajectoryLengthsAndDefaultLabels) {
  const auto r = test::runCommand(eval() + estimatesArgs() + " --rpe-lengths 2,5 --json " + (dir_ / "c.json").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(test::readText(dir_ / "c.json"));
  EXPECT_EQ(j["sub_trajectory_lengths_m"], nlohmann::json({2.0, 5.0}));
  ASSERT_EQ(j["estimates"].size(), 3u);
  EXPECT_EQ(j["estimates"][1]["label"], "est1");  // the file's name without its extension
}

TEST_F(CompareCommand, MismatchedLabelsExitTwoBeforeReadingAnything) {
  struct Case {
    std::string labels;
    std::string says;
  };
  for (const Case& c : {Case{" --label a --label b", "2 --label for 3 --est"},
                        Case{" --label a --label b --label c --label d", "4 --label for 3 --est"},
                        Case{" --label a --label b --label a", "'a' is given twice"}}) {
    SCOPED_TRACE(c.labels);
    const auto r = test::runCommand(eval() + estimatesArgs() + c.labels + " --html " + (dir_ / "x.html").string());
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_NE(r.output.find(c.says), std::string::npos) << r.output;
    EXPECT_EQ(countOf(r.output, "\n"), 1u) << r.output;
    EXPECT_FALSE(fs::exists(dir_ / "x.html"));
  }
}

TEST_F(CompareCommand, AnEstimateThatDoesNotOverlapIsNamed) {
  // The second estimate 1000 s later than the ground truth.
  Trajectory late = estimates_[1];
  for (StampedPose& p : late) p.t += fromSeconds(1000.0);
  writeTum(dir_ / "late.tum", late);
  const auto r = test::runCommand(eval() + " --gt " + (dir_ / "gt.tum").string() + " --est " +
                                  (dir_ / "est0.tum").string() + " --est " + (dir_ / "late.tum").string() +
                                  " --label good --label shifted --html " + (dir_ / "x.html").string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("estimate 'shifted' (" + (dir_ / "late.tum").string() + ")"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("the time ranges do not overlap"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("'good'"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "x.html"));
}

TEST_F(CompareCommand, AnUnwritablePagePathExitsTwoBeforeTheWork) {
  test::writeText(dir_ / "a_file", "not a folder");
  for (const std::string option : {"--html", "--report", "--json"}) {
    SCOPED_TRACE(option);
    const fs::path bad = dir_ / "a_file" / "page.html";  // below a regular file
    // A good second output, which must not be written either.
    const std::string other_option = option == "--json" ? "--html" : "--json";
    const fs::path other = dir_ / ("other_for_" + option.substr(2));
    const auto r = test::runCommand(eval() + estimatesArgs() + " " + option + " " + bad.string() + " " + other_option +
                                    " " + other.string());
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_NE(r.output.find(option), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(bad.string()), std::string::npos) << r.output;
    // Checked before the work: no table printed, no other output written.
    EXPECT_EQ(r.output.find("summary against"), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(other));
  }
  // A folder is not a page either.
  const auto r = test::runCommand(eval() + estimatesArgs() + " --html " + dir_.string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("is a folder"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace supervins::eval
