// Rendering geometry: a known 3D point is drawn where the camera model projects it (with
// EuRoC's strong radial distortion), the vectorised renderer agrees with the scalar ray cast,
// textures are filtered, and scenes keep the flight in free space.

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "supervins/camera/pinhole_radtan.h"
#include "supervins/sim/camera_rays.h"
#include "supervins/sim/procedural_path.h"
#include "supervins/sim/renderer.h"
#include "supervins/sim/scene_builder.h"
#include "supervins/sim/sim_config.h"

namespace supervins::sim {
namespace {

camera::PinholeRadtan eurocCamera() {
  const CameraCalibration c = RigConfig::eurocCam0();
  return camera::PinholeRadtan(c.width, c.height, c.intrinsics,
                               {c.distortion[0], c.distortion[1], c.distortion[2], c.distortion[3]});
}

cv::Mat constantTexture(int size, float value) {
  return cv::Mat(size, size, CV_32F, cv::Scalar(value));
}

/// A dark Gaussian spot (std `sigma` texels) in the middle of a bright square.
cv::Mat spotTexture(int size, double sigma) {
  cv::Mat t(size, size, CV_32F);
  const double c = 0.5 * size;
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      const double r2 = (x + 0.5 - c) * (x + 0.5 - c) + (y + 0.5 - c) * (y + 0.5 - c);
      t.at<float>(y, x) = static_cast<float>(0.9 - 0.8 * std::exp(-0.5 * r2 / (sigma * sigma)));
    }
  return t;
}

SceneBox room(std::uint32_t texture) {
  SceneBox box;
  box.interior = true;
  box.half_extent = Eigen::Vector3d(6.0, 6.0, 3.0);
  for (auto& f : box.faces) {
    f.texture = texture;
    f.metres_per_repeat = 1.0f;
  }
  return box;
}

TEST(Rendering, KnownPointIsDrawnWhereTheDistortedModelProjectsIt) {
  const camera::PinholeRadtan model = eurocCamera();
  const CameraRays rays(model);
  TextureLibrary textures;
  const auto plain =
      static_cast<std::uint32_t>(textures.add(constantTexture(64, 0.9f), "plain", TextureKind::kProcedural));
  const auto spot = static_cast<std::uint32_t>(textures.add(spotTexture(256, 6.0), "spot", TextureKind::kProcedural));

  Eigen::Isometry3d T_wc = Eigen::Isometry3d::Identity();
  T_wc.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d(0.2, 1.0, 0.1).normalized()).toRotationMatrix();
  T_wc.translation() = Eigen::Vector3d(0.3, -0.2, 0.1);

