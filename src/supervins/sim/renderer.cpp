#include "supervins/sim/renderer.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <fmt/format.h>

namespace supervins::sim {

namespace {

constexpr std::size_t kMaxBoxes = 1024;

constexpr int kMaxTilePixels = CameraRays::kTileSize * CameraRays::kTileSize;

/// log2 to within 0.005 (a quadratic on the mantissa): plenty for choosing a mip level, and
/// several times cheaper than std::log2 in the per-pixel loop.
inline float fastLog2(float x) {
  const auto bits = std::bit_cast<std::uint32_t>(x);
  const auto exponent = static_cast<float>(static_cast<int>(bits >> 23) - 128);  // the quadratic adds the 1
  const float m = std::bit_cast<float>((bits & 0x007FFFFFu) | 0x3F800000u);      // mantissa in [1, 2)
  return exponent + ((-0.34484843f * m + 2.02466578f) * m - 0.67487759f);
}

/// Slab test of every ray of a tile against one box seen from outside; keeps the nearest hit.
/// The box's numbers are copied to locals so that the compiler knows the stores to best_t
/// cannot change them, and vectorises the loop.
void intersectSolid(const float* R, const float* lo_in, const float* hi_in, std::int32_t id, int n,
                    const float* __restrict rx, const float* __restrict ry, float* __restrict best_t,
                    std::int32_t* __restrict best_box) {
  const float r0 = R[0], r1 = R[1], r2 = R[2], r3 = R[3], r4 = R[4], r5 = R[5], r6 = R[6], r7 = R[7], r8 = R[8];
  const float l0 = lo_in[0], l1 = lo_in[1], l2 = lo_in[2];
  const float h0 = hi_in[0], h1 = hi_in[1], h2 = hi_in[2];
  for (int i = 0; i < n; ++i) {
    const float d0 = r0 * rx[i] + r1 * ry[i] + r2;
    const float d1 = r3 * rx[i] + r4 * ry[i] + r5;
    const float d2 = r6 * rx[i] + r7 * ry[i] + r8;
    const float i0 = 1.0f / d0, i1 = 1.0f / d1, i2 = 1.0f / d2;
    const float a0 = l0 * i0, c0 = h0 * i0;
    const float a1 = l1 * i1, c1 = h1 * i1;
    const float a2 = l2 * i2, c2 = h2 * i2;
    const float t_near = std::max(std::max(std::min(a0, c0), std::min(a1, c1)), std::min(a2, c2));
    const float t_far = std::min(std::min(std::max(a0, c0), std::max(a1, c1)), std::max(a2, c2));
    const bool hit = (t_near <= t_far) & (t_near > 0.0f) & (t_near < best_t[i]);
    best_t[i] = hit ? t_near : best_t[i];
    best_box[i] = hit ? id : best_box[i];
  }
}

/// The room: the camera is inside, so every ray leaves it where its slabs close (t_far).
void intersectInterior(const float* R, const float* lo_in, const float* hi_in, std::int32_t id, int n,
                       const float* __restrict rx, const float* __restrict ry, float* __restrict best_t,
                       std::int32_t* __restrict best_box) {
  const float r0 = R[0], r1 = R[1], r2 = R[2], r3 = R[3], r4 = R[4], r5 = R[5], r6 = R[6], r7 = R[7], r8 = R[8];
  const float l0 = lo_in[0], l1 = lo_in[1], l2 = lo_in[2];
  const float h0 = hi_in[0], h1 = hi_in[1], h2 = hi_in[2];
  for (int i = 0; i < n; ++i) {
    const float d0 = r0 * rx[i] + r1 * ry[i] + r2;
    const float d1 = r3 * rx[i] + r4 * ry[i] + r5;
    const float d2 = r6 * rx[i] + r7 * ry[i] + r8;
    const float i0 = 1.0f / d0, i1 = 1.0f / d1, i2 = 1.0f / d2;
    const float t_far =
        std::min(std::min(std::max(l0 * i0, h0 * i0), std::max(l1 * i1, h1 * i1)), std::max(l2 * i2, h2 * i2));
    const bool hit = (t_far > 0.0f) & (t_far < best_t[i]);
    best_t[i] = hit ? t_far : best_t[i];
    best_box[i] = hit ? id : best_box[i];
  }
}

}  // namespace

Renderer::Renderer(const Scene& scene, const TextureLibrary& textures, RendererOptions options,
                   const SceneLightmaps* lightmaps)
    : scene_(scene), options_(options), lightmaps_(lightmaps) {
  if (lightmaps_ != nullptr && lightmaps_->empty()) lightmaps_ = nullptr;
  if (lightmaps_ != nullptr && lightmaps_->lampCount() != scene.lamps.size())
    throw std::invalid_argument("Renderer: the lightmaps were baked for another set of lamps");
  if (scene.boxes.empty()) throw std::invalid_argument("Renderer: empty scene");
  if (scene.boxes.size() > kMaxBoxes)
    throw std::invalid_argument(
        fmt::format("Renderer: at most {} boxes, the scene has {}", kMaxBoxes, scene.boxes.size()));
  materials_.reserve(6 * scene.boxes.size());
  for (std::size_t b = 0; b < scene.boxes.size(); ++b) {
    for (std::size_t f = 0; f < 6; ++f) {
      const SurfaceMaterial& m = scene.boxes[b].faces[f];
      if (m.texture >= textures.size())
        throw std::invalid_argument(
            fmt::format("Renderer: box {} face {} names texture {} of {}", b, f, m.texture, textures.size()));
      if (!(m.metres_per_repeat > 0.0f)) throw std::invalid_argument("Renderer: metres_per_repeat must be positive");
      const MipmappedTexture& texture = textures.texture(m.texture);
      if (m.lamp >= static_cast<std::int32_t>(scene.lamps.size()))
        throw std::invalid_argument(
            fmt::format("Renderer: box {} face {} names lamp {} of {}", b, f, m.lamp, scene.lamps.size()));
      materials_.push_back(MaterialView{
          &texture, 1.0f / m.metres_per_repeat, static_cast<float>(texture.size()) / m.metres_per_repeat, m.u_offset,
          m.v_offset, m.brightness, m.swap_uv, m.reflectance, m.specular, m.shininess, m.emission, m.lamp});
      if (m.specular > 0.0f || (m.emission > 0.0f && m.lamp >= 0)) lighting_ = true;
    }
  }
  if (lightmaps_ != nullptr) lighting_ = true;
  lamp_levels_.assign(scene.lamps.size(), 1.0f);
  box_light_.resize(3 * scene.boxes.size());
  box_lamps_.resize(3 * scene.boxes.size() * scene.lamps.size());
  const Eigen::Vector3d light = scene.light_direction.normalized();
  for (std::size_t b = 0; b < scene.boxes.size(); ++b) {
    const Eigen::Matrix3d R_bw = scene.boxes[b].R_world_box.transpose();
    const Eigen::Vector3d l = R_bw * light;
    for (int k = 0; k < 3; ++k) box_light_[3 * b + static_cast<std::size_t>(k)] = static_cast<float>(l[k]);
    for (std::size_t i = 0; i < scene.lamps.size(); ++i) {
      const Eigen::Vector3d q = R_bw * (scene.lamps[i].position - scene.boxes[b].center);
      for (int k = 0; k < 3; ++k)
        box_lamps_[3 * (b * scene.lamps.size() + i) + static_cast<std::size_t>(k)] = static_cast<float>(q[k]);
    }
  }
}

void Renderer::setLightLevels(double ambient, std::span<const double> lamp_levels) {
  if (lamp_levels.size() != lamp_levels_.size())
    throw std::invalid_argument(
        fmt::format("Renderer::setLightLevels: {} levels for {} lamps", lamp_levels.size(), lamp_levels_.size()));
  ambient_level_ = static_cast<float>(ambient);
  for (std::size_t i = 0; i < lamp_levels.size(); ++i) lamp_levels_[i] = static_cast<float>(lamp_levels[i]);
  if (ambient_level_ != 1.0f) lighting_ = true;
}

float Renderer::shadeLit(const MaterialView& m, const BoxView& v, int axis, int face, const float* p, const float* d,
                         float texture) const {
  float value = m.brightness * ambient_level_ * texture;
  const int a = axis == 2 ? 0 : axis + 1;
  const int b = axis == 0 ? 2 : axis - 1;
  const float fa = p[a] + v.h[a], fb = p[b] + v.h[b];
  if (lightmaps_ != nullptr && m.reflectance > 0.0f)
    value += m.reflectance * texture * lightmaps_->irradiance(v.box, face, fa, fb);
  if (m.lamp >= 0) value += m.emission * lamp_levels_[static_cast<std::size_t>(m.lamp)];
  if (m.specular > 0.0f) {
    // Blinn-Phong in the box frame: n is the face normal (into the room for the room), V
    // the direction back along the ray, H the half vector of V and the light direction.
    const float sign = (p[axis] > 0.0f ? 1.0f : -1.0f) * (v.interior ? -1.0f : 1.0f);
    const float inv_d = 1.0f / std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    const float V[3] = {-d[0] * inv_d, -d[1] * inv_d, -d[2] * inv_d};
    auto highlight = [&](const float* L) {
      const float H[3] = {L[0] + V[0], L[1] + V[1], L[2] + V[2]};
      const float h_norm = std::sqrt(H[0] * H[0] + H[1] * H[1] + H[2] * H[2]);
      if (!(h_norm > 1e-6f)) return 0.0f;
      const float n_dot_h = sign * H[axis] / h_norm;
      return n_dot_h > 0.0f ? std::pow(n_dot_h, m.shininess) : 0.0f;
    };
    const float* L_dir = box_light_.data() + 3 * v.box;
    if (sign * L_dir[axis] > 0.0f && scene_.directional_share > 0.0f)
      value += m.specular * scene_.directional_share * ambient_level_ * highlight(L_dir);
    if (lightmaps_ != nullptr) {
      const std::size_t lamps = lamp_levels_.size();
      for (std::size_t l = 0; l < lamps; ++l) {
        const float* q = box_lamps_.data() + 3 * (v.box * lamps + l);
        float L[3] = {q[0] - p[0], q[1] - p[1], q[2] - p[2]};
        const float distance = std::sqrt(L[0] * L[0] + L[1] * L[1] + L[2] * L[2]);
        if (!(distance > 1e-6f)) continue;
        for (float& x : L) x /= distance;
        const float cos_incidence = sign * L[axis];
        if (cos_incidence <= 0.0f) continue;
        // The baked irradiance holds intensity x cone x visibility x cos / r^2; the highlight
        // needs it without the cos.
        const float incoming =
            lightmaps_->lampIrradiance(v.box, face, fa, fb, l) / std::max(cos_incidence, 0.05f) * lamp_levels_[l];
        if (incoming > 0.0f) value += m.specular * incoming * highlight(L);
      }
    }
  }
  return value;
}

void Renderer::prepareViews(std::span<const RenderSample> samples, std::vector<BoxView>& views) const {
  views.resize(samples.size() * scene_.boxes.size());
  for (std::size_t s = 0; s < samples.size(); ++s) {
    const Eigen::Matrix3d R_wc = samples[s].T_world_camera.linear();
    const Eigen::Vector3d t_wc = samples[s].T_world_camera.translation();
    for (std::size_t b = 0; b < scene_.boxes.size(); ++b) {
      const SceneBox& box = scene_.boxes[b];
      BoxView& v = views[s * scene_.boxes.size() + b];
      const Eigen::Matrix3d R_bc = box.R_world_box.transpose() * R_wc;
      const Eigen::Vector3d o = box.R_world_box.transpose() * (t_wc - box.center);
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) v.R[3 * r + c] = static_cast<float>(R_bc(r, c));
      for (int k = 0; k < 3; ++k) {
        v.o[k] = static_cast<float>(o[k]);
        v.h[k] = static_cast<float>(box.half_extent[k]);
        v.inv_h[k] = static_cast<float>(1.0 / box.half_extent[k]);
        v.lo[k] = static_cast<float>(-box.half_extent[k] - o[k]);
        v.hi[k] = static_cast<float>(box.half_extent[k] - o[k]);
      }
      const Eigen::Vector3d centre_camera = R_wc.transpose() * (box.center - t_wc);
      const double distance = centre_camera.norm();
      const double radius = box.half_extent.norm();
      v.contains_camera = distance <= radius * 1.0001 + 1e-6;
      v.centre_direction = v.contains_camera ? Eigen::Vector3f(Eigen::Vector3f::UnitZ())
                                             : Eigen::Vector3f((centre_camera / distance).cast<float>());
      const double sin_b = v.contains_camera ? 1.0 : radius / distance;
      v.sin_b = static_cast<float>(sin_b);
      v.cos_b = static_cast<float>(std::sqrt(std::max(0.0, 1.0 - sin_b * sin_b)));
      v.interior = box.interior;
      v.box = static_cast<std::uint32_t>(b);
    }
  }
}

