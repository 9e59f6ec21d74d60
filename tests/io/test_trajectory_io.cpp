#include <gtest/gtest.h>

#include <random>

#include "supervins/common/error.h"
#include "supervins/io/trajectory_io.h"
#include "support/test_support.h"

namespace supervins {
namespace {

Trajectory makeTrajectory() {
  Trajectory trajectory;
  for (int i = 0; i < 5; ++i) {
    StampedPose pose;
    pose.t = 1403715273262142976 + i * 50'000'001LL;
    pose.p = {0.1 * i + 1.0 / 3.0, -0.2 * i, 1e-9 * i};
    pose.q = Eigen::Quaterniond(Eigen::AngleAxisd(0.1 * i + 0.123456789012345, Eigen::Vector3d(1, 2, 3).normalized()));
    trajectory.push_back(pose);
  }
  return trajectory;
}

TEST(TrajectoryIo, TumRoundTripIsExact) {
  const auto dir = test::scratchDir("tum");
  const Trajectory original = makeTrajectory();
  writeTum(dir / "a.tum", original);
  const Trajectory read = readTum(dir / "a.tum");
  ASSERT_EQ(read.size(), original.size());
  for (std::size_t i = 0; i < read.size(); ++i) {
    EXPECT_EQ(read[i].t, original[i].t);
    EXPECT_EQ(read[i].p, original[i].p);  // shortest round-trip doubles: bit exact
    EXPECT_LT(read[i].q.angularDistance(original[i].q), 1e-15);
  }
  EXPECT_EQ(readTrajectory(dir / "a.tum").size(), original.size());
}

TEST(TrajectoryIo, TumRepeatedStampKeepsLast) {
  const auto dir = test::scratchDir("tum");
  test::writeText(dir / "r.txt", "1.0 0 0 0 0 0 0 1\n2.0 1 0 0 0 0 0 1\n2.0 5 0 0 0 0 0 1\n3.0 2 0 0 0 0 0 1\n");
  const Trajectory t = readTum(dir / "r.txt");
  ASSERT_EQ(t.size(), 3u);
  EXPECT_EQ(t[1].p.x(), 5.0);
}

TEST(TrajectoryIo, TumBadInput) {
  const auto dir = test::scratchDir("tum");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"2.0 0 0 0 0 0 0 1\n1.0 0 0 0 0 0 0 1\n", ":2:"},  // goes back in time
      {"1.0 0 0 0 0 0 0\n", ":1:"},                       // 7 fields
      {"1.0 0 0 0 0 0 0 0\n", ":1:"},                     // zero quaternion
      {"1.0 0 0 x 0 0 0 1\n", ":1:"},                     // not a number
      {"", "no poses"},                                   // empty
  };
  for (const auto& [text, expected] : cases) {
    test::writeText(dir / "bad.txt", text);
    try {
      readTum(dir / "bad.txt");
      ADD_FAILURE() << "no error for: " << text;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
    }
  }
}

TEST(TrajectoryIo, AbsurdCoordinatesNameTheLine) {
  // 1e300 is a finite number but no position: the evaluation's squares overflowed to an inf ATE.
  const auto dir = test::scratchDir("absurd");
  test::writeText(dir / "a.tum", "1.0 0 0 0 0 0 0 1\n2.0 1e300 0 0 0 0 0 1\n");
  test::writeText(dir / "a.csv", "1000,0,0,0,1,0,0,0\n2000,0,-2e8,0,1,0,0,0\n");
  test::writeText(dir / "a.kitti", "1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 0 0 1 0 0 0 0 1 3e9\n");
  for (const char* name : {"a.tum", "a.csv", "a.kitti"}) {
    try {
      readTrajectory(dir / name);
      ADD_FAILURE() << "no error for " << name;
    } catch (const InputError& e) {
      const std::string message = e.what();
      EXPECT_NE(message.find(std::string(name) + ":2:"), std::string::npos) << message;
      EXPECT_NE(message.find("1e+08 m"), std::string::npos) << message;
    }
  }
  // Earth-fixed coordinates (ECEF: ~6.4e6 m) are fine.
  test::writeText(dir / "ecef.tum", "1.0 4.2e6 0.6e6 4.7e6 0 0 0 1\n");
  EXPECT_EQ(readTum(dir / "ecef.tum").size(), 1u);
}

TEST(TrajectoryIo, EurocStatesRoundTrip) {
  const auto dir = test::scratchDir("euroc");
  std::vector<GroundTruthState> states;
  for (const auto& pose : makeTrajectory()) {
    GroundTruthState s;
    s.pose = pose;
    s.velocity = {1, 2, 3};
    s.gyro_bias = {0.01, 0.02, 0.03};
    s.accel_bias = {-0.1, 0.2, 0.05};
    s.has_velocity_and_biases = true;
    states.push_back(s);
  }
  writeEurocStates(dir / "gt.csv", states);
  const auto read = readEurocStates(dir / "gt.csv");
  ASSERT_EQ(read.size(), states.size());
  EXPECT_EQ(read[2].pose.t, states[2].pose.t);
  EXPECT_EQ(read[2].pose.p, states[2].pose.p);
  EXPECT_EQ(read[2].accel_bias, states[2].accel_bias);
  EXPECT_TRUE(read[2].has_velocity_and_biases);
  EXPECT_EQ(readTrajectory(dir / "gt.csv").size(), states.size());
}

