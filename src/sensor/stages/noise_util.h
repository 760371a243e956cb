#pragma once
// Normal and Poisson variates from the counter-based generator: the k-th draw of a process is
// random_uniform(seed, stream, a, b, (c << 8) | k), so each pixel, tap and frame has its own
// sequence whatever the thread count.
#include <cmath>
#include <cstdint>

#include "tof/core/random.h"

namespace tof {

struct NoiseKey {
  uint64_t seed, stream, a, b, c;
  double uniform(uint64_t k) const {
    // Never exactly 0, so that logarithms stay finite.
    return (double(random_bits(seed, stream, a, b, (c << 8) | k) >> 11) + 0.5) * 0x1.0p-53;
  }
};

inline double standard_normal(const NoiseKey& key, uint64_t k = 0) {
  return std::sqrt(-2.0 * std::log(key.uniform(k))) * std::cos(2 * M_PI * key.uniform(k + 1));
}

// Exact (Knuth's product of uniforms) below a mean of 30; above, the normal approximation
// rounded to an integer, whose variance (mean + 1/12) is the Poisson one to 0.3%.
inline double poisson(const NoiseKey& key, double mean) {
  if (!(mean > 0)) return 0;
  if (mean < 30) {
    const double limit = std::exp(-mean);
    double product = key.uniform(2);
    int k = 0;
    while (product > limit && k < 200) product *= key.uniform(uint64_t(3 + k++));
    return k;
  }
  return std::max(0.0, std::round(mean + std::sqrt(mean) * standard_normal(key, 0)));
}

}  // namespace tof
