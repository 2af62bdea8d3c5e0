// The per-pixel badness of quality.h as scalar functions, shared by the reference pass and the
// SIMD kernel's row ends so both compute the same thing.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>

#include "fringe/decode/quality.h"
#include "fringe/decode/types.h"

namespace fringe::decode::detail {

constexpr float kTwoPi = float(2.0 * std::numbers::pi);
constexpr float kPi = float(std::numbers::pi);
constexpr float kMissingNeighbourCost = 1.0f;  // radians
constexpr float kNoiseCost = 2.45f;            // 3 sigma of phase noise at B = 1 grey level

inline bool isValid(uint8_t s) { return s <= pixel_state::kMaxBadness; }

// A difference of two wrapped phases (each in [-pi, pi]) brought into [-pi, pi].
inline float wrapToPi(float d) {
  if (d > kPi) return d - kTwoPi;
  if (d < -kPi) return d + kTwoPi;
  return d;
}

// Badness of valid pixel x of a row; wu/wd (su/sd) are the rows above/below or null.
inline uint8_t badnessAt(const float* w, const float* wu, const float* wd, const uint8_t* s,
                         const uint8_t* su, const uint8_t* sd, float b, int x, int width) {
  float cost = kNoiseCost / std::max(b, 1e-3f);
  if (x > 0 && x + 1 < width && isValid(s[x - 1]) && isValid(s[x + 1])) {
    cost += std::fabs(wrapToPi(w[x - 1] - w[x]) - wrapToPi(w[x] - w[x + 1]));
  } else {
    cost += kMissingNeighbourCost;
  }
  if (wu && wd && isValid(su[x]) && isValid(sd[x])) {
    cost += std::fabs(wrapToPi(wu[x] - w[x]) - wrapToPi(w[x] - wd[x]));
  } else {
    cost += kMissingNeighbourCost;
  }
  return uint8_t(std::min(cost * kBadnessStepsPerRadian, float(pixel_state::kMaxBadness)));
}

}  // namespace fringe::decode::detail