void Renderer::render(const CameraRays& rays, std::span<const RenderSample> samples, std::vector<float>& radiance,
                      bool jitter) {
  render(rays, samples, 1, radiance, jitter);
}

void Renderer::render(const CameraRays& rays, std::span<const RenderSample> all_samples, std::size_t bands,
                      std::vector<float>& radiance, bool jitter) {
  if (all_samples.empty() || bands == 0 || all_samples.size() % bands != 0)
    throw std::invalid_argument("Renderer::render: no samples, or not equally many per band");
  const std::size_t per_band = all_samples.size() / bands;
  const auto expected_bands =
      static_cast<std::size_t>((rays.height() + CameraRays::kTileSize - 1) / CameraRays::kTileSize);
  if (bands != 1 && bands != expected_bands)
    throw std::invalid_argument(fmt::format("Renderer::render: {} bands for {} rows", bands, rays.height()));
  const std::span<const RenderSample> samples = all_samples.first(per_band);
  radiance.resize(static_cast<std::size_t>(rays.width()) * static_cast<std::size_t>(rays.height()));
  prepareViews(all_samples, views_);
  // Jittered samples already integrate over the pixel area: each filters the texture over
  // its share of the pixel (at most 4 jitter samples are counted; beyond that the sub-frames
  // mostly sample motion).
  const float footprint_scale =
      jitter ? 1.0f / std::sqrt(static_cast<float>(std::min<std::size_t>(samples.size(), 4))) : 1.0f;
  const auto& tiles = rays.tiles();
  const int tile_count = static_cast<int>(tiles.size());
  float* out = radiance.data();
  const std::size_t box_count = scene_.boxes.size();
  const auto width = static_cast<std::uint32_t>(rays.width());
#pragma omp parallel for schedule(dynamic, 4) num_threads(options_.threads)
  for (int t = 0; t < tile_count; ++t) {
    const RayTile& tile = tiles[static_cast<std::size_t>(t)];
    // The band of the tile's rows (tiles are 16 x 16 image blocks).
    const std::size_t band =
        bands == 1 ? 0 : static_cast<std::size_t>(rays.image_index[tile.begin] / width / CameraRays::kTileSize);
    renderTile(rays, tile, all_samples.subspan(band * per_band, per_band), views_.data() + band * per_band * box_count,
               jitter, footprint_scale, out);
  }
}

