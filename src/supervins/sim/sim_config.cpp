#include "supervins/sim/sim_config.h"

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <yaml-cpp/yaml.h>

#include "supervins/common/bounds.h"
#include "supervins/common/error.h"
#include "supervins/io/camera_calibration_check.h"

namespace supervins::sim {

namespace fs = std::filesystem;

CameraCalibration RigConfig::eurocCam0() {
  CameraCalibration c;
  c.camera_model = "pinhole";
  c.distortion_model = "radial-tangential";
  c.intrinsics = Eigen::Vector4d(458.654, 457.296, 367.215, 248.375);
  c.distortion = {-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05};
  c.width = 752;
  c.height = 480;
  c.rate_hz = 20.0;
  Eigen::Matrix4d T;
  T << 0.0148655429818, -0.999880929698, 0.00414029679422, -0.0216401454975,  //
      0.999557249008, 0.0149672133247, 0.025715529948, -0.064676986768,       //
      -0.0257744366974, 0.00375618835797, 0.999660727178, 0.00981073058949,   //
      0.0, 0.0, 0.0, 1.0;
  c.T_B_S.matrix() = T;
  return c;
}

CameraCalibration RigConfig::eurocCam1() {
  CameraCalibration c = eurocCam0();
  c.intrinsics = Eigen::Vector4d(457.587, 456.134, 379.999, 255.238);
  c.distortion = {-0.28368365, 0.07451284, -0.00010473, -3.55590700e-05};
  Eigen::Matrix4d T;
  T << 0.0125552670891, -0.999755099723, 0.0182237714554, -0.0198435579556,  //
      0.999598781151, 0.0130119051815, 0.0251588363115, 0.0453689425024,     //
      -0.0253898008918, 0.0179005838253, 0.999517347078, 0.00786212447038,   //
      0.0, 0.0, 0.0, 1.0;
  c.T_B_S.matrix() = T;
  return c;
}

const std::vector<std::string>& presetNames() {
  static const std::vector<std::string> kNames = {"normal", "dark", "blur", "dark_blur", "fast"};
  return kNames;
}

const std::vector<std::string>& hardPresetNames() {
  static const std::vector<std::string> kNames = {"aec",     "lights_off", "flicker", "low_texture",
                                                  "shadows", "night",      "hard"};
  return kNames;
}

std::vector<std::string> allPresetNames() {
  std::vector<std::string> names = presetNames();
  names.insert(names.end(), hardPresetNames().begin(), hardPresetNames().end());
  return names;
}

SimConfig presetConfig(const std::string& name) {
  SimConfig c;
  c.preset = name;
  if (name == "normal") return c;
  if (name == "dark") {
    // 10 % light; the camera raises the gain 4x, so the image is 40 % as bright as normal and
    // carries the shot noise of 10 % of the electrons, amplified.
    c.imaging.illumination = 0.1;
    c.imaging.gain = 4.0;
    return c;
  }
  if (name == "blur") {
    // A dimmer room where the camera keeps its gain and exposes 20 ms instead of 3 ms: the
    // same electrons (and brightness) as normal, 6.7x the motion blur.
    c.imaging.exposure_s = 0.02;
    c.imaging.illumination = 0.15;
    return c;
  }
  if (name == "dark_blur") {
    // The blur preset's room at a tenth of its light, gain 4: dark's brightness and noise
    // with blur's exposure.
    c.imaging.exposure_s = 0.02;
    c.imaging.illumination = 0.015;
    c.imaging.gain = 4.0;
    return c;
  }
  if (name == "fast") {
    c.motion.speed = 2.0;
    return c;
  }
  // The hard suite's presets (docs/simulator.md, "Hard presets"): each models a situation in
  // which real cameras lose brightness constancy or texture. Parameters are those of EuRoC's
  // MT9V034-class camera unless a preset says otherwise.
  auto lamps_and_aec = [&](SimConfig& p) {
    // A hall lit by high-bay lamps: bright pools under them, dim corners between them; the
    // camera's AEC follows the view.
    p.lighting.lamps = 9;
    p.lighting.lamp_kind = LampKind::kSpot;
    p.lighting.ambient_level = 0.25;
    p.imaging.auto_exposure.enabled = true;
    p.scene.materials.specular_share = 0.3;  // painted metal and plastic casings
  };
  if (name == "aec") {
    lamps_and_aec(c);
    return c;
  }
  if (name == "lights_off") {
    // The same hall; every lamp switches off at 8 s and back on at 11 s (a switch thrown, a
    // motion-sensor timer), then every other lamp dims to 30 % over 2 s at 25 s. The AEC has
    // to follow a several-fold drop within one frame. (Shorter sequences must drop or move
    // the events: lighting.events.)
    lamps_and_aec(c);
    c.lighting.ambient_level = 0.1;  // the lamps are most of the light
    c.lighting.events = {{8.0, LightEvent::kAllLamps, 0.0, 0.0},
                         {11.0, LightEvent::kAllLamps, 1.0, 0.0},
                         {25.0, 0, 0.3, 2.0},
                         {25.0, 2, 0.3, 2.0},
                         {25.0, 4, 0.3, 2.0},
                         {25.0, 6, 0.3, 2.0},
                         {25.0, 8, 0.3, 2.0}};
    return c;
  }
  if (name == "flicker") {
    // A 25 Hz camera under 60 Hz mains lighting (fluorescent tubes, cheap LED drivers: 120 Hz
    // flicker of depth 0.5), lamps on three phases. 120 Hz is not a multiple of 25 Hz, so each
    // frame catches the flicker at another phase: the brightness steps from frame to frame.
    lamps_and_aec(c);
    c.rig.cam0.rate_hz = 25.0;
    c.rig.cam1.rate_hz = 25.0;
    c.lighting.flicker.depth = 0.5;
    c.lighting.flicker.frequency_hz = 120.0;
    c.lighting.ambient_level = 0.35;
    return c;
  }
  if (name == "low_texture") {
    // Painted walls, floors and machine casings: 70 % of the surfaces near-uniform.
    c.scene.materials.plain_share = 0.7;
    return c;
  }
  if (name == "shadows") {
    // Four strong bare bulbs hanging low, little other light: hard shadows of every object
    // across floors and walls, that move relative to the texture as the camera moves.
    c.lighting.lamps = 4;
    c.lighting.lamp_kind = LampKind::kPoint;
    c.lighting.lamp_floor_level = 3.0;
    c.lighting.lamp_below_ceiling_m = 1.5;
    c.lighting.ambient_level = 0.08;
    c.imaging.auto_exposure.enabled = true;
    return c;
  }
  if (name == "night") {
    // Night: the hall lights off but a few dim lamps; the AEC sits at its longest exposure
    // and highest gain and the image is still dark and noisy.
    c.lighting.lamps = 4;
    c.lighting.lamp_floor_level = 0.05;
    c.lighting.ambient_level = 0.002;
    c.imaging.auto_exposure.enabled = true;
    c.imaging.auto_exposure.max_exposure_s = 0.02;
    return c;
  }
  if (name == "hard") {
    // All of it: lamps with AEC, flicker of depth 0.3 (a 20 Hz camera under 100 Hz flicker
    // does not see it change from frame to frame, but within the AEC's exposure changes it
    // does), half the surfaces plain, lamps switching off for 2 s at 15 s.
    lamps_and_aec(c);
    c.scene.materials.plain_share = 0.5;
    c.lighting.flicker.depth = 0.3;
    c.lighting.events = {{15.0, LightEvent::kAllLamps, 0.0, 0.0}, {17.0, LightEvent::kAllLamps, 1.0, 0.0}};
    return c;
  }
  throw ConfigError("-", "preset",
                    fmt::format("unknown preset '{}' (known: {})", name, fmt::join(allPresetNames(), ", ")));
}

namespace {

std::string sceneKindName(SceneKind k) {
  switch (k) {
    case SceneKind::kViconRoom:
      return "vicon_room";
    case SceneKind::kMachineHall:
      return "machine_hall";
    default:
      return "auto";
  }
}

std::string textureSourceName(TextureSource s) {
  switch (s) {
    case TextureSource::kPhotos:
      return "photos";
    case TextureSource::kProcedural:
      return "procedural";
    default:
      return "auto";
  }
}

std::string lightName(int light) {
  if (light == LightEvent::kAllLamps) return "all";
  if (light == LightEvent::kAmbient) return "ambient";
  return fmt::format("{}", light);
}

// Every configurable field with its dotted key, in one place, so that reading and writing
// cannot drift apart. `v` is called as v(key, field).
template <typename Visitor>
void visitFields(SimConfig& c, Visitor&& v) {
  v("duration_s", c.duration_s);
  v("seed", c.seed);
  v("threads", c.threads);
  v("gravity", c.gravity);
  v("rig.stereo", c.rig.stereo);
  v("rig.camera_rate_hz", c.rig.cam0.rate_hz);
  v("rig.imu_rate_hz", c.rig.imu_rate_hz);
  v("rig.cam0", c.rig.cam0);
  v("rig.cam1", c.rig.cam1);
  v("motion.trajectory", c.motion.trajectory);
  v("motion.start_offset_s", c.motion.start_offset_s);
  v("motion.speed", c.motion.speed);
  v("motion.knot_spacing_s", c.motion.knot_spacing_s);
  v("scene.kind", c.scene.kind);
  v("scene.clearance_m", c.scene.clearance_m);
  v("scene.wall_margin_m", c.scene.wall_margin_m);
  v("scene.floor_margin_m", c.scene.floor_margin_m);
  v("scene.object_count", c.scene.object_count);
  v("scene.poster_count", c.scene.poster_count);
  v("scene.light_direction", c.scene.light_direction);
  v("scene.ambient", c.scene.ambient);
  TextureConfig& t = c.scene.textures;
  v("scene.textures.source", t.source);
  v("scene.textures.wallpaper_folder", t.wallpaper_folder);
  v("scene.textures.wallpapers", t.wallpapers);
  v("scene.textures.pattern_folder", t.pattern_folder);
  v("scene.textures.pattern_categories", t.pattern_categories);
  v("scene.textures.photo_size", t.photo_size);
  v("scene.textures.pattern_size", t.pattern_size);
  v("scene.textures.procedural_size", t.procedural_size);
  v("scene.textures.procedural_count", t.procedural_count);
  v("scene.textures.reflectance_min", t.reflectance_min);
  v("scene.textures.reflectance_max", t.reflectance_max);
  MaterialConfig& m = c.scene.materials;
  v("scene.materials.plain_share", m.plain_share);
  v("scene.materials.plain_noise", m.plain_noise);
  v("scene.materials.specular_share", m.specular_share);
  v("scene.materials.specular_strength", m.specular_strength);
  v("scene.materials.shininess", m.shininess);
  LightingConfig& l = c.lighting;
  v("lighting.ambient_level", l.ambient_level);
  v("lighting.lamps", l.lamps);
  v("lighting.lamp_kind", l.lamp_kind);
  v("lighting.lamp_floor_level", l.lamp_floor_level);
  v("lighting.spot_half_angle_deg", l.spot_half_angle_deg);
  v("lighting.spot_edge_deg", l.spot_edge_deg);
  v("lighting.lamp_below_ceiling_m", l.lamp_below_ceiling_m);
  v("lighting.lamp_emission", l.lamp_emission);
  v("lighting.shadows", l.shadows);
  v("lighting.lightmap_texel_m", l.lightmap_texel_m);
  v("lighting.events", l.events);
  v("lighting.flicker.depth", l.flicker.depth);
  v("lighting.flicker.frequency_hz", l.flicker.frequency_hz);
  v("lighting.flicker.three_phase", l.flicker.three_phase);
  v("lighting.flicker.ambient", l.flicker.ambient);
  ImagingConfig& i = c.imaging;
  v("imaging.exposure_s", i.exposure_s);
  v("imaging.illumination", i.illumination);
  v("imaging.gain", i.gain);
  v("imaging.gamma", i.gamma);
  v("imaging.vignetting_power", i.vignetting_power);
  v("imaging.optics_blur_sigma_px", i.optics_blur_sigma_px);
  v("imaging.noise", i.noise);
  v("imaging.min_subframes", i.min_subframes);
  v("imaging.max_subframes", i.max_subframes);
  v("imaging.max_subframe_motion_px", i.max_subframe_motion_px);
  v("imaging.jitter", i.jitter);
  v("imaging.rolling_shutter_readout_s", i.rolling_shutter_readout_s);
  v("imaging.sensor.electrons_per_radiance_second", i.sensor.electrons_per_radiance_second);
  v("imaging.sensor.electrons_per_dn", i.sensor.electrons_per_dn);
  v("imaging.sensor.full_well_electrons", i.sensor.full_well_electrons);
  v("imaging.sensor.read_noise_electrons", i.sensor.read_noise_electrons);
  AutoExposureConfig& a = i.auto_exposure;
  v("imaging.auto_exposure.enabled", a.enabled);
  v("imaging.auto_exposure.target_mean_dn", a.target_mean_dn);
  v("imaging.auto_exposure.tolerance", a.tolerance);
  v("imaging.auto_exposure.min_exposure_s", a.min_exposure_s);
  v("imaging.auto_exposure.max_exposure_s", a.max_exposure_s);
  v("imaging.auto_exposure.max_gain", a.max_gain);
  v("imaging.auto_exposure.lag_frames", a.lag_frames);
  v("imaging.auto_exposure.max_step", a.max_step);
  v("imu.noise", c.imu.enabled);
  v("imu.gyroscope_noise_density", c.imu.gyroscope_noise_density);
  v("imu.gyroscope_random_walk", c.imu.gyroscope_random_walk);
  v("imu.accelerometer_noise_density", c.imu.accelerometer_noise_density);
  v("imu.accelerometer_random_walk", c.imu.accelerometer_random_walk);
  v("imu.initial_gyro_bias_std", c.imu.initial_gyro_bias_std);
  v("imu.initial_accel_bias_std", c.imu.initial_accel_bias_std);
}

std::vector<std::string> splitKey(const std::string& key) {
  std::vector<std::string> parts;
  std::stringstream stream(key);
  std::string part;
  while (std::getline(stream, part, '.')) parts.push_back(part);
  return parts;
}

/// Reads the fields a YAML file sets and remembers which keys it used.
class FieldReader {
 public:
  /// `prefix` is prepended to keys in messages (e.g. "sequences[2]." for a suite entry).
  FieldReader(const YAML::Node& root, std::string file, std::string prefix = "")
      : root_(root), file_(std::move(file)), prefix_(std::move(prefix)) {}

