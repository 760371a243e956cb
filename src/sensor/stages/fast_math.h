#pragma once
// Branch-free approximations for the stages' vector loops (they inline into each
// target_clones variant).
#include <cmath>

namespace tof {

// The angle of (x, y) in [0, 2 pi), atan2(y, x) wrapped, in double without a library call:
// atan on [0, 1] reduced to |t| <= tan(pi/8) by atan(t) = pi/4 + atan((t - 1) / (t + 1)), there
// t P(t^2) with P a least-squares polynomial of degree 6 (error below 1e-11 rad). 0 for (0, 0).
inline double angle_of(double x, double y) {
  const double ax = std::fabs(x), ay = std::fabs(y);
  const double big = ax > ay ? ax : ay, small = ax > ay ? ay : ax;
  // Both sides of each choice are worked out, so that a loop of these has no branches.
  const double quotient = small / big;
  const double t = big > 0 ? quotient : 0.0;   // in [0, 1]
  const bool upper = t > 0.41421356237309503;  // tan(pi / 8)
  const double reduced = (t - 1) / (t + 1);
  const double r = upper ? reduced : t, s = r * r;
  double p = 0.04713015897531456;
  p = p * s - 0.08459119590708834;
  p = p * s + 0.1104105640563421;
  p = p * s - 0.14281639491614875;
  p = p * s + 0.19999885910359996;
  p = p * s - 0.3333333212813139;
  p = p * s + 0.9999999999791974;
  double a = r * p + (upper ? 0.78539816339744831 : 0.0);  // atan(small / big) in [0, pi/4]
  a = ay > ax ? 1.5707963267948966 - a : a;                // the first quadrant
  a = x < 0 ? 3.1415926535897932 - a : a;                  // upper half plane
  return y < 0 ? 6.2831853071795865 - a : a;               // [0, 2 pi)
}

// cos(2 pi r) for r in [-1/2, 1/2]: the Taylor series of cos to degree 16 (truncation below
// 1.5e-7), evaluated in float: within 5e-7 of the cosine over the range (tested).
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
