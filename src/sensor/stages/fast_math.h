#pragma once
// Branch-free float approximations for the stages' vector loops (they inline into each
// target_clones variant).

namespace tof {

// cos(2 pi r) for r in [-1/2, 1/2]: the Taylor series of cos to degree 16, error below
// 1.5e-7 over the range.
inline float cos_two_pi(float r) {
  const float x = 6.28318530717958647692f * r, x2 = x * x;
  float c = 1.0f / 20922789888000.0f;  // 1 / 16!
  c = c * x2 - 1.0f / 87178291200.0f;
  c = c * x2 + 1.0f / 479001600.0f;
  c = c * x2 - 1.0f / 3628800.0f;
  c = c * x2 + 1.0f / 40320.0f;
  c = c * x2 - 1.0f / 720.0f;
  c = c * x2 + 1.0f / 24.0f;
  c = c * x2 - 0.5f;
  return c * x2 + 1.0f;
}

}  // namespace tof