  template <typename T>
  void operator()(const std::string& key, T& field) {
    const YAML::Node node = find(key);
    if (!node.IsDefined() || node.IsNull()) return;
    used_.insert(key);
    try {
      parse(key, node, field);
    } catch (const YAML::Exception& e) {
      fail(key, fmt::format("cannot parse '{}': {}", YAML::Dump(node), e.msg));
    }
  }

  void markUsed(const std::string& key) { used_.insert(key); }

  /// Throws for the first key of the file that no field read.
  void rejectUnknown() const { checkUnknown(root_, ""); }

  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw ConfigError(file_, prefix_ + key, what);
  }

  YAML::Node find(const std::string& key) const { return findIn(root_, splitKey(key), 0); }

 private:
  // Const lookups only: yaml-cpp's non-const operator[] and assignment modify the tree.
  static YAML::Node findIn(const YAML::Node& node, const std::vector<std::string>& parts, std::size_t i) {
    if (i == parts.size()) return node;
    if (!node.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
    const YAML::Node child = node[parts[i]];
    if (!child.IsDefined()) return YAML::Node(YAML::NodeType::Undefined);
    return findIn(child, parts, i + 1);
  }

  void checkUnknown(const YAML::Node& node, const std::string& prefix) const {
    for (const auto& entry : node) {
      const std::string key =
          prefix.empty() ? entry.first.as<std::string>() : prefix + "." + entry.first.as<std::string>();
      if (used_.count(key) > 0) continue;
      if (entry.second.IsMap()) {
        checkUnknown(entry.second, key);
        continue;
      }
      fail(key, "unknown key (see docs/simulator.md for the configuration keys)");
    }
  }

  void parse(const std::string& key, const YAML::Node& node, double& field) const {
    if (!node.IsScalar()) fail(key, "expected a number");
    field = node.as<double>();
    if (!std::isfinite(field)) fail(key, "value is not finite");
  }
  void parse(const std::string& key, const YAML::Node& node, float& field) const {
    double value = 0.0;
    parse(key, node, value);
    field = static_cast<float>(value);
  }
  void parse(const std::string& key, const YAML::Node& node, int& field) const {
    if (!node.IsScalar()) fail(key, "expected an integer");
    field = node.as<int>();
  }
  void parse(const std::string& key, const YAML::Node& node, std::uint64_t& field) const {
    if (!node.IsScalar()) fail(key, "expected a non-negative integer");
    field = node.as<std::uint64_t>();
  }
  void parse(const std::string& key, const YAML::Node& node, bool& field) const {
    if (!node.IsScalar()) fail(key, "expected true or false");
    field = node.as<bool>();
  }
  void parse(const std::string& key, const YAML::Node& node, std::string& field) const {
    if (!node.IsScalar()) fail(key, "expected a string");
    field = node.Scalar();
  }
  void parse(const std::string& key, const YAML::Node& node, fs::path& field) const {
    std::string text;
    parse(key, node, text);
    field = text;
  }
  void parse(const std::string& key, const YAML::Node& node, std::vector<std::string>& field) const {
    if (!node.IsSequence()) fail(key, "expected a list of strings");
    field.clear();
    for (const auto& item : node) field.push_back(item.as<std::string>());
  }
  std::vector<double> numbers(const std::string& key, const YAML::Node& node, std::size_t count) const {
    if (!node.IsSequence() || node.size() != count) fail(key, fmt::format("expected a list of {} numbers", count));
    std::vector<double> out;
    for (const auto& item : node) {
      out.push_back(item.as<double>());
      if (!std::isfinite(out.back())) fail(key, "value is not finite");
    }
    return out;
  }
  void parse(const std::string& key, const YAML::Node& node, Eigen::Vector3d& field) const {
    const auto v = numbers(key, node, 3);
    field = Eigen::Vector3d(v[0], v[1], v[2]);
  }
  void parse(const std::string& key, const YAML::Node& node, SceneKind& field) const {
    std::string name;
    parse(key, node, name);
    if (name == "auto")
      field = SceneKind::kAuto;
    else if (name == "vicon_room")
      field = SceneKind::kViconRoom;
    else if (name == "machine_hall")
      field = SceneKind::kMachineHall;
    else
      fail(key, fmt::format("unknown scene kind '{}' (auto, vicon_room, machine_hall)", name));
  }
  void parse(const std::string& key, const YAML::Node& node, TextureSource& field) const {
    std::string name;
    parse(key, node, name);
    if (name == "auto")
      field = TextureSource::kAuto;
    else if (name == "photos")
      field = TextureSource::kPhotos;
    else if (name == "procedural")
      field = TextureSource::kProcedural;
    else
      fail(key, fmt::format("unknown texture source '{}' (auto, photos, procedural)", name));
  }
  void parse(const std::string& key, const YAML::Node& node, LampKind& field) const {
    std::string name;
    parse(key, node, name);
    if (name == "point")
      field = LampKind::kPoint;
    else if (name == "spot")
      field = LampKind::kSpot;
    else
      fail(key, fmt::format("unknown lamp kind '{}' (point, spot)", name));
  }
  void parse(const std::string& key, const YAML::Node& node, std::vector<LightEvent>& field) {
    if (!node.IsSequence()) fail(key, "expected a list of {time_s, light, level, ramp_s} maps");
    field.clear();
    for (std::size_t k = 0; k < node.size(); ++k) {
      const std::string item_key = fmt::format("{}[{}]", key, k);
      const YAML::Node item = node[k];
      if (!item.IsMap()) fail(item_key, "expected a map with time_s, light, level and ramp_s");
      LightEvent e;
      bool has_time = false, has_level = false;
      for (const auto& entry : item) {
        const std::string name = entry.first.as<std::string>();
        const std::string sub = item_key + "." + name;
        if (name == "time_s") {
          parse(sub, entry.second, e.time_s);
          has_time = true;
        } else if (name == "level") {
          parse(sub, entry.second, e.level);
          has_level = true;
        } else if (name == "ramp_s") {
          parse(sub, entry.second, e.ramp_s);
        } else if (name == "light") {
          std::string text;
          parse(sub, entry.second, text);
          if (text == "all") {
            e.light = LightEvent::kAllLamps;
          } else if (text == "ambient") {
            e.light = LightEvent::kAmbient;
          } else {
            std::size_t used = 0;
            int index = -1;
            try {
              index = std::stoi(text, &used);
            } catch (const std::exception&) {
              used = 0;
            }
            if (used != text.size() || index < 0)
              fail(sub, fmt::format("'{}' is not all, ambient or a lamp index", text));
            e.light = index;
          }
        } else {
          fail(sub, "unknown key (time_s, light, level, ramp_s)");
        }
      }
      if (!has_time) fail(item_key + ".time_s", "every event needs a time");
      if (!has_level) fail(item_key + ".level", "every event needs a level");
      field.push_back(e);
    }
  }
  void parse(const std::string& key, const YAML::Node& node, CameraCalibration& field) {
    if (!node.IsMap()) fail(key, "expected a map with resolution, intrinsics, distortion_coefficients, T_BS");
    for (const auto& entry : node) {
      const std::string name = entry.first.as<std::string>();
      const std::string sub = key + "." + name;
      used_.insert(sub);
      if (name == "resolution") {
        const auto v = numbers(sub, entry.second, 2);
        field.width = static_cast<int>(v[0]);
        field.height = static_cast<int>(v[1]);
        if (field.width != v[0] || field.height != v[1]) fail(sub, "resolution must be whole pixels");
      } else if (name == "intrinsics") {
        const auto v = numbers(sub, entry.second, 4);
        field.intrinsics = Eigen::Vector4d(v[0], v[1], v[2], v[3]);
      } else if (name == "distortion_coefficients") {
        field.distortion = numbers(sub, entry.second, 4);
      } else if (name == "T_BS") {
        const auto v = numbers(sub, entry.second, 16);
        Eigen::Matrix4d T;
        for (int r = 0; r < 4; ++r)
          for (int col = 0; col < 4; ++col) T(r, col) = v[static_cast<std::size_t>(4 * r + col)];
        field.T_B_S.matrix() = T;
      } else {
        fail(sub, "unknown key (resolution, intrinsics, distortion_coefficients, T_BS)");
      }
    }
  }

  YAML::Node root_;
  std::string file_;
  std::string prefix_;
  std::set<std::string> used_;
};

std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (const char ch : s) {
    if (ch == '"' || ch == '\\') out += '\\';
    out += ch;
  }
  return out + "\"";
}

/// Collects (key, YAML value text) pairs in visiting order.
struct FieldWriter {
  std::vector<std::pair<std::string, std::string>> entries;

