#include "supervins/sim/lighting.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace supervins::sim {

namespace {

/// Samples of one exposure for the mean level: a switch or a flicker period inside an exposure
/// is resolved to 1/128 of the exposure.
constexpr int kExposureSamples = 128;

double smoothstep(double edge0, double edge1, double x) {
  if (edge1 <= edge0) return x >= edge1 ? 1.0 : 0.0;
  const double t = std::clamp((x - edge0) / (edge1 - edge0), 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

}  // namespace

double Lamp::coneFactor(const Eigen::Vector3d& direction) const {
  if (kind == LampKind::kPoint) return 1.0;
  return smoothstep(cos_outer, cos_inner, axis.dot(direction));
}

std::string lampKindName(LampKind kind) {
  return kind == LampKind::kPoint ? "point" : "spot";
}

LightSchedule::LightSchedule(const LightingConfig& config, const std::vector<Lamp>& lamps) : flicker_(config.flicker) {
  std::vector<LightEvent> events = config.events;
  std::stable_sort(events.begin(), events.end(),
                   [](const LightEvent& a, const LightEvent& b) { return a.time_s < b.time_s; });
  auto build = [&](auto&& applies) {
    Curve curve = {{-1e300, 1.0}};
    for (const LightEvent& e : events) {
      if (!applies(e)) continue;
      const double before = evaluate(curve, e.time_s);
      // A new event interrupts a ramp still in progress: drop breakpoints after its start.
      while (curve.size() > 1 && curve.back().first > e.time_s) curve.pop_back();
      curve.emplace_back(e.time_s, before);
      curve.emplace_back(e.time_s + e.ramp_s, e.level);
    }
    return curve;
  };
  for (std::size_t i = 0; i < lamps.size(); ++i) {
    const int index = static_cast<int>(i);
    lamp_curves_.push_back(
        build([index](const LightEvent& e) { return e.light == index || e.light == LightEvent::kAllLamps; }));
    lamp_phase_.push_back(lamps[i].phase);
  }
  ambient_curve_ = build([](const LightEvent& e) { return e.light == LightEvent::kAmbient; });
}

double LightSchedule::evaluate(const Curve& curve, double t) {
  // The last breakpoint at or before t decides (a switch: two breakpoints at one time, the
  // later one wins); between two breakpoints the level is linear.
  std::size_t k = 0;
  while (k + 1 < curve.size() && curve[k + 1].first <= t) ++k;
  if (k + 1 == curve.size()) return curve[k].second;
  const auto& [ta, la] = curve[k];
  const auto& [tb, lb] = curve[k + 1];
  if (tb <= ta) return lb;
  return la + (lb - la) * (t - ta) / (tb - ta);
}

double LightSchedule::meanLevel(const Curve& curve, bool flickers, int phase, double t0, double t1) const {
  const bool flat = curve.size() == 1;
  const bool flicker = flickers && flicker_.depth > 0.0;
  if (flat && !flicker) return curve.front().second;
  const double phase_rad = flicker_.three_phase ? 4.0 * std::numbers::pi / 3.0 * static_cast<double>(phase % 3) : 0.0;
  const double omega = 2.0 * std::numbers::pi * flicker_.frequency_hz;
  double sum = 0.0;
  for (int k = 0; k < kExposureSamples; ++k) {
    const double t = t0 + (t1 - t0) * (k + 0.5) / kExposureSamples;
    double level = flat ? curve.front().second : evaluate(curve, t);
    if (flicker) level *= 1.0 + flicker_.depth * std::cos(omega * t + phase_rad);
    sum += level;
  }
  return sum / kExposureSamples;
}

double LightSchedule::lampLevel(std::size_t lamp, double t0, double t1) const {
  return meanLevel(lamp_curves_.at(lamp), true, lamp_phase_[lamp], t0, t1);
}

double LightSchedule::ambientLevel(double t0, double t1) const {
  return meanLevel(ambient_curve_, flicker_.ambient, 0, t0, t1);
}

bool LightSchedule::isConstant() const {
  if (flicker_.depth > 0.0 && (flicker_.ambient || !lamp_curves_.empty())) return false;
  if (ambient_curve_.size() > 1) return false;
  return std::all_of(lamp_curves_.begin(), lamp_curves_.end(), [](const Curve& c) { return c.size() == 1; });
}

}  // namespace supervins::sim
