// The float atan2 approximation the SIMD kernels use, as one scalar function, so kernel tails
// and the vector body compute the same thing. Odd minimax polynomial of degree 11 on [0, 1]
// (max error 1.8e-6 rad), folded to the full circle by octant.
#pragma once

#include <cmath>

namespace fringe::decode::detail {

constexpr float kAtanC0 = 0.99997726f;
constexpr float kAtanC1 = -0.33262347f;
constexpr float kAtanC2 = 0.19354346f;
constexpr float kAtanC3 = -0.11643287f;
constexpr float kAtanC4 = 0.05265332f;
constexpr float kAtanC5 = -0.01172120f;
constexpr float kPi = 3.14159265358979f;
constexpr float kHalfPi = 1.57079632679490f;

inline float atan2Approx(float y, float x) {
  const float ax = std::fabs(x);
  const float ay = std::fabs(y);
  const float hi = ax > ay ? ax : ay;
  const float lo = ax > ay ? ay : ax;
  const float t = lo / (hi > 1e-30f ? hi : 1e-30f);
  const float t2 = t * t;
  float p = kAtanC5;
  p = p * t2 + kAtanC4;
  p = p * t2 + kAtanC3;
  p = p * t2 + kAtanC2;
  p = p * t2 + kAtanC1;
  p = p * t2 + kAtanC0;
  float a = p * t;
  if (ay > ax) a = kHalfPi - a;
  if (x < 0.0f) a = kPi - a;
  if (y < 0.0f) a = -a;
  return a;
}

}  // namespace fringe::decode::detail
