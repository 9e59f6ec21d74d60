// `supervins eval` on input it cannot evaluate: out-of-range options are a wrong command line
// (exit 2, naming the option), files it cannot use are bad input (exit 1, naming the file), and
// neither gives a result.

#include <gtest/gtest.h>

#include <filesystem>

#include "supervins/eval/synthetic_drift.h"
#include "supervins/io/trajectory_io.h"
#include "support/test_support.h"

namespace supervins::eval {
namespace {

namespace fs = std::filesystem;

class EvalCommandBounds : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = test::scratchDir("eval_bounds");
    const auto data = makeSyntheticDrift({});
    writeTum(dir_ / "gt.tum", data.ground_truth);
    writeTum(dir_ / "est.tum", data.estimate);
  }
  test::CommandResult eval(const std::string& args) const {
    return test::runCommand(test::supervinsBinary().string() + " eval --gt " + (dir_ / "gt.tum").string() + " --est " +
                            args);
  }
  std::string est() const { return (dir_ / "est.tum").string(); }
  fs::path dir_;
};

TEST_F(EvalCommandBounds, OutOfRangeOptionsExitTwoNamingTheOption) {
  // --max-dt 1e308 overflowed the nanosecond time stamps; nan passed CLI11's range checks.
  for (const std::string& args :
       {std::string(" --max-dt 1e308"), std::string(" --max-dt nan"), std::string(" --max-dt 2"),
        std::string(" --offset nan"), std::string(" --offset 1e300"), std::string(" --offset -inf"),
        std::string(" --rpe-delta nan"), std::string(" --rpe-delta 1e300")}) {
    SCOPED_TRACE(args);
    const auto r = eval(est() + args + " --json " + (dir_ / "r.json").string());
    EXPECT_EQ(r.exit_code, 2) << r.output;
    const std::string option = args.substr(1, args.find(' ', 1) - 1);
    EXPECT_NE(r.output.find(option), std::string::npos) << r.output;
    EXPECT_EQ(r.output.find("ATE"), std::string::npos) << r.output;
  }
  EXPECT_FALSE(fs::exists(dir_ / "r.json"));
  // The bounds leave ordinary values alone.
  EXPECT_EQ(eval(est() + " --max-dt 0.5 --offset -0.01").exit_code, 0);
}

TEST_F(EvalCommandBounds, UnwritableOutputsExitTwoBeforeEvaluating) {
  test::writeText(dir_ / "a_file", "x");
  for (const std::string& args : {" --json " + dir_.string(), " --report " + (dir_ / "a_file" / "r.html").string(),
                                  std::string(" --json /sys/supervins-eval.json")}) {
    if (args.find("/sys/") != std::string::npos && !fs::is_directory("/sys")) continue;
    SCOPED_TRACE(args);
    const auto r = eval(est() + args);
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_NE(r.output.find(args.substr(1, args.find(' ', 1) - 1)), std::string::npos) << r.output;
    EXPECT_EQ(r.output.find("ATE"), std::string::npos) << r.output;
  }
}

TEST_F(EvalCommandBounds, AbsurdCoordinatesExitOneNamingTheLine) {
  // It used to print an ATE of inf and exit 0.
  test::writeText(dir_ / "huge.tum", test::readText(dir_ / "est.tum") + "999999 1e300 0 0 0 0 0 1\n");
  const auto r = eval((dir_ / "huge.tum").string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("huge.tum:"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("inf"), std::string::npos) << r.output;
}

TEST_F(EvalCommandBounds, TooFewOverlappingPosesSayHowManyOfWhichFile) {
  // Two poses of the estimate at ground-truth times.
  const Trajectory gt = readTum(dir_ / "gt.tum");
  writeTum(dir_ / "two.tum", Trajectory{gt[10], gt[20]});
  const auto r = eval((dir_ / "two.tum").string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find((dir_ / "two.tum").string() + " has only 2 poses"), std::string::npos) << r.output;

  // Two of many overlap in time.
  Trajectory shifted = readTum(dir_ / "est.tum");
  for (std::size_t k = 2; k < shifted.size(); ++k) shifted[k].t += 25'000'000;  // half a 20 Hz period
  writeTum(dir_ / "shifted.tum", shifted);
  const auto s = eval((dir_ / "shifted.tum").string());
  EXPECT_EQ(s.exit_code, 1) << s.output;
  EXPECT_NE(s.output.find("only 2 poses of " + (dir_ / "shifted.tum").string() +
                          " overlap the ground truth within --max-dt 0.02 s, need at least 3"),
            std::string::npos)
      << s.output;
}

}  // namespace
}  // namespace supervins::eval
