#include "supervins/sim/counter_rng.h"

#include <array>

namespace supervins::sim {

namespace {

// log(k!) exactly for small k, Stirling's series (error < 1e-12 for k >= 10) above.
double logFactorial(std::int64_t k) {
  static constexpr std::array<double, 10> kTable = {0.0,
                                                    0.0,
                                                    0.69314718055994530942,
                                                    1.79175946922805500081,
                                                    3.17805383034794561964,
                                                    4.78749174278204599425,
                                                    6.57925121201010099506,
                                                    8.52516136106541430017,
                                                    10.60460290274525022842,
                                                    12.80182748008146961121};
  if (k < 10) return kTable[static_cast<std::size_t>(k)];
  const double n = static_cast<double>(k);
  const double inv = 1.0 / n;
  const double inv2 = inv * inv;
  return n * std::log(n) - n + 0.5 * std::log(2.0 * std::numbers::pi * n) +
         inv * (1.0 / 12.0 - inv2 * (1.0 / 360.0 - inv2 / 1260.0));
}

}  // namespace

std::int64_t CounterRng::poisson(double mean) {
  if (!(mean > 0.0)) return 0;
  if (mean < 10.0) {
    const double u = uniform();
    double p = std::exp(-mean);
    double cumulative = p;
    std::int64_t k = 0;
    while (u > cumulative && k < 1000) {
      ++k;
      p *= mean / static_cast<double>(k);
      cumulative += p;
    }
    return k;
  }
  const double sqrt_mean = std::sqrt(mean);
  const double log_mean = std::log(mean);
  const double b = 0.931 + 2.53 * sqrt_mean;
  const double a = -0.059 + 0.02483 * b;
  const double inv_alpha = 1.1239 + 1.1328 / (b - 3.4);
  const double v_r = 0.9277 - 3.6224 / (b - 2.0);
  for (;;) {
    const double u = uniform() - 0.5;
    const double v = uniform();
    const double us = 0.5 - std::abs(u);
    const auto k = static_cast<std::int64_t>(std::floor((2.0 * a / us + b) * u + mean + 0.43));
    if (us >= 0.07 && v <= v_r) return k;
    if (k < 0 || (us < 0.013 && v > us)) continue;
    if (std::log(v) + std::log(inv_alpha) - std::log(a / (us * us) + b) <=
        -mean + static_cast<double>(k) * log_mean - logFactorial(k))
      return k;
  }
}

}  // namespace supervins::sim
