// Bad input must give a clear error naming the file (and line), never a crash or a silently
// wrong answer. Each case starts from a valid tiny dataset and breaks one thing.

#include <cmath>
#include <gtest/gtest.h>

#include <random>

#include <opencv2/imgcodecs.hpp>

#include "io/euroc_fixture.h"
#include "supervins/common/error.h"
#include "supervins/io/euroc_dataset.h"
#include "supervins/io/euroc_sensor_yaml.h"
#include "support/check_list.h"
#include "support/test_support.h"

namespace supervins {
namespace {

namespace fs = std::filesystem;

// Opening the dataset (and loading its images) fails with an error whose message contains
// every one of `needles`.
::testing::AssertionResult failsMentioning(const fs::path& root, const std::vector<std::string>& needles) {
  try {
    const EurocDataset dataset(root);
    for (const auto& f : dataset.frames()) dataset.loadImage(f.left, dataset.cam0());
    return ::testing::AssertionFailure() << "no error; expected one mentioning " << needles.front();
  } catch (const std::runtime_error& e) {
    test::CheckList checks;
    for (const auto& needle : needles)
      checks.expect(std::string(e.what()).find(needle) != std::string::npos, "'" + needle + "' not in: " + e.what());
    return checks.result();
  }
}

class EurocBadInput : public ::testing::Test {
 protected:
  void SetUp() override { root_ = test::writeTinyEuroc(test::scratchDir("bad")); }
  fs::path mav0() const { return root_ / "mav0"; }
  void replaceLine(const fs::path& file, int line, const std::string& text) {
    std::string content = test::readText(file);
    std::vector<std::string> lines;
    std::size_t start = 0;
    while (start < content.size()) {
      const std::size_t end = content.find('\n', start);
      lines.push_back(content.substr(start, end - start));
      start = end == std::string::npos ? content.size() : end + 1;
    }
    lines.at(static_cast<std::size_t>(line - 1)) = text;
    std::string joined;
    for (const auto& l : lines) joined += l + "\n";
    test::writeText(file, joined);
  }
  fs::path root_;
};

TEST_F(EurocBadInput, MissingFolders) {
  EXPECT_TRUE(failsMentioning(root_ / "nothing_here", {"does not exist"}));
  fs::remove_all(mav0() / "imu0");
  EXPECT_TRUE(failsMentioning(root_, {"imu0"}));
}

TEST_F(EurocBadInput, MissingDataCsv) {
  fs::remove(mav0() / "cam0" / "data.csv");
  EXPECT_TRUE(failsMentioning(root_, {"cam0/data.csv", "does not exist"}));
}

TEST_F(EurocBadInput, MissingSensorYaml) {
  fs::remove(mav0() / "cam0" / "sensor.yaml");
  EXPECT_TRUE(failsMentioning(root_, {"cam0/sensor.yaml"}));
}

TEST_F(EurocBadInput, MalformedImuLine) {
  replaceLine(mav0() / "imu0" / "data.csv", 5, "999965000000,0.1,abc,0.3,0.1,0.2,9.8");
  EXPECT_TRUE(failsMentioning(root_, {"imu0/data.csv:5:", "not a number"}));
}

TEST_F(EurocBadInput, ImuWithTooFewColumns) {
  replaceLine(mav0() / "imu0" / "data.csv", 3, "999955000000,0.1,0.2");
  EXPECT_TRUE(failsMentioning(root_, {"imu0/data.csv:3:", "expected 7 fields"}));
}

// A NaN or inf reading is a sensor fault the estimator drops and counts (test_imu_faults.cpp):
// the reader passes it on instead of refusing the whole dataset; text that is no number is
// still an error (MalformedImuLine).
TEST_F(EurocBadInput, NanAndInfImuReadingsArePassedOn) {
  auto sampleAt = [](const EurocDataset& d, TimestampNs t) {
    for (const ImuSample& s : d.imu())
      if (s.t == t) return s;
    ADD_FAILURE() << "no IMU sample at " << t;
    return ImuSample{};
  };
  replaceLine(mav0() / "imu0" / "data.csv", 4, "999960000000,nan,0.2,0.3,0.1,0.2,9.8");
  EXPECT_TRUE(std::isnan(sampleAt(EurocDataset(root_), 999960000000).gyro.x()));
  SetUp();
  replaceLine(mav0() / "imu0" / "data.csv", 4, "999960000000,0.1,0.2,0.3,inf,0.2,9.8");
  EXPECT_TRUE(std::isinf(sampleAt(EurocDataset(root_), 999960000000).accel.x()));
}

TEST_F(EurocBadInput, NonMonotonicAndDuplicateImuStamps) {
  replaceLine(mav0() / "imu0" / "data.csv", 4, "1,0.1,0.2,0.3,0.1,0.2,9.8");
  EXPECT_TRUE(failsMentioning(root_, {"imu0/data.csv:4:", "earlier"}));
  SetUp();
  const std::string line2 = "999950000000,0.01,0.02,0.03,0.1,0.2,9.81";
  replaceLine(mav0() / "imu0" / "data.csv", 3, line2);
  EXPECT_TRUE(failsMentioning(root_, {"imu0/data.csv:3:", "duplicate"}));
}

TEST_F(EurocBadInput, DuplicateFrameStamp) {
  const std::string first = "1000000000000,1000000000000.png";
  replaceLine(mav0() / "cam0" / "data.csv", 3, first);
  EXPECT_TRUE(failsMentioning(root_, {"cam0/data.csv:3:", "duplicate"}));
}

TEST_F(EurocBadInput, MissingImageIsSkipped) {
  fs::remove(mav0() / "cam0" / "data" / "1000050000000.png");
  const EurocDataset dataset(root_);
  EXPECT_EQ(dataset.frames().size(), 3u);
}

TEST_F(EurocBadInput, UndecodableAndWrongSizeImages) {
  test::writeText(mav0() / "cam0" / "data" / "1000050000000.png", "this is not a png");
  EXPECT_TRUE(failsMentioning(root_, {"1000050000000.png", "cannot decode"}));
  SetUp();
  cv::imwrite((mav0() / "cam0" / "data" / "1000100000000.png").string(), cv::Mat(5, 5, CV_8UC1, cv::Scalar(0)));
  EXPECT_TRUE(failsMentioning(root_, {"1000100000000.png", "5x5", "16x12"}));
}

// Every occurrence of `from` in `text` replaced by `to` (plain text, not a pattern).
std::string replaced(std::string text, const std::string& from, const std::string& to) {
  for (std::size_t at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size()))
    text.replace(at, from.size(), to);
  return text;
}

TEST_F(EurocBadInput, BadCalibrationNamesTheKey) {
  const fs::path yaml = mav0() / "cam0" / "sensor.yaml";
  std::string text = test::readText(yaml);
  test::writeText(yaml, replaced(text, "camera_model: pinhole", "camera_model: fisheye9"));
  EXPECT_TRUE(failsMentioning(root_, {"sensor.yaml", "camera_model", "fisheye9"}));
  test::writeText(yaml,
                  replaced(text, "intrinsics: [10.0, 10.0, 8.0, 6.0]", "intrinsics: [1, 2]"));
  EXPECT_TRUE(failsMentioning(root_, {"sensor.yaml", "intrinsics", "expected 4"}));
  test::writeText(yaml, replaced(text, "rows: 4", "rows: 3"));
  EXPECT_TRUE(failsMentioning(root_, {"sensor.yaml", "T_BS"}));
  test::writeText(yaml, replaced(text, "rate_hz: 20\n", ""));
  EXPECT_TRUE(failsMentioning(root_, {"sensor.yaml", "rate_hz", "missing"}));
}

// Values no real sensor has are refused with the key and the bound, not run on: each of these
// was accepted before (resolution 1e30 became -2147483648 px, distortion 1e6 ran at 1900x the
// ATE).
TEST_F(EurocBadInput, ImplausibleCalibrationNamesTheKeyAndTheBound) {
  const fs::path cam = mav0() / "cam0" / "sensor.yaml";
  const fs::path imu = mav0() / "imu0" / "sensor.yaml";
  const std::string cam_text = test::readText(cam);
  const std::string imu_text = test::readText(imu);
  struct Case {
    fs::path file;
    std::string pattern;
    std::string replacement;
    std::vector<std::string> needles;
  };
  const std::vector<Case> cases = {
      {cam, "resolution: [16, 12]", "resolution: [1e30, 12]", {"'resolution'", "16384", "1e+30"}},
      {cam, "resolution: [16, 12]", "resolution: [16, -12]", {"'resolution'", "[1, 16384]"}},
      {cam, "rate_hz: 20", "rate_hz: 1e9", {"'rate_hz'", "[1, 1000] Hz"}},
      {cam,
       "intrinsics: [10.0, 10.0, 8.0, 6.0]",
       "intrinsics: [1e9, 10.0, 8.0, 6.0]",
       {"'intrinsics'", "fx", "1600"}},
      {cam,
       "intrinsics: [10.0, 10.0, 8.0, 6.0]",
       "intrinsics: [10.0, 0.01, 8.0, 6.0]",
       {"'intrinsics'", "fy", "0.16"}},
      {cam,
       "intrinsics: [10.0, 10.0, 8.0, 6.0]",
       "intrinsics: [10.0, 10.0, 80.0, 6.0]",
       {"'intrinsics'", "cx", "[0, 16]"}},
      {cam, "intrinsics: [10.0, 10.0, 8.0, 6.0]", "intrinsics: [10.0, 10.0, 8.0, -6.0]", {"'intrinsics'", "cy"}},
      {cam,
       "distortion_coefficients: [0.01, -0.01, 0.0, 0.0]",
       "distortion_coefficients: [1e6, -1e6, 0, 0]",
       {"'distortion_coefficients'", "k1", "[-10, 10]"}},
      {cam,
       "distortion_coefficients: [0.01, -0.01, 0.0, 0.0]",
       "distortion_coefficients: [0, 0, 0.5, 0]",
       {"'distortion_coefficients'", "p1", "[-0.1, 0.1]"}},
      // Legal magnitudes, but r (1 - r^2) peaks at r = 0.58 (distorted radius 0.38): the image corner
      // (radius 1 of the focal length) has no ray.
      {cam,
       "distortion_coefficients: [0.01, -0.01, 0.0, 0.0]",
       "distortion_coefficients: [-1, 0, 0, 0]",
       {"'distortion_coefficients'", "cannot be inverted over the image"}},
      {imu, "rate_hz: 200", "rate_hz: 1e6", {"imu0/sensor.yaml", "'rate_hz'", "10000"}},
      {imu, "rate_hz: 200", "rate_hz: 0.5", {"imu0/sensor.yaml", "'rate_hz'", "[1, 10000]"}},
      {imu,
       "gyroscope_noise_density: 1.6968e-04",
       "gyroscope_noise_density: 1e3",
       {"'gyroscope_noise_density'", "at most 1"}},
      {imu, "accelerometer_random_walk: 3.0000e-3", "accelerometer_random_walk: .nan", {"'accelerometer_random_walk'"}},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.replacement);
    const std::string original = c.file == cam ? cam_text : imu_text;
    const std::string broken = replaced(original, c.pattern, c.replacement);
    ASSERT_NE(broken, original) << "pattern not found: " << c.pattern;
    test::writeText(c.file, broken);
    EXPECT_TRUE(failsMentioning(root_, c.needles));
    test::writeText(c.file, original);
  }
  // The original files are fine.
  EXPECT_NO_THROW(EurocDataset{root_});
}