  void operator()(const std::string& key, double field) { entries.emplace_back(key, fmt::format("{}", field)); }
  void operator()(const std::string& key, float field) { entries.emplace_back(key, fmt::format("{}", field)); }
  void operator()(const std::string& key, int field) {
    if (key == "threads") return;  // does not change a byte of the output; not part of the record
    entries.emplace_back(key, fmt::format("{}", field));
  }
  void operator()(const std::string& key, std::uint64_t field) { entries.emplace_back(key, fmt::format("{}", field)); }
  void operator()(const std::string& key, bool field) { entries.emplace_back(key, field ? "true" : "false"); }
  void operator()(const std::string& key, const std::string& field) { entries.emplace_back(key, quoted(field)); }
  void operator()(const std::string& key, const fs::path& field) { entries.emplace_back(key, quoted(field.string())); }
  void operator()(const std::string& key, const std::vector<std::string>& field) {
    std::vector<std::string> items;
    for (const auto& s : field) items.push_back(quoted(s));
    entries.emplace_back(key, fmt::format("[{}]", fmt::join(items, ", ")));
  }
  void operator()(const std::string& key, const Eigen::Vector3d& field) {
    entries.emplace_back(key, fmt::format("[{}, {}, {}]", field.x(), field.y(), field.z()));
  }
  void operator()(const std::string& key, SceneKind field) { entries.emplace_back(key, sceneKindName(field)); }
  void operator()(const std::string& key, LampKind field) { entries.emplace_back(key, lampKindName(field)); }
  void operator()(const std::string& key, const std::vector<LightEvent>& field) {
    std::vector<std::string> items;
    for (const auto& e : field)
      items.push_back(fmt::format("{{time_s: {}, light: {}, level: {}, ramp_s: {}}}", e.time_s, lightName(e.light),
                                  e.level, e.ramp_s));
    entries.emplace_back(key, fmt::format("[{}]", fmt::join(items, ", ")));
  }
  void operator()(const std::string& key, TextureSource field) { entries.emplace_back(key, textureSourceName(field)); }
  void operator()(const std::string& key, const CameraCalibration& field) {
    entries.emplace_back(key + ".resolution", fmt::format("[{}, {}]", field.width, field.height));
    entries.emplace_back(key + ".intrinsics", fmt::format("[{}, {}, {}, {}]", field.intrinsics[0], field.intrinsics[1],
                                                          field.intrinsics[2], field.intrinsics[3]));
    entries.emplace_back(key + ".distortion_coefficients", fmt::format("[{}]", fmt::join(field.distortion, ", ")));
    std::vector<double> T;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) T.push_back(field.T_B_S.matrix()(r, c));
    entries.emplace_back(key + ".T_BS", fmt::format("[{}]", fmt::join(T, ", ")));
  }
};

