#pragma once
// Normal and Poisson variates from the counter-based generator. A NoiseStream fixes
// (seed, process, frame, phase image and tap); its k-th draw for pixel p is SplitMix64's
// finaliser of prefix + (p << 8 | k) x golden gamma, so each pixel, tap and frame has its own
// sequence whatever the thread count, at one mix per draw.
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "tof/core/random.h"
#include "fast_math.h"

namespace tof {

struct NoiseStream {
  uint64_t prefix;
  NoiseStream(uint64_t seed, RandomStream stream, uint64_t frame, uint64_t image_and_tap)
      : prefix(random_bits(seed, uint64_t(stream), frame, image_and_tap)) {}
  // Uniform in (0, 1): never exactly 0, so that logarithms stay finite.
  double uniform(uint64_t pixel, uint64_t k) const {
    return (double(mix64(prefix + ((pixel << 8) | k) * 0x9E3779B97F4A7C15ull) >> 11) + 0.5) * 0x1.0p-53;
  }
};

// Box-Muller in float: its 24-bit resolution is far below any noise level of interest.
inline double standard_normal(const NoiseStream& s, uint64_t pixel, uint64_t k = 0) {
  const float u1 = float(s.uniform(pixel, k)), u2 = float(s.uniform(pixel, k + 1));
  return std::sqrt(-2.0f * std::log(std::max(u1, 1e-38f))) * std::cos(6.28318530717958647692f * u2);
}

// Standard normal variates for pixels first .. first + n - 1 of a stream (draws 0 and 1 of
// each), as a loop the compiler vectorises: two 24-bit uniforms from the counter hash, then
// Box-Muller with a polynomial log (atanh series on the mantissa, 1e-7
// relative) and cosine (Taylor to degree 16). Used by the normal approximation of large
// Poisson means, where 24 bits are plenty.
inline void normal_variates(uint64_t prefix, size_t first, int n, float* __restrict z) {
  for (int i = 0; i < n; ++i) {
    const uint64_t p = first + uint64_t(i);
    const uint64_t a = mix64(prefix + ((p << 8) | 0) * 0x9E3779B97F4A7C15ull);
    const uint64_t b = mix64(prefix + ((p << 8) | 1) * 0x9E3779B97F4A7C15ull);
    const float u1 = (float(uint32_t(a >> 40)) + 0.5f) * 0x1p-24f;  // (0, 1)
    const float u2 = float(uint32_t(b >> 40)) * 0x1p-24f - 0.5f;    // [-1/2, 1/2)
    // log(u1) = e ln 2 + log(m), m in [1, 2): log(m) = 2 atanh((m - 1) / (m + 1)).
    const uint32_t bits = __builtin_bit_cast(uint32_t, u1);
    const float e = float(int((bits >> 23) & 0xff) - 127);
    const float m = __builtin_bit_cast(float, (bits & 0x7fffffu) | 0x3f800000u);
    const float t = (m - 1.0f) / (m + 1.0f), t2 = t * t;
    const float log_m =
        2.0f * t * (1.0f + t2 * (1.0f / 3 + t2 * (1.0f / 5 + t2 * (1.0f / 7 + t2 * (1.0f / 9 + t2 / 11)))));
    const float log_u1 = e * 0.69314718055994531f + log_m;
    // u2 uniform in [-1/2, 1/2): cos(2 pi u2) has the distribution Box-Muller needs.
    z[i] = std::sqrt(-2.0f * log_u1) * cos_two_pi(u2);
  }
}

// Exact (inverting the cumulative distribution) below a mean of 30; above, the normal
// approximation rounded to an integer, whose variance (mean + 1/12) is the Poisson one to 0.3%.
inline double poisson(const NoiseStream& s, uint64_t pixel, double mean) {
  if (!(mean > 0)) return 0;
  if (mean < 30) {
    // Exact, by inversion: the smallest k whose cumulative probability reaches one uniform
    // (one hash per draw, where multiplying uniforms needed one per count).
    const double u = s.uniform(pixel, 2);
    double p = std::exp(-mean), cdf = p;
    int k = 0;
    while (u > cdf && k < 200) {
      ++k;
      p *= mean / k;
      cdf += p;
    }
    return k;
  }
  const double x = mean + std::sqrt(mean) * standard_normal(s, pixel, 0);
  return x > 0 ? double(int64_t(x + 0.5)) : 0.0;  // round half up, without a libm call
}

}  // namespace tof
