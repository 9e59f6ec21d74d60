#include <gtest/gtest.h>

#include "supervins/common/error.h"
#include "supervins/config/vins_camera_calib.h"
#include "support/test_support.h"

namespace supervins {
namespace {

using test::scratchDir;
using test::writeText;

// The message names the file and the key; that is what lets a user fix it.
template <typename F>
::testing::AssertionResult configErrorNames(F&& f, const std::string& key) {
  try {
    f();
  } catch (const ConfigError& e) {
    if (std::string(e.what()).find("'" + key + "'") == std::string::npos)
      return ::testing::AssertionFailure() << "the message does not name '" << key << "': " << e.what();
    return ::testing::AssertionSuccess();
  }
  return ::testing::AssertionFailure() << "expected a ConfigError naming '" << key << "'";
}

TEST(VinsCameraCalib, PinholeReadsIntrinsicsAndRadtan) {
  const auto dir = scratchDir("calib_pinhole");
  writeText(dir / "cam.yaml", R"(%YAML:1.0
---
model_type: PINHOLE
camera_name: camera
image_width: 752
image_height: 480
distortion_parameters:
   k1: -2.917e-01
   k2: 8.228e-02
   p1: 5.333e-05
   p2: -1.578e-04
projection_parameters:
   fx: 4.616e+02
   fy: 4.603e+02
   cx: 3.630e+02
   cy: 2.481e+02
)");
  const CameraCalibration c = readVinsCameraCalib(dir / "cam.yaml");
  EXPECT_EQ(c.camera_model, "pinhole");
  EXPECT_EQ(c.distortion_model, "radial-tangential");
  EXPECT_EQ(c.width, 752);
  EXPECT_EQ(c.height, 480);
  EXPECT_EQ(c.intrinsics, Eigen::Vector4d(461.6, 460.3, 363.0, 248.1));
  EXPECT_EQ(c.distortion, (std::vector<double>{-0.2917, 0.08228, 5.333e-05, -1.578e-04}));
}

TEST(VinsCameraCalib, KannalaBrandtMapsToEquidistant) {
  const auto dir = scratchDir("calib_kb");
  writeText(dir / "cam.yaml", R"(%YAML:1.0
---
model_type: KANNALA_BRANDT
camera_name: camera
image_width: 848
image_height: 800
projection_parameters:
   k2: -0.0018
   k3: 0.0359
   k4: 0.0341
   k5: 0.0052
   mu: 285.09
   mv: 285.19
   u0: 426.08
   v0: 401.72
)");
  const CameraCalibration c = readVinsCameraCalib(dir / "cam.yaml");
  EXPECT_EQ(c.distortion_model, "equidistant");
  // camodocal's k2..k5 multiply theta^3..theta^9: Kalibr's k1..k4.
  EXPECT_EQ(c.distortion, (std::vector<double>{-0.0018, 0.0359, 0.0341, 0.0052}));
  EXPECT_EQ(c.intrinsics, Eigen::Vector4d(285.09, 285.19, 426.08, 401.72));
  EXPECT_EQ(c.width, 848);
}

TEST(VinsCameraCalib, ImplausibleKannalaBrandtValuesNameTheKey) {
  const auto dir = scratchDir("calib_kb_bounds");
  const auto kb = [](const std::string& k2, const std::string& k3, const std::string& mu) {
    return "model_type: KANNALA_BRANDT\nimage_width: 848\nimage_height: 800\nprojection_parameters:\n   k2: " + k2 +
           "\n   k3: " + k3 + "\n   k4: 0.0341\n   k5: 0.0052\n   mu: " + mu +
           "\n   mv: 285.19\n   u0: 426.08\n   v0: 401.72\n";
  };
  writeText(dir / "good.yaml", kb("-0.0018", "0.0359", "285.09"));
  EXPECT_NO_THROW(readVinsCameraCalib(dir / "good.yaml"));
  writeText(dir / "big_k3.yaml", kb("-0.0018", "1e6", "285.09"));
  EXPECT_TRUE(configErrorNames([&] { readVinsCameraCalib(dir / "big_k3.yaml"); }, "projection_parameters.k3"));
  writeText(dir / "big_mu.yaml", kb("-0.0018", "0.0359", "1e9"));
  EXPECT_TRUE(configErrorNames([&] { readVinsCameraCalib(dir / "big_mu.yaml"); }, "projection_parameters.mu"));
  // theta (1 - theta^2 + ...) peaks at ~35 deg (distorted radius ~0.4), far inside the image's
  // edges (distorted radius 1.41 at mv 285): the model folds over inside the image.
  writeText(dir / "fold.yaml", kb("-1", "0.0359", "285.09"));
  EXPECT_TRUE(configErrorNames([&] { readVinsCameraCalib(dir / "fold.yaml"); }, "projection_parameters"));
}

TEST(VinsCameraCalib, UnknownModelMissingAndBadValuesNameTheKey) {
  const auto dir = scratchDir("calib_bad");
  writeText(dir / "mei.yaml", "%YAML:1.0\nmodel_type: MEI\nimage_width: 752\nimage_height: 480\n");
  EXPECT_TRUE(configErrorNames([&] { readVinsCameraCalib(dir / "mei.yaml"); }, "model_type"));

  writeText(dir / "no_fx.yaml", R"(model_type: PINHOLE
image_width: 752
image_height: 480
distortion_parameters: {k1: 0, k2: 0, p1: 0, p2: 0}
projection_parameters: {fy: 400, cx: 300, cy: 200}
)");
  EXPECT_TRUE(configErrorNames([&] { readVinsCameraCalib(dir / "no_fx.yaml"); }, "projection_parameters.fx"));

  writeText(dir / "bad_k1.yaml", R"(model_type: PINHOLE
image_width: 752
image_height: 480
distortion_parameters: {k1: abc, k2: 0, p1: 0, p2: 0}
projection_parameters: {fx: 400, fy: 400, cx: 300, cy: 200}
)");
  EXPECT_TRUE(configErrorNames([&] { readVinsCameraCalib(dir / "bad_k1.yaml"); }, "distortion_parameters.k1"));

  writeText(dir / "no_distortion.yaml", R"(model_type: PINHOLE
image_width: 752
image_height: 480
projection_parameters: {fx: 400, fy: 400, cx: 300, cy: 200}
)");
  EXPECT_TRUE(configErrorNames([&] { readVinsCameraCalib(dir / "no_distortion.yaml"); }, "distortion_parameters"));

  writeText(dir / "zero_width.yaml", R"(model_type: PINHOLE
image_width: 0
image_height: 480
distortion_parameters: {k1: 0, k2: 0, p1: 0, p2: 0}
projection_parameters: {fx: 400, fy: 400, cx: 300, cy: 200}
)");
  EXPECT_TRUE(configErrorNames([&] { readVinsCameraCalib(dir / "zero_width.yaml"); }, "image_width"));

  writeText(dir / "negative_f.yaml", R"(model_type: PINHOLE
image_width: 752
image_height: 480
distortion_parameters: {k1: 0, k2: 0, p1: 0, p2: 0}
projection_parameters: {fx: -400, fy: 400, cx: 300, cy: 200}
)");
  EXPECT_TRUE(configErrorNames([&] { readVinsCameraCalib(dir / "negative_f.yaml"); }, "projection_parameters"));
}

}  // namespace
}  // namespace supervins