YAML::Node loadYaml(const fs::path& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw ConfigError(path.string(), "-", "file does not exist");
  YAML::Node root;
  try {
    root = YAML::LoadFile(path.string());
  } catch (const YAML::Exception& e) {
    throw InputError(path.string(), static_cast<std::size_t>(e.mark.line + 1),
                     fmt::format("YAML syntax error: {}", e.msg));
  }
  if (!root.IsMap()) throw InputError(path.string(), 0, "expected a YAML map at the top level");
  return root;
}

/// A config from one YAML map: its preset, then every key it sets. `allowed` are extra keys
/// the caller handles (a suite entry's name).
SimConfig configFromNode(const YAML::Node& node, const fs::path& path, const std::string& prefix,
                         const std::vector<std::string>& allowed) {
  FieldReader reader(node, path.string(), prefix);
  for (const auto& key : allowed) reader.markUsed(key);
  std::string preset = "normal";
  reader("preset", preset);
  SimConfig config;
  try {
    config = presetConfig(preset);
  } catch (const ConfigError&) {
    reader.fail("preset", fmt::format("unknown preset '{}' (known: {})", preset, fmt::join(allPresetNames(), ", ")));
  }
  visitFields(config, reader);
  reader.rejectUnknown();
  config.rig.cam1.rate_hz = config.rig.cam0.rate_hz;
  // A relative trajectory path is relative to the config file.
  const std::string& trajectory = config.motion.trajectory;
  if (trajectory != "procedural" && trajectory.rfind("euroc:", 0) != 0 && fs::path(trajectory).is_relative() &&
      reader.find("motion.trajectory").IsDefined())
    config.motion.trajectory = (fs::absolute(path).parent_path() / trajectory).lexically_normal().string();
  validateSimConfig(config, prefix.empty() ? path.string() : fmt::format("{} ({})", path.string(), prefix));
  return config;
}

}  // namespace

