#include <gtest/gtest.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "supervins/eval/html_report.h"
#include "supervins/eval/synthetic_drift.h"
#include "supervins/io/trajectory_io.h"
#include "support/test_support.h"

namespace supervins::eval {
namespace {

std::size_t countOf(const std::string& text, const std::string& needle) {
  std::size_t n = 0;
  for (std::size_t pos = text.find(needle); pos != std::string::npos; pos = text.find(needle, pos + 1)) ++n;
  return n;
}

TEST(Report, HtmlHasTheFourFiguresAndTheNumbers) {
  const auto data = makeSyntheticDrift({});
  EvaluationOptions options;
  const EvaluationResult r = evaluateTrajectory(data.ground_truth, data.estimate, options);
  const std::string html = renderHtmlReport(r, options, {"gt.tum", "est <1>.tum"});
  EXPECT_EQ(countOf(html, "<svg "), 4u);
  EXPECT_EQ(countOf(html, "</svg>"), 4u);
  EXPECT_NE(html.find(fmt::format("{:.6f}", r.ate_translation.rmse)), std::string::npos);
  EXPECT_NE(html.find("est &lt;1&gt;.tum"), std::string::npos);             // escaped
  EXPECT_EQ(html.find("<script"), std::string::npos);                       // self-contained, static
  EXPECT_EQ(html.find("http://www.w3.org/2000/svg\""), html.find("http"));  // no external links but the SVG namespace
  EXPECT_NE(html.find("Gaussian"), std::string::npos);
}

TEST(Report, JsonMatchesTheResult) {
  const auto data = makeSyntheticDrift({});
  EvaluationOptions options;
  const EvaluationResult r = evaluateTrajectory(data.ground_truth, data.estimate, options);
  const nlohmann::json j = toJson(r, options, {"a", "b"});
  EXPECT_DOUBLE_EQ(j["ate"]["translation_m"]["rmse"].get<double>(), r.ate_translation.rmse);
  EXPECT_EQ(j["association"]["pairs"].get<std::size_t>(), r.pairs.size());
  EXPECT_EQ(j["alignment"]["kind"], "posyaw");
  EXPECT_EQ(j["ate_series"]["rows"].size(), r.pairs.size());
}

class EvalCommand : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = test::scratchDir("eval");
    const auto data = makeSyntheticDrift({});
    writeTum(dir_ / "gt.tum", data.ground_truth);
    writeTum(dir_ / "est.tum", data.estimate);
  }
  std::string binary() const { return test::supervinsBinary().string(); }
  std::filesystem::path dir_;
};

TEST_F(EvalCommand, WritesTableJsonAndReport) {
  const auto result =
      test::runCommand(binary() + " eval --gt " + (dir_ / "gt.tum").string() + " --est " + (dir_ / "est.tum").string() +
                       " --json " + (dir_ / "r.json").string() + " --report " + (dir_ / "r.html").string());
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_NE(result.output.find("ATE"), std::string::npos);
  EXPECT_NE(result.output.find("rmse"), std::string::npos);
  const auto j = nlohmann::json::parse(test::readText(dir_ / "r.json"));
  EXPECT_GT(j["ate"]["translation_m"]["rmse"].get<double>(), 0.0);
  EXPECT_NE(test::readText(dir_ / "r.html").find("<svg"), std::string::npos);
}

TEST_F(EvalCommand, WrongArgumentsExitTwoWithOneLine) {
  for (const std::string args :
       {" eval --gt x", " eval --gt a --est b --align se4", " eval --bogus", " nosuchcommand"}) {
    const auto result = test::runCommand(binary() + args);
    EXPECT_EQ(result.exit_code, 2) << args << ": " << result.output;
    EXPECT_EQ(countOf(result.output, "\n"), 1u) << args << ": " << result.output;
  }
}

TEST_F(EvalCommand, BadFilesExitOneNamingTheFileAndKeepOutputs) {
  test::writeText(dir_ / "bad.tum", "1.0 0 0 0 0 0 0 1\n2.0 0 0 oops 0 0 0 1\n");
  test::writeText(dir_ / "r.json", "previous");
  const auto result = test::runCommand(binary() + " eval --gt " + (dir_ / "gt.tum").string() + " --est " +
                                       (dir_ / "bad.tum").string() + " --json " + (dir_ / "r.json").string());
  EXPECT_EQ(result.exit_code, 1);
  EXPECT_NE(result.output.find("bad.tum:2:"), std::string::npos) << result.output;
  EXPECT_EQ(test::readText(dir_ / "r.json"), "previous");  // nothing already written is lost
}

TEST_F(EvalCommand, HelpOnEverySubcommand) {
  for (const std::string cmd : {"", " eval", " demo-trajectories", " dataset-info"}) {
    const auto result = test::runCommand(binary() + cmd + " --help");
    EXPECT_EQ(result.exit_code, 0) << cmd;
    EXPECT_NE(result.output.find("Usage"), std::string::npos) << cmd;
  }
}

}  // namespace
}  // namespace supervins::eval
