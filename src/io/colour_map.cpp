#include "tof/io/colour_map.h"

#include <algorithm>

namespace tof {

std::array<float, 3> turbo(float x) {
  x = std::clamp(x, 0.0f, 1.0f);
  const float x2 = x * x, x3 = x2 * x, x4 = x3 * x, x5 = x4 * x;
  auto poly = [&](float c0, float c1, float c2, float c3, float c4, float c5) {
    return std::clamp(c0 + c1 * x + c2 * x2 + c3 * x3 + c4 * x4 + c5 * x5, 0.0f, 1.0f);
  };
  return {poly(0.13572138f, 4.61539260f, -42.66032258f, 132.13108234f, -152.94239396f, 59.28637943f),
          poly(0.09140261f, 2.19418839f, 4.84296658f, -14.18503333f, 4.27729857f, 2.82956604f),
          poly(0.10667330f, 12.64194608f, -60.58204836f, 110.36276771f, -89.90310912f, 27.34824973f)};
}

std::array<float, 3> grey(float x) {
  x = std::clamp(x, 0.0f, 1.0f);
  return {x, x, x};
}

std::array<float, 3> diverging(float x) {
  x = std::clamp(x, 0.0f, 1.0f);
  // Linear in each half between blue (0.23, 0.30, 0.75), white and red (0.71, 0.02, 0.15).
  const std::array<float, 3> blue = {0.23f, 0.30f, 0.75f}, red = {0.71f, 0.02f, 0.15f};
  const bool upper = x > 0.5f;
  const float t = upper ? (x - 0.5f) * 2 : (0.5f - x) * 2;
  const auto& end = upper ? red : blue;
  return {1 + t * (end[0] - 1), 1 + t * (end[1] - 1), 1 + t * (end[2] - 1)};
}

}  // namespace tof