SimConfig loadSimConfig(const fs::path& path) {
  return configFromNode(loadYaml(path), path, "", {});
}

std::vector<SuiteSequence> loadSimSuite(const fs::path& path) {
  const YAML::Node root = loadYaml(path);
  for (const auto& entry : root) {
    const std::string key = entry.first.as<std::string>();
    if (key != "sequences" && key != "description")
      throw ConfigError(path.string(), key, "unknown key (a suite has 'description' and 'sequences')");
  }
  const YAML::Node list = root["sequences"];
  if (!list.IsDefined() || !list.IsSequence() || list.size() == 0)
    throw ConfigError(path.string(), "sequences", "expected a non-empty list of sequences");
  std::vector<SuiteSequence> suite;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string prefix = fmt::format("sequences[{}].", i);
    const YAML::Node item = list[i];
    if (!item.IsMap()) throw ConfigError(path.string(), prefix, "expected a map");
    const YAML::Node name = item["name"];
    if (!name.IsDefined() || !name.IsScalar() || name.Scalar().empty())
      throw ConfigError(path.string(), prefix + "name", "every sequence needs a name");
    const std::string text = name.Scalar();
    if (text.find_first_of("/\\ ") != std::string::npos || text == "." || text == "..")
      throw ConfigError(path.string(), prefix + "name", fmt::format("'{}' is not a folder name", text));
    for (const auto& other : suite)
      if (other.name == text) throw ConfigError(path.string(), prefix + "name", fmt::format("'{}' is repeated", text));
    suite.push_back({text, configFromNode(item, path, prefix, {"name"})});
  }
  return suite;
}