void Renderer::nearestHits(const RayTile& tile, const BoxView* view, int n, const float* rx, const float* ry,
                           float* best_t, std::int32_t* best_box) const {
  // Boxes whose bounding sphere overlaps the tile's cone: angle(centre, axis) <= a + b.
  std::uint32_t candidates[kMaxBoxes];
  const std::size_t box_count = scene_.boxes.size();
  std::size_t count = 0;
  for (std::size_t b = 0; b < box_count; ++b) {
    const BoxView& v = view[b];
    if (v.interior || v.contains_camera ||
        v.centre_direction.dot(tile.axis) >= tile.cos_half_angle * v.cos_b - tile.sin_half_angle * v.sin_b)
      candidates[count++] = static_cast<std::uint32_t>(b);
  }
  std::fill(best_t, best_t + n, std::numeric_limits<float>::infinity());
  std::fill(best_box, best_box + n, -1);
  for (std::size_t c = 0; c < count; ++c) {
    const BoxView& v = view[candidates[c]];
    if (v.interior)
      intersectInterior(v.R, v.lo, v.hi, static_cast<std::int32_t>(candidates[c]), n, rx, ry, best_t, best_box);
    else
      intersectSolid(v.R, v.lo, v.hi, static_cast<std::int32_t>(candidates[c]), n, rx, ry, best_t, best_box);
  }
}

