// Constants the MetricDecoder's source files share (private to decode/).
#pragma once

#include <cstdint>
#include <limits>
#include <numbers>

namespace fringe::decode::detail {

inline constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
inline constexpr double kTwoPi = 2.0 * std::numbers::pi;
inline constexpr float kMinusInverseTwoPi = float(-1.0 / (2.0 * std::numbers::pi));  // phase -> fringes
// Tracked method: the most a pixel's coordinate may move between frames, in fringes (0.3 of a
// 20 px period: 6 px a frame, 360 px/s at 60 fps).
inline constexpr double kMaxTrackedShift = 0.3;
inline constexpr double kInverseTwoPi = 1.0 / (2.0 * std::numbers::pi);

// floor() for finite values well inside the integer range, without the library call the
// baseline x86-64 target makes of std::floor (no SSE4.1 rounding instruction): the per-pixel
// loops of the region passes use it.
inline int32_t floorToInt(float v) {
  const int32_t i = int32_t(v);
  return i - int32_t(float(i) > v);
}
inline int64_t floorToInt(double v) {
  const int64_t i = int64_t(v);
  return i - int64_t(double(i) > v);
}

}  // namespace fringe::decode::detail