void validateSimConfig(const SimConfig& c, const std::string& source) {
  auto positive = [&](const std::string& key, double value) {
    if (!(value > 0.0)) throw ConfigError(source, key, fmt::format("must be positive, found {}", value));
  };
  auto non_negative = [&](const std::string& key, double value) {
    if (!(value >= 0.0)) throw ConfigError(source, key, fmt::format("must not be negative, found {}", value));
  };
  positive("duration_s", c.duration_s);
  if (c.threads < 1 || c.threads > 256) throw ConfigError(source, "threads", "must be between 1 and 256");
  positive("gravity", c.gravity);
  requireWithin(source, "rig.camera_rate_hz", c.rig.cam0.rate_hz, kMinCameraRateHz, kMaxCameraRateHz, "Hz");
  requireWithin(source, "rig.imu_rate_hz", c.rig.imu_rate_hz, kMinImuRateHz, kMaxImuRateHz, "Hz");
  const double imu_period_ns = 1e9 / c.rig.imu_rate_hz;
  if (std::abs(imu_period_ns - std::round(imu_period_ns)) > 1e-6)
    throw ConfigError(source, "rig.imu_rate_hz", "the IMU period must be a whole number of nanoseconds");
  const double ratio = c.rig.imu_rate_hz / c.rig.cam0.rate_hz;
  if (std::abs(ratio - std::round(ratio)) > 1e-9 || ratio < 1.0)
    throw ConfigError(source, "rig.camera_rate_hz", "the IMU rate must be a whole multiple of the camera rate");
  for (const auto& [key, cam] : {std::pair<std::string, const CameraCalibration*>{"rig.cam0", &c.rig.cam0},
                                 std::pair<std::string, const CameraCalibration*>{"rig.cam1", &c.rig.cam1}}) {
    if (cam->width < 8 || cam->height < 8 || cam->width > 8192 || cam->height > 8192)
      throw ConfigError(source, key + ".resolution", "must be between 8 and 8192 pixels");
    if (!(cam->intrinsics[0] > 0.0 && cam->intrinsics[1] > 0.0))
      throw ConfigError(source, key + ".intrinsics", "focal lengths must be positive");
    if (cam->distortion.size() != 4) throw ConfigError(source, key + ".distortion_coefficients", "needs k1 k2 p1 p2");
    // The bounds `supervins run` applies to the sensor.yaml written from this: refused here,
    // before hours of rendering, rather than when the sequence is read.
    if (const auto problem = findCalibrationProblem(*cam, false)) {
      using Field = CalibrationProblem::Field;
      const char* field = problem->field == Field::kDistortion ? ".distortion_coefficients"
                          : problem->field == Field::kWidth || problem->field == Field::kHeight ? ".resolution"
                                                                                                : ".intrinsics";
      throw ConfigError(source, key + field, problem->what);
    }
    const Eigen::Matrix3d R = cam->T_B_S.linear();
    if ((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-4 || R.determinant() < 0.0)
      throw ConfigError(source, key + ".T_BS", "rotation part is not a rotation");
  }
  if (c.motion.trajectory.empty()) throw ConfigError(source, "motion.trajectory", "must not be empty");
  non_negative("motion.start_offset_s", c.motion.start_offset_s);
  positive("motion.speed", c.motion.speed);
  if (c.motion.knot_spacing_s < 0.01 || c.motion.knot_spacing_s > 2.0)
    throw ConfigError(source, "motion.knot_spacing_s", "must be within 0.01 .. 2 s");
  positive("scene.clearance_m", c.scene.clearance_m);
  non_negative("scene.wall_margin_m", c.scene.wall_margin_m);
  non_negative("scene.floor_margin_m", c.scene.floor_margin_m);
  if (c.scene.object_count < 0 || c.scene.object_count > 800)
    throw ConfigError(source, "scene.object_count", "must be within 0 .. 800");
  if (c.scene.poster_count < -1 || c.scene.poster_count > 200)
    throw ConfigError(source, "scene.poster_count", "must be within -1 .. 200");
  if (c.scene.light_direction.norm() < 1e-9)
    throw ConfigError(source, "scene.light_direction", "must not be the zero vector");
  if (c.scene.ambient < 0.0 || c.scene.ambient > 1.0)
    throw ConfigError(source, "scene.ambient", "must be within 0 .. 1");
  const TextureConfig& t = c.scene.textures;
  for (const auto& [key, size] : {std::pair<std::string, int>{"photo_size", t.photo_size},
                                  std::pair<std::string, int>{"pattern_size", t.pattern_size},
                                  std::pair<std::string, int>{"procedural_size", t.procedural_size}})
    if (size < 16 || size > 8192 || (size & (size - 1)) != 0)
      throw ConfigError(source, "scene.textures." + key, "must be a power of two within 16 .. 8192");
  if (t.procedural_count < 1 || t.procedural_count > 256)
    throw ConfigError(source, "scene.textures.procedural_count", "must be within 1 .. 256");
  if (!(t.reflectance_min >= 0.0f && t.reflectance_min < t.reflectance_max && t.reflectance_max <= 1.0f))
    throw ConfigError(source, "scene.textures.reflectance_min", "need 0 <= reflectance_min < reflectance_max <= 1");
  const ImagingConfig& i = c.imaging;
  positive("imaging.exposure_s", i.exposure_s);
  if (i.exposure_s >= 1.0 / c.rig.cam0.rate_hz)
    throw ConfigError(source, "imaging.exposure_s", "must be shorter than the frame period");
  positive("imaging.illumination", i.illumination);
  positive("imaging.gain", i.gain);
  positive("imaging.gamma", i.gamma);
  non_negative("imaging.vignetting_power", i.vignetting_power);
  non_negative("imaging.optics_blur_sigma_px", i.optics_blur_sigma_px);
  if (i.min_subframes < 1 || i.max_subframes < i.min_subframes || i.max_subframes > 256)
    throw ConfigError(source, "imaging.max_subframes", "need 1 <= min_subframes <= max_subframes <= 256");
  positive("imaging.max_subframe_motion_px", i.max_subframe_motion_px);
  if (!(i.rolling_shutter_readout_s >= 0.0 && i.rolling_shutter_readout_s < 1.0 / c.rig.cam0.rate_hz))
    throw ConfigError(source, "imaging.rolling_shutter_readout_s", "must be within 0 .. the frame period");
  positive("imaging.sensor.electrons_per_radiance_second", i.sensor.electrons_per_radiance_second);
  positive("imaging.sensor.electrons_per_dn", i.sensor.electrons_per_dn);
  positive("imaging.sensor.full_well_electrons", i.sensor.full_well_electrons);
  non_negative("imaging.sensor.read_noise_electrons", i.sensor.read_noise_electrons);
  const AutoExposureConfig& ae = i.auto_exposure;
  if (!(ae.target_mean_dn > 0.0 && ae.target_mean_dn < 255.0))
    throw ConfigError(source, "imaging.auto_exposure.target_mean_dn",
                      fmt::format("must be within 0 .. 255 DN (exclusive), found {}", ae.target_mean_dn));
  if (!(ae.tolerance >= 0.0 && ae.tolerance <= 0.5))
    throw ConfigError(source, "imaging.auto_exposure.tolerance", "must be within 0 .. 0.5");
  positive("imaging.auto_exposure.min_exposure_s", ae.min_exposure_s);
  if (!(ae.max_exposure_s >= ae.min_exposure_s))
    throw ConfigError(source, "imaging.auto_exposure.max_exposure_s", "must not be shorter than min_exposure_s");
  if (ae.max_exposure_s >= 1.0 / c.rig.cam0.rate_hz)
    throw ConfigError(source, "imaging.auto_exposure.max_exposure_s", "must be shorter than the frame period");
  if (!(ae.max_gain >= 1.0 && ae.max_gain <= 64.0))
    throw ConfigError(source, "imaging.auto_exposure.max_gain", "must be within 1 .. 64");
  if (ae.lag_frames < 1 || ae.lag_frames > 10)
    throw ConfigError(source, "imaging.auto_exposure.lag_frames", "must be within 1 .. 10");
  if (!(ae.max_step > 1.0 && ae.max_step <= 16.0))
    throw ConfigError(source, "imaging.auto_exposure.max_step", "must be within 1 (exclusive) .. 16");
  const MaterialConfig& mc = c.scene.materials;
  for (const auto& [key, value] : {std::pair<std::string, double>{"plain_share", mc.plain_share},
                                   std::pair<std::string, double>{"specular_share", mc.specular_share}})
    if (!(value >= 0.0 && value <= 1.0))
      throw ConfigError(source, "scene.materials." + key, fmt::format("must be within 0 .. 1, found {}", value));
  if (!(mc.plain_noise >= 0.0 && mc.plain_noise <= 0.5))
    throw ConfigError(source, "scene.materials.plain_noise", "must be within 0 .. 0.5");
  if (!(mc.specular_strength >= 0.0 && mc.specular_strength <= 10.0))
    throw ConfigError(source, "scene.materials.specular_strength", "must be within 0 .. 10");
  if (!(mc.shininess >= 1.0 && mc.shininess <= 10000.0))
    throw ConfigError(source, "scene.materials.shininess", "must be within 1 .. 10000");
  const LightingConfig& l = c.lighting;
  non_negative("lighting.ambient_level", l.ambient_level);
  if (l.lamps < 0 || l.lamps > 64) throw ConfigError(source, "lighting.lamps", "must be within 0 .. 64");
  positive("lighting.lamp_floor_level", l.lamp_floor_level);
  if (!(l.spot_half_angle_deg > 0.0 && l.spot_half_angle_deg <= 90.0))
    throw ConfigError(source, "lighting.spot_half_angle_deg", "must be within 0 (exclusive) .. 90 degrees");
  if (!(l.spot_edge_deg >= 0.0 && l.spot_half_angle_deg + l.spot_edge_deg <= 179.0))
    throw ConfigError(source, "lighting.spot_edge_deg", "must be >= 0 with spot_half_angle_deg + it <= 179");
  if (!(l.lamp_below_ceiling_m >= 0.05))
    throw ConfigError(source, "lighting.lamp_below_ceiling_m", "must be >= 0.05 m");
  non_negative("lighting.lamp_emission", l.lamp_emission);
  if (!(l.lightmap_texel_m >= 0.01 && l.lightmap_texel_m <= 1.0))
    throw ConfigError(source, "lighting.lightmap_texel_m", "must be within 0.01 .. 1 m");
  for (std::size_t k = 0; k < l.events.size(); ++k) {
    const LightEvent& e = l.events[k];
    const std::string key = fmt::format("lighting.events[{}]", k);
    if (!(e.time_s >= 0.0 && e.time_s <= c.duration_s))
      throw ConfigError(source, key + ".time_s",
                        fmt::format("{} s is outside the sequence (0 .. duration_s = {} s)", e.time_s, c.duration_s));
    if (!(e.level >= 0.0 && e.level <= 100.0)) throw ConfigError(source, key + ".level", "must be within 0 .. 100");
    non_negative(key + ".ramp_s", e.ramp_s);
    if (e.light >= l.lamps)
      throw ConfigError(source, key + ".light",
                        fmt::format("lamp {} does not exist (lighting.lamps is {})", e.light, l.lamps));
  }
  if (!(l.flicker.depth >= 0.0 && l.flicker.depth <= 1.0))
    throw ConfigError(source, "lighting.flicker.depth", "must be within 0 .. 1");
  if (!(l.flicker.frequency_hz > 0.0 && l.flicker.frequency_hz <= 10000.0))
    throw ConfigError(source, "lighting.flicker.frequency_hz", "must be within 0 (exclusive) .. 10000 Hz");
  non_negative("imu.gyroscope_noise_density", c.imu.gyroscope_noise_density);
  non_negative("imu.gyroscope_random_walk", c.imu.gyroscope_random_walk);
  non_negative("imu.accelerometer_noise_density", c.imu.accelerometer_noise_density);
  non_negative("imu.accelerometer_random_walk", c.imu.accelerometer_random_walk);
  non_negative("imu.initial_gyro_bias_std", c.imu.initial_gyro_bias_std);
  non_negative("imu.initial_accel_bias_std", c.imu.initial_accel_bias_std);
}

std::string simConfigToYaml(const SimConfig& config) {
  SimConfig copy = config;
  FieldWriter writer;
  visitFields(copy, writer);
  std::string out = fmt::format(
      "# supervins sim: the effective configuration of this sequence.\n"
      "# `supervins sim --config <this file> --out DIR` generates it again, byte for byte.\n"
      "preset: {}\n",
      quoted(config.preset));
  std::vector<std::string> previous;
  for (const auto& [key, value] : writer.entries) {
    const std::vector<std::string> parts = splitKey(key);
    std::size_t common = 0;
    while (common < previous.size() && common + 1 < parts.size() && previous[common] == parts[common]) ++common;
    for (std::size_t level = common; level + 1 < parts.size(); ++level)
      out += fmt::format("{:{}}{}:\n", "", 2 * level, parts[level]);
    out += fmt::format("{:{}}{}: {}\n", "", 2 * (parts.size() - 1), parts.back(), value);
    previous.assign(parts.begin(), parts.end() - 1);
  }
  return out;
}

}  // namespace supervins::sim