void Renderer::depth(const CameraRays& rays, const Eigen::Isometry3d& T_world_camera, std::vector<float>& depth) {
  depth.resize(static_cast<std::size_t>(rays.width()) * static_cast<std::size_t>(rays.height()));
  const RenderSample sample{T_world_camera, Eigen::Vector2f::Zero()};
  prepareViews(std::span<const RenderSample>(&sample, 1), views_);
  const auto& tiles = rays.tiles();
  const int tile_count = static_cast<int>(tiles.size());
  float* out = depth.data();
#pragma omp parallel for schedule(dynamic, 4) num_threads(options_.threads)
  for (int t = 0; t < tile_count; ++t) {
    const RayTile& tile = tiles[static_cast<std::size_t>(t)];
    alignas(64) float best_t[kMaxTilePixels];
    alignas(64) std::int32_t best_box[kMaxTilePixels];
    const int n = static_cast<int>(tile.count);
    nearestHits(tile, views_.data(), n, rays.x.data() + tile.begin, rays.y.data() + tile.begin, best_t, best_box);
    // The rays are (x, y, 1) in the camera frame, so the ray parameter of a hit is its depth.
    const std::uint32_t* index = rays.image_index.data() + tile.begin;
    for (int i = 0; i < n; ++i) out[index[i]] = best_box[i] < 0 ? 0.0f : best_t[i];
  }
}

