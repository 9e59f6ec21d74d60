#pragma once
// Counter-based random numbers. A generator is a pure function of (seed, stream, index): each
// pixel of each image, and each IMU sample, draws from its own generator, so the output does not
// depend on how the work is split over threads and is byte-identical for a given seed. The
// std:: distributions are avoided on purpose: their algorithms are implementation-defined.

#include <cmath>
#include <cstdint>
#include <numbers>

namespace supervins::sim {

/// SplitMix64's finaliser: a bijective 64-bit mix with full avalanche.
constexpr std::uint64_t mix64(std::uint64_t x) {
  x ^= x >> 30;
  x *= 0xBF58476D1CE4E5B9ULL;
  x ^= x >> 27;
  x *= 0x94D049BB133111EBULL;
  x ^= x >> 31;
  return x;
}

/// Stream ids keep the sequences of different consumers apart.
enum class RandomStream : std::uint64_t {
  kImageNoise = 1,
  kImuNoise = 2,
  kInitialBias = 3,
  kScene = 4,
  kTexture = 5,
  // 6 is the sub-frame jitter (frame_renderer.cpp).
  kPaint = 7,      ///< paint textures
  kMaterials = 8,  ///< which surfaces are plain or specular
  kLamps = 9,      ///< lamp placement
};

class CounterRng {
 public:
  CounterRng(std::uint64_t seed, std::uint64_t stream, std::uint64_t index)
      : state_(mix64(mix64(mix64(seed + 0x9E3779B97F4A7C15ULL) ^ stream) ^ index)) {}
  CounterRng(std::uint64_t seed, RandomStream stream, std::uint64_t index)
      : CounterRng(seed, static_cast<std::uint64_t>(stream), index) {}

  std::uint64_t nextU64() {
    state_ += 0x9E3779B97F4A7C15ULL;
    return mix64(state_);
  }

  /// Uniform in the open interval (0, 1), 53 random bits.
  double uniform() { return (static_cast<double>(nextU64() >> 11) + 0.5) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  /// Integer uniform in [0, n).
  std::uint64_t below(std::uint64_t n) { return static_cast<std::uint64_t>(uniform() * static_cast<double>(n)); }

  /// Standard normal (Box-Muller). The pair's second value is kept for the next call and only
  /// computed if asked for: most generators here draw a single normal.
  double normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_radius_ * std::sin(spare_angle_);
    }
    spare_radius_ = std::sqrt(-2.0 * std::log(uniform()));
    spare_angle_ = 2.0 * std::numbers::pi * uniform();
    has_spare_ = true;
    return spare_radius_ * std::cos(spare_angle_);
  }

  /// Poisson-distributed count with the given mean: sequential inversion for small means and
  /// Hoermann's transformed rejection with squeeze (PTRS, 1993) above, both exact.
  std::int64_t poisson(double mean);

 private:
  std::uint64_t state_;
  double spare_radius_ = 0.0;
  double spare_angle_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace supervins::sim