TEST(TrajectoryIo, KittiPosesAndTimes) {
  const auto dir = test::scratchDir("kitti");
  test::writeText(dir / "k.txt", "1 0 0 1 0 1 0 2 0 0 1 3\n0 -1 0 4 1 0 0 5 0 0 1 6\n");
  test::writeText(dir / "t.txt", "0.0\n0.1\n");
  const Trajectory t = readKitti(dir / "k.txt", dir / "t.txt");
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(t[1].t, 100'000'000);
  EXPECT_EQ(t[1].p, Eigen::Vector3d(4, 5, 6));
  EXPECT_NEAR(t[1].q.toRotationMatrix()(0, 1), -1.0, 1e-12);
  EXPECT_EQ(readKitti(dir / "k.txt")[1].t, kNsPerSecond);
  test::writeText(dir / "t3.txt", "0.0\n0.1\n0.2\n");
  EXPECT_THROW(readKitti(dir / "k.txt", dir / "t3.txt"), InputError);
  test::writeText(dir / "bad.txt", "2 0 0 1 0 1 0 2 0 0 1 3\n");
  EXPECT_THROW(readKitti(dir / "bad.txt"), InputError);
}

TEST(TrajectoryIo, ReadsTheRealFiles) {
  SUPERVINS_REQUIRE_SHARED(real, "data/real");
  const Trajectory kitti = readTrajectory(real / "evo_test_data/KITTI_00_gt.txt");
  EXPECT_EQ(kitti.size(), 4541u);
  const Trajectory tum = readTrajectory(real / "evo_test_data/fr2_desk_groundtruth.txt");
  EXPECT_GT(tum.size(), 1000u);
  const auto states = readEurocStates(real / "openvins_euroc_groundtruth/V1_02_medium.csv");
  EXPECT_TRUE(states.front().has_velocity_and_biases);
  EXPECT_EQ(states.front().pose.t, 1403715524907143168);
  const Trajectory mh = readTrajectory(real / "openvins_euroc_groundtruth/MH_01_easy.txt");
  EXPECT_EQ(mh.front().t, 1403636580838560000);
  // V102.txt repeats 4 time stamps: the TUM tools keep 803 distinct poses.
  EXPECT_EQ(readTrajectory(real / "evo_test_data/V102.txt").size(), 803u);
}

}  // namespace
}  // namespace supervins

namespace supervins {
namespace {

// Truncated, garbled and empty trajectory files of every format: each read either succeeds
// with finite, time-ordered poses or throws InputError naming the file; nothing crashes.
TEST(TrajectoryIo, TruncatedGarbledAndEmptyFilesNeverCrash) {
  const auto dir = test::scratchDir("fuzz");
  writeTum(dir / "a.tum", makeTrajectory());
  std::vector<GroundTruthState> states;
  for (const auto& pose : makeTrajectory()) {
    GroundTruthState s;
    s.pose = pose;
    states.push_back(s);
  }
  writeEurocStates(dir / "b.csv", states);
  test::writeText(dir / "c.txt", "1 0 0 1 0 1 0 2 0 0 1 3\n0 -1 0 4 1 0 0 5 0 0 1 6\n1 0 0 7 0 1 0 8 0 0 1 9\n");
  std::mt19937 rng(99);
  int errors = 0;
  for (const std::string name : {"a.tum", "b.csv", "c.txt"}) {
    const std::string original = test::readText(dir / name);
    std::vector<std::string> variants = {"", "\n\n", std::string(3, '\0'), "#only a comment\n", "\xef\xbb\xbf\x01"};
    for (std::size_t cut = 1; cut < original.size(); cut += original.size() / 7 + 1)
      variants.push_back(original.substr(0, cut));
    for (int k = 0; k < 40; ++k) {
      std::string garbled = original;
      for (int j = 0; j < 4; ++j)
        garbled[std::uniform_int_distribution<std::size_t>(0, garbled.size() - 1)(rng)] =
            static_cast<char>(std::uniform_int_distribution<int>(0, 255)(rng));
      variants.push_back(garbled);
    }
    for (const auto& variant : variants) {
      const auto path = dir / ("fuzz_" + name);
      test::writeText(path, variant);
      try {
        const Trajectory t = readTrajectory(path);
        ASSERT_FALSE(t.empty());
        for (std::size_t i = 0; i < t.size(); ++i) {
          EXPECT_TRUE(t[i].p.allFinite());
          EXPECT_NEAR(t[i].q.norm(), 1.0, 1e-9);
          if (i > 0) {
            EXPECT_GT(t[i].t, t[i - 1].t);
          }
        }
      } catch (const InputError& e) {
        ++errors;
        EXPECT_NE(std::string(e.what()).find("fuzz_" + name), std::string::npos) << e.what();
      }
    }
  }
  EXPECT_GT(errors, 60);
}

}  // namespace
}  // namespace supervins