  // Centre, edges and corners: the corners are where radtan moves pixels by ~100 px.
  const std::vector<Eigen::Vector2d> targets = {{367.0, 248.0}, {60.0, 45.0},  {700.0, 40.0}, {40.0, 440.0},
                                                {712.0, 445.0}, {376.0, 30.0}, {20.0, 250.0}, {600.3, 300.7}};
  for (const Eigen::Vector2d& target : targets) {
    // A card facing the camera, 2.5 m away along the target pixel's ray; its spot centre is
    // the point X.
    const Eigen::Vector3d ray_world = T_wc.linear() * model.unproject(target);
    const Eigen::Vector3d X = T_wc.translation() + 2.5 * ray_world;
    Scene scene;
    scene.boxes.push_back(room(plain));
    SceneBox card;
    card.half_extent = Eigen::Vector3d(0.01, 0.2, 0.2);
    const Eigen::Vector3d n = ray_world.normalized();
    const Eigen::Vector3d a = n.cross(Eigen::Vector3d::UnitZ()).normalized();
    card.R_world_box.col(0) = n;
    card.R_world_box.col(1) = a;
    card.R_world_box.col(2) = n.cross(a);
    card.center = X + 0.01 * n;  // the -x face, towards the camera, passes through X
    for (auto& f : card.faces) {
      f.texture = spot;
      f.metres_per_repeat = 0.4f;  // one repeat over the 0.4 m face: the spot is at its centre
    }
    scene.boxes.push_back(card);

    Renderer renderer(scene, textures, RendererOptions{4.0f, 2});
    std::vector<float> radiance;
    const RenderSample sample{T_wc, Eigen::Vector2f::Zero()};
    renderer.render(rays, std::span<const RenderSample>(&sample, 1), radiance);

    Eigen::Vector2d expected;
    ASSERT_TRUE(model.project(T_wc.inverse() * X, expected, nullptr));
    // Darkness-weighted centroid, re-centred twice, over a window of +-12 px (the spot's std is
    // 6 texels = 9.4 mm, about 2 px at 2.5 m: the window holds > 5 std).
    Eigen::Vector2d centre = expected.array().round();
    for (int iteration = 0; iteration < 3; ++iteration) {
      double sw = 0.0;
      Eigen::Vector2d sum = Eigen::Vector2d::Zero();
      for (int v = static_cast<int>(centre.y()) - 12; v <= static_cast<int>(centre.y()) + 12; ++v)
        for (int u = static_cast<int>(centre.x()) - 12; u <= static_cast<int>(centre.x()) + 12; ++u) {
          if (u < 0 || v < 0 || u >= model.width() || v >= model.height()) continue;
          const double w = std::max(0.0, 0.9 - radiance[static_cast<std::size_t>(v * model.width() + u)]);
          sw += w;
          sum += w * Eigen::Vector2d(u, v);
        }
      ASSERT_GT(sw, 1.0) << "no spot near " << expected.transpose();
      centre = sum / sw;
    }
    EXPECT_LT((centre - expected).norm(), 0.5) << "target " << target.transpose() << ": drawn at " << centre.transpose()
                                               << ", projects to " << expected.transpose();
  }
}

TEST(Rendering, VectorisedRendererAgreesWithScalarRayCast) {
  const Trajectory path = proceduralTrajectory(20.0, 0);
  std::vector<Eigen::Vector3d> points;
  for (const auto& p : path) points.push_back(p.p);
  const TextureLibrary textures = TextureLibrary::procedural(4, 64, 3);
  SceneConfig config;
  const Scene scene = buildScene(config, points, textures, 7);
  ASSERT_GT(scene.boxes.size(), 10u);

  // Flat textures per box make the radiance identify the face that was hit.
  TextureLibrary flat;
  Scene coded = scene;
  for (std::size_t b = 0; b < coded.boxes.size(); ++b)
    for (std::size_t f = 0; f < 6; ++f) {
      const float code = static_cast<float>(b * 6 + f + 1) / static_cast<float>(coded.boxes.size() * 6 + 1);
      coded.boxes[b].faces[f].texture =
          static_cast<std::uint32_t>(flat.add(constantTexture(16, code), "code", TextureKind::kProcedural));
      coded.boxes[b].faces[f].brightness = 1.0f;
    }
  const camera::PinholeRadtan model = eurocCamera();
  const CameraRays rays(model);
  Renderer renderer(coded, flat, RendererOptions{4.0f, 2});
  const Eigen::Isometry3d T_wb = path[800].isometry();
  const Eigen::Isometry3d T_wc = T_wb * RigConfig::eurocCam0().T_B_S;
  std::vector<float> radiance;
  const RenderSample sample{T_wc, Eigen::Vector2f::Zero()};
  renderer.render(rays, std::span<const RenderSample>(&sample, 1), radiance);

  int checked = 0, agree = 0;
  for (int v = 3; v < model.height(); v += 17) {
    for (int u = 5; u < model.width(); u += 19) {
      const Eigen::Vector3d ray = T_wc.linear() * model.unproject(Eigen::Vector2d(u, v));
      const auto hit = scene.intersect(T_wc.translation(), ray);
      ASSERT_TRUE(hit.has_value()) << "inside the room every ray hits something";
      const float code = static_cast<float>(hit->box * 6 + static_cast<std::size_t>(hit->face) + 1) /
                         static_cast<float>(coded.boxes.size() * 6 + 1);
      ++checked;
      agree += std::abs(radiance[static_cast<std::size_t>(v * model.width() + u)] - code) < 1e-5f ? 1 : 0;
    }
  }
  // Float and double casts may pick different faces exactly on an edge; nothing else differs.
  EXPECT_GE(agree, checked - 2) << agree << " of " << checked;
}

