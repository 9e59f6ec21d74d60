#pragma once
// Ray casting of the box scene through precomputed camera rays. One call renders all the
// sub-frames of one exposure and returns their mean, so motion blur is the true integral of
// the image over the motion (sampled), and each sub-frame can shift its rays by a sub-pixel
// offset, which box-filters the pixel area (anti-aliased edges).
//
// Per tile of 16 x 16 pixels and per sub-frame, boxes whose bounding sphere misses the tile's
// cone are culled; the rest are intersected with slab tests in loops over the tile's pixels that
// the compiler vectorises; the nearest hit is then shaded with a trilinear, footprint-filtered
// texture lookup. Tiles run in parallel; the result does not depend on the thread count.

#include <array>
#include <span>
#include <vector>

#include <Eigen/Geometry>

#include "supervins/sim/camera_rays.h"
#include "supervins/sim/lightmap.h"
#include "supervins/sim/scene.h"
#include "supervins/sim/texture_library.h"

namespace supervins::sim {

struct RenderSample {
  Eigen::Isometry3d T_world_camera = Eigen::Isometry3d::Identity();
  /// Sub-pixel jitter of this sample: each pixel's rays move by frac(pixel phase + this) - 0.5
  /// pixels in u and v (CameraRays::jitter_phase_*). Per-pixel phases keep the jitter of a
  /// pixel's few samples from correlating with their times the same way in every pixel.
  Eigen::Vector2f jitter_phase = Eigen::Vector2f::Zero();
};

struct RendererOptions {
  /// Mip filtering uses the footprint's long axis (no aliasing at grazing angles) but at most
  /// this many times the short axis, so that floors seen at a grazing angle keep some detail.
  float max_anisotropy = 4.0f;
  int threads = 2;
};

class Renderer {
 public:
  /// `lightmaps` (may be null: no lamps) must outlive the renderer; the caller combines it
  /// for each frame's lamp levels before render().
  Renderer(const Scene& scene, const TextureLibrary& textures, RendererOptions options = {},
           const SceneLightmaps* lightmaps = nullptr);

  /// This frame's light: the ambient level (multiplies the scene's fixed shading) and each
  /// lamp's level (its emission and specular highlights; its diffuse light is in the combined
  /// lightmap). Defaults: ambient 1, lamps at 1.
  void setLightLevels(double ambient, std::span<const double> lamp_levels);
  /// True when lamps, specular or emitting surfaces or an ambient level other than 1 are in
  /// play; otherwise shading is the scene's fixed per-face brightness, as it always was.
  bool usesLighting() const { return lighting_; }

  /// Mean radiance over `samples` for every pixel, row-major into `radiance` (resized to
  /// width x height; reuse it across calls to avoid fresh allocations). Without `jitter` every
  /// ray goes through its pixel centre. Not reentrant: the renderer keeps per-call scratch.
  void render(const CameraRays& rays, std::span<const RenderSample> samples, std::vector<float>& radiance,
              bool jitter = false);
  /// Rolling shutter: `samples` holds `bands` consecutive groups of equally many samples, one
  /// group per band of CameraRays::kTileSize image rows (top to bottom), each at its rows' own
  /// exposure times. bands = 1 is render().
  void render(const CameraRays& rays, std::span<const RenderSample> samples, std::size_t bands,
              std::vector<float>& radiance, bool jitter);

  /// Depth along the camera's z axis [m] of the nearest surface at every pixel centre (no
  /// jitter), seen from `T_world_camera`, row-major into `depth`; 0 where a ray meets nothing
  /// (only possible outside a room). The ground truth for correspondences between frames.
  void depth(const CameraRays& rays, const Eigen::Isometry3d& T_world_camera, std::vector<float>& depth);

 private:
  struct MaterialView {
    const MipmappedTexture* texture;
    float repeats_per_metre;
    float texels_per_metre;
    float u_offset, v_offset;
    float brightness;
    bool swap_uv;
    float reflectance, specular, shininess, emission;
    std::int32_t lamp;
  };
  /// One box as seen from one sub-frame's camera pose.
  struct BoxView {
    float R[9];          ///< box-from-camera rotation, row-major
    float o[3];          ///< camera centre in the box frame
    float lo[3], hi[3];  ///< -h - o and h - o: slab offsets relative to the camera
    float h[3];
    float inv_h[3];
    Eigen::Vector3f centre_direction;  ///< unit direction to the box centre, camera frame
    float cos_b, sin_b;                ///< half-angle of the bounding sphere as seen from the camera
    bool contains_camera;
    bool interior;
    std::uint32_t box;
  };
  /// Nearest box hit by each of the tile's `n` rays (x, y, 1) of one camera pose's `view`:
  /// ray parameter in best_t (infinity where none) and box index in best_box (-1 where none).
  void nearestHits(const RayTile& tile, const BoxView* view, int n, const float* rx, const float* ry, float* best_t,
                   std::int32_t* best_box) const;
  void prepareViews(std::span<const RenderSample> samples, std::vector<BoxView>& views) const;
  /// The shading of one hit with lamps, specular and emission (usesLighting()).
  float shadeLit(const MaterialView& m, const BoxView& v, int axis, int face, const float* p, const float* d,
                 float texture) const;
  void renderTile(const CameraRays& rays, const RayTile& tile, std::span<const RenderSample> samples,
                  const BoxView* views, bool jitter, float footprint_scale, float* radiance) const;

  const Scene& scene_;
  RendererOptions options_;
  const SceneLightmaps* lightmaps_ = nullptr;
  bool lighting_ = false;
  float ambient_level_ = 1.0f;
  std::vector<float> lamp_levels_;
  std::vector<float> box_light_;         ///< per box: the directional light in the box frame (3 floats)
  std::vector<float> box_lamps_;         ///< per box and lamp: the lamp's position in the box frame (3 floats)
  std::vector<MaterialView> materials_;  ///< 6 per box, face-major
  std::vector<BoxView> views_;           // scratch, reused across calls
};

}  // namespace supervins::sim