void Renderer::renderTile(const CameraRays& rays, const RayTile& tile, std::span<const RenderSample> samples,
                          const BoxView* views, bool jitter, float footprint_scale, float* radiance) const {
  alignas(64) float rx[kMaxTilePixels];
  alignas(64) float ry[kMaxTilePixels];
  alignas(64) float best_t[kMaxTilePixels];
  alignas(64) float accumulated[kMaxTilePixels];
  alignas(64) std::int32_t best_box[kMaxTilePixels];

  const int n = static_cast<int>(tile.count);
  const std::size_t begin = tile.begin;
  const float* x = rays.x.data() + begin;
  const float* y = rays.y.data() + begin;
  const float* dx_du = rays.dx_du.data() + begin;
  const float* dx_dv = rays.dx_dv.data() + begin;
  const float* dy_du = rays.dy_du.data() + begin;
  const float* dy_dv = rays.dy_dv.data() + begin;
  const float* phase_u = rays.jitter_phase_u.data() + begin;
  const float* phase_v = rays.jitter_phase_v.data() + begin;
  const float* footprint = rays.footprint.data() + begin;
  const float* ray_length = rays.ray_length.data() + begin;
  const std::size_t box_count = scene_.boxes.size();
  std::fill(accumulated, accumulated + n, 0.0f);

  for (std::size_t s = 0; s < samples.size(); ++s) {
    const BoxView* view = views + s * box_count;
    if (jitter) {
      const float su = samples[s].jitter_phase.x();
      const float sv = samples[s].jitter_phase.y();
      for (int i = 0; i < n; ++i) {
        const float pu = phase_u[i] + su;
        const float pv = phase_v[i] + sv;
        const float jx = pu - std::floor(pu) - 0.5f;
        const float jy = pv - std::floor(pv) - 0.5f;
        rx[i] = x[i] + jx * dx_du[i] + jy * dx_dv[i];
        ry[i] = y[i] + jx * dy_du[i] + jy * dy_dv[i];
      }
    } else {
      std::copy(x, x + n, rx);
      std::copy(y, y + n, ry);
    }
    nearestHits(tile, view, n, rx, ry, best_t, best_box);
    for (int i = 0; i < n; ++i) {
      if (best_box[i] < 0) continue;  // only outside a room: nothing to see
      const BoxView& v = view[best_box[i]];
      const float t = best_t[i];
      const float d[3] = {v.R[0] * rx[i] + v.R[1] * ry[i] + v.R[2], v.R[3] * rx[i] + v.R[4] * ry[i] + v.R[5],
                          v.R[6] * rx[i] + v.R[7] * ry[i] + v.R[8]};
      const float p[3] = {v.o[0] + t * d[0], v.o[1] + t * d[1], v.o[2] + t * d[2]};
      // The face the point lies on is the axis where |p_k| / h_k is largest.
      const float q0 = std::abs(p[0]) * v.inv_h[0], q1 = std::abs(p[1]) * v.inv_h[1], q2 = std::abs(p[2]) * v.inv_h[2];
      const int axis = q0 >= q1 ? (q0 >= q2 ? 0 : 2) : (q1 >= q2 ? 1 : 2);
      const int face = 2 * axis + (p[axis] > 0.0f ? 1 : 0);
      const MaterialView& m = materials_[6 * v.box + static_cast<std::size_t>(face)];
      const int a = axis == 2 ? 0 : axis + 1;
      const int b = axis == 0 ? 2 : axis - 1;
      float su = (p[a] + v.h[a]) * m.repeats_per_metre + m.u_offset;
      float sv = (p[b] + v.h[b]) * m.repeats_per_metre + m.v_offset;
      if (m.swap_uv) std::swap(su, sv);
      // Footprint: the short axis (range x pixel angle) stretched by 1 / cos(incidence).
      const float inverse_cos = ray_length[i] / std::max(std::abs(d[axis]), 1e-6f);
      const float stretch = std::min(inverse_cos, options_.max_anisotropy);
      const float texels = footprint[i] * footprint_scale * t * stretch * m.texels_per_metre;
      const float lod = fastLog2(std::max(texels, 1e-6f));
      if (!lighting_)
        accumulated[i] += m.brightness * m.texture->sample(su, sv, lod);
      else
        accumulated[i] += shadeLit(m, v, axis, face, p, d, m.texture->sample(su, sv, lod));
    }
  }
  const float inv = 1.0f / static_cast<float>(samples.size());
  const std::uint32_t* index = rays.image_index.data() + begin;
  for (int i = 0; i < n; ++i) radiance[index[i]] = accumulated[i] * inv;
}

}  // namespace supervins::sim