TEST(Rendering, DepthIsTheScalarRayCastsHitAlongTheOpticalAxis) {
  const Trajectory path = proceduralTrajectory(20.0, 0);
  std::vector<Eigen::Vector3d> points;
  for (const auto& p : path) points.push_back(p.p);
  const TextureLibrary textures = TextureLibrary::procedural(4, 64, 3);
  const Scene scene = buildScene(SceneConfig{}, points, textures, 7);
  const camera::PinholeRadtan model = eurocCamera();
  const CameraRays rays(model);
  Renderer renderer(scene, textures, RendererOptions{4.0f, 2});
  std::vector<float> depth;
  for (const std::size_t k : {200u, 800u, 1500u}) {
    const Eigen::Isometry3d T_wc = path[k].isometry() * RigConfig::eurocCam0().T_B_S;
    renderer.depth(rays, T_wc, depth);
    ASSERT_EQ(depth.size(), static_cast<std::size_t>(model.width() * model.height()));
    int checked = 0, agree = 0;
    for (int v = 2; v < model.height(); v += 13) {
      for (int u = 3; u < model.width(); u += 17) {
        const Eigen::Vector3d ray_camera = model.unproject(Eigen::Vector2d(u, v)).normalized();
        const auto hit = scene.intersect(T_wc.translation(), T_wc.linear() * ray_camera);
        ASSERT_TRUE(hit.has_value()) << "inside the room every ray hits something";
        const double expected = hit->distance * ray_camera.z();
        const double got = depth[static_cast<std::size_t>(v * model.width() + u)];
        ++checked;
        // Float slab tests on rays of unit z against the double ray cast: a few 1e-6 relative.
        agree += std::abs(got - expected) < 1e-4 * expected + 1e-5 ? 1 : 0;
      }
    }
    // Exactly on an edge the float and double casts may pick different boxes; nothing else differs.
    EXPECT_GE(agree, checked - 2) << "pose " << k << ": " << agree << " of " << checked;
  }
}

TEST(Rendering, MipLevelsAreAreaAveragesAndMirroringIsSeamless) {
  cv::Mat base(64, 64, CV_32F);
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) base.at<float>(y, x) = static_cast<float>((x * 7 + y * 13) % 17) / 17.0f;
  const MipmappedTexture t(base);
  ASSERT_EQ(t.levels(), 7);
  EXPECT_NEAR(t.mean(), cv::mean(base)[0], 1e-6);
  EXPECT_NEAR(t.texel(1, 3, 5),
              0.25f * (base.at<float>(10, 6) + base.at<float>(10, 7) + base.at<float>(11, 6) + base.at<float>(11, 7)),
              1e-6);
  // At a texel centre, level 0 returns the texel; the coarsest level returns the mean anywhere.
  EXPECT_NEAR(t.sample((5 + 0.5f) / 64.0f, (9 + 0.5f) / 64.0f, 0.0f), base.at<float>(9, 5), 1e-6);
  EXPECT_NEAR(t.sample(0.37f, -3.2f, 20.0f), t.mean(), 1e-6);
  // Mirrored repeat: u and 2 - u, -u sample the same.
  for (float u : {0.1f, 0.33f, 0.71f}) {
    EXPECT_NEAR(t.sample(u, 0.4f, 0.5f), t.sample(2.0f - u, 0.4f, 0.5f), 1e-5);
    EXPECT_NEAR(t.sample(u, 0.4f, 0.5f), t.sample(-u, 0.4f, 0.5f), 1e-5);
  }
  // Continuous across the mirror seam at u = 1.
  EXPECT_NEAR(t.sample(1.0f - 1e-4f, 0.4f, 0.0f), t.sample(1.0f + 1e-4f, 0.4f, 0.0f), 1e-3);
}

