#pragma once
// Light sources and how they change over time: the scene's lamps (point or spot lights with
// inverse-square falloff and cast shadows, placed under the ceiling by the scene builder), the
// ambient light (the fixed directional + ambient shading of the scene, as before), lamps and
// ambient that dim or switch at given times, and mains flicker. Everything that depends on time
// is here, so that one exposure's light level is a pure function of (lamp, exposure interval).
//
// Defaults leave the image formation exactly as it was without lamps: no lamps, ambient level 1,
// no events, no flicker.

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace supervins::sim {

enum class LampKind {
  kPoint,  ///< isotropic: a bare bulb
  kSpot,   ///< a downward cone: a high-bay reflector lamp of a hall
};

/// A change of a light's level: from `time_s` the level goes linearly to `level` within
/// `ramp_s` (0: a switch). `light` is a lamp index, or one of the names below.
struct LightEvent {
  static constexpr int kAllLamps = -1;
  static constexpr int kAmbient = -2;
  double time_s = 0.0;
  int light = kAllLamps;
  double level = 0.0;  ///< multiple of the light's rated output (0 = off, 1 = as placed)
  double ramp_s = 0.0;
};

/// Mains flicker: a lamp on an AC supply of f/2 Hz emits I (1 + depth cos(2 pi f t + phase)),
/// f = twice the mains frequency (100 Hz on 50 Hz mains, 120 Hz on 60 Hz). `depth` is the
/// "percent flicker" (max - min) / (max + min): ~0.1 for incandescent, 0.3-0.4 for fluorescent
/// tubes on magnetic ballasts, up to 1 for cheap LED drivers. Global-shutter frames integrate
/// it over their exposure, so short exposures see it and frame rates that are not a divisor of
/// f see it change from frame to frame.
struct FlickerConfig {
  double depth = 0.0;  ///< 0: no flicker
  double frequency_hz = 100.0;
  /// Lamps on the three phases of the supply (lamp i on phase i mod 3: the flicker of
  /// neighbouring lamps is 240 degrees apart), as in industrial halls.
  bool three_phase = true;
  bool ambient = true;  ///< the ambient light flickers too (it is mains lighting as well)
};

struct LightingConfig {
  /// Scale of the scene's fixed ambient + directional shading (1 = as before; a night scene
  /// keeps a little of it as the light that reaches everywhere indirectly).
  double ambient_level = 1.0;
  int lamps = 0;  ///< lamps placed under the ceiling by the scene builder
  LampKind lamp_kind = LampKind::kSpot;
  /// How strongly a lamp lights the floor directly below it, in units of the light that ambient
  /// level 1 gives a surface facing the directional light (lighting designers specify halls by
  /// the illuminance on the floor; 1.5 makes a bright pool under each lamp). A lamp's radiant
  /// intensity is this times its height above the floor squared, so the same value suits a
  /// 4 m room and a 10 m hall.
  double lamp_floor_level = 1.5;
  double spot_half_angle_deg = 30.0;  ///< a spot lamp's cone: full intensity inside ...
  double spot_edge_deg = 10.0;        ///< ... falling smoothly to 0 over this much more
  double lamp_below_ceiling_m = 0.6;  ///< lamps hang this far under the ceiling
  /// Radiance of a lamp's own emitting face (in surface radiance units, 1 = a white surface in
  /// full ambient light): real lamps in view saturate the sensor.
  double lamp_emission = 30.0;
  bool shadows = true;             ///< shadow rays from every lightmap texel to every lamp
  double lightmap_texel_m = 0.08;  ///< lamp light is baked per surface at this spacing
  std::vector<LightEvent> events;
  FlickerConfig flicker;
};

/// A placed lamp in the world.
struct Lamp {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  LampKind kind = LampKind::kSpot;
  double intensity = 1.0;
  Eigen::Vector3d axis = -Eigen::Vector3d::UnitZ();  ///< a spot's direction
  double cos_inner = 1.0, cos_outer = 0.0;           ///< a spot's cone (cosines of the angles)
  int phase = 0;                                     ///< supply phase 0, 1 or 2

  /// The cone factor in [0, 1] for a unit direction from the lamp (1 for a point lamp).
  double coneFactor(const Eigen::Vector3d& direction) const;
};

/// The level of every light over time (lamps 0..n-1, and the ambient light).
class LightSchedule {
 public:
  LightSchedule(const LightingConfig& config, const std::vector<Lamp>& lamps);

  /// Mean level of lamp `lamp` over the exposure [t0, t1] (simulation seconds), events and
  /// flicker included; a multiple of the lamp's rated output.
  double lampLevel(std::size_t lamp, double t0, double t1) const;
  /// Mean level of the ambient light over [t0, t1], a multiple of `ambient_level`.
  double ambientLevel(double t0, double t1) const;
  std::size_t lampCount() const { return lamp_phase_.size(); }
  /// True when nothing changes over time: every level is the same constant for any exposure.
  bool isConstant() const;

 private:
  /// Piecewise-linear level of one light: (time, level) breakpoints, constant beyond the ends.
  using Curve = std::vector<std::pair<double, double>>;
  static double evaluate(const Curve& curve, double t);
  double meanLevel(const Curve& curve, bool flickers, int phase, double t0, double t1) const;

  FlickerConfig flicker_;
  std::vector<Curve> lamp_curves_;
  std::vector<int> lamp_phase_;
  Curve ambient_curve_;
};

/// "point" / "spot".
std::string lampKindName(LampKind kind);

}  // namespace supervins::sim