TEST_F(EurocBadInput, RealCalibrationsPassTheBounds) {
  for (const char* relative : {"data/real/kimera_micro_euroc_V1_01/mav0/cam0/sensor.yaml",
                               "data/real/kimera_micro_euroc_V1_01/mav0/cam1/sensor.yaml",
                               "data/real/euroc_MH05_clip_10s/mav0/cam0/sensor.yaml"}) {
    const auto file = test::sharedPath(relative);
    if (!file) GTEST_SKIP() << "../shared/" << relative << " is absent";
    EXPECT_NO_THROW(readCameraSensorYaml(*file)) << relative;
  }
  const auto imu = test::sharedPath("data/real/kimera_micro_euroc_V1_01/mav0/imu0/sensor.yaml");
  if (!imu) GTEST_SKIP() << "../shared/data/real/kimera_micro_euroc_V1_01 is absent";
  EXPECT_NO_THROW(readImuSensorYaml(*imu));
}

// Truncated, garbled and empty versions of every CSV and YAML file: each must give an error
// or a valid dataset, never a crash (the test binary would die) or an uncaught exception type.
TEST_F(EurocBadInput, TruncatedGarbledAndEmptyFilesNeverCrash) {
  const std::vector<fs::path> files = {
      "cam0/data.csv",    "cam1/data.csv",    "imu0/data.csv",   "state_groundtruth_estimate0/data.csv",
      "cam0/sensor.yaml", "cam1/sensor.yaml", "imu0/sensor.yaml"};
  std::mt19937 rng(1234);
  int errors = 0;
  int opened = 0;
  for (const auto& relative : files) {
    const std::string original = test::readText(mav0() / relative);
    std::vector<std::string> variants = {"", "\n", std::string(1, '\0'), "\xff\xfe\x00garbage\x01\x02"};
    for (std::size_t cut : {std::size_t{1}, original.size() / 3, original.size() / 2, original.size() - 1})
      variants.push_back(original.substr(0, cut));
    for (int k = 0; k < 12; ++k) {
      std::string garbled = original;
      for (int j = 0; j < 6; ++j)
        garbled[std::uniform_int_distribution<std::size_t>(0, garbled.size() - 1)(rng)] =
            static_cast<char>(std::uniform_int_distribution<int>(0, 255)(rng));
      variants.push_back(garbled);
    }
    for (const auto& variant : variants) {
      test::writeText(mav0() / relative, variant);
      try {
        const EurocDataset dataset(root_);
        ++opened;
        EXPECT_FALSE(dataset.frames().empty());
        EXPECT_FALSE(dataset.imu().empty());
      } catch (const InputError& e) {
        ++errors;
        EXPECT_NE(std::string(e.what()).find(relative.filename().string()), std::string::npos) << e.what();
      } catch (const ConfigError& e) {
        ++errors;
        EXPECT_NE(std::string(e.what()).find("sensor.yaml"), std::string::npos) << e.what();
      }
    }
    test::writeText(mav0() / relative, original);
  }
  EXPECT_GT(errors, 50);
}

}  // namespace
}  // namespace supervins