TEST(Rendering, DistantTexturesAreFilteredNotAliased) {
  // A one-texel checkerboard seen from far away: point sampling would return 0.1 or 0.9 at
  // random; filtering returns the mean 0.5 everywhere.
  cv::Mat checker(256, 256, CV_32F);
  for (int y = 0; y < 256; ++y)
    for (int x = 0; x < 256; ++x) checker.at<float>(y, x) = ((x + y) % 2 == 0) ? 0.1f : 0.9f;
  TextureLibrary textures;
  textures.add(checker, "checker", TextureKind::kProcedural);
  Scene scene;
  scene.boxes.push_back(room(0));
  for (auto& f : scene.boxes[0].faces) f.metres_per_repeat = 0.5f;  // 2 mm texels, 6 m away
  const camera::PinholeRadtan model = eurocCamera();
  const CameraRays rays(model);
  Renderer renderer(scene, textures, RendererOptions{4.0f, 2});
  Eigen::Isometry3d T_wc = Eigen::Isometry3d::Identity();
  T_wc.linear() = Eigen::AngleAxisd(-0.5 * std::numbers::pi, Eigen::Vector3d::UnitX()).toRotationMatrix();
  std::vector<float> radiance;
  const RenderSample sample{T_wc, Eigen::Vector2f::Zero()};
  renderer.render(rays, std::span<const RenderSample>(&sample, 1), radiance);
  double worst = 0.0;
  for (float r : radiance) worst = std::max(worst, std::abs(static_cast<double>(r) - 0.5));
  // A pixel covers > 6 texels here; the residual of a filtered checkerboard is < 0.05.
  EXPECT_LT(worst, 0.05);
}

TEST(Rendering, ScenesKeepTheFlightInFreeSpaceAndSurroundIt) {
  const Trajectory path = proceduralTrajectory(60.0, 0);
  std::vector<Eigen::Vector3d> points;
  for (std::size_t k = 0; k < path.size(); k += 10) points.push_back(path[k].p);
  const TextureLibrary textures = TextureLibrary::procedural(3, 32, 1);
  for (const SceneKind kind : {SceneKind::kViconRoom, SceneKind::kMachineHall}) {
    SceneConfig config;
    config.kind = kind;
    const Scene scene = buildScene(config, points, textures, 11);
    double worst = 1e9;
    for (const auto& p : path) worst = std::min(worst, scene.clearance(p.p));
    // Thinned to every 10th pose (5 cm apart at 1 m/s): the full path may come 2.5 cm closer.
    EXPECT_GT(worst, config.clearance_m - 0.03) << (kind == SceneKind::kViconRoom ? "vicon room" : "machine hall");
    const SceneBox& room_box = scene.boxes.front();
    ASSERT_TRUE(room_box.interior);
    const double min_side = kind == SceneKind::kViconRoom ? 8.0 : 20.0;
    EXPECT_GE(2.0 * room_box.half_extent.x(), min_side - 1e-9);
    EXPECT_GE(2.0 * room_box.half_extent.y(), min_side - 1e-9);
    EXPECT_GE(scene.boxes.size(), kind == SceneKind::kViconRoom ? 25u : 60u);
    // Surfaces at EuRoC-like depths: the median distance to the nearest surface along rays
    // from the path is between 1 and 6 m.
    std::vector<double> depths;
    for (std::size_t k = 0; k < path.size(); k += 500)
      for (int d = 0; d < 16; ++d) {
        const double a = d * std::numbers::pi / 8.0;
        const auto hit = scene.intersect(path[k].p, Eigen::Vector3d(std::cos(a), std::sin(a), -0.1));
        ASSERT_TRUE(hit);
        depths.push_back(hit->distance);
      }
    std::nth_element(depths.begin(), depths.begin() + static_cast<std::ptrdiff_t>(depths.size() / 2), depths.end());
    const double median = depths[depths.size() / 2];
    EXPECT_GT(median, 1.0);
    EXPECT_LT(median, 6.0);
  }
}

}  // namespace
}  // namespace supervins::sim
