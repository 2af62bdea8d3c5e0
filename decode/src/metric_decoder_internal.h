// Constants the MetricDecoder's source files share (private to decode/).
#pragma once

#include <limits>
#include <numbers>

namespace fringe::decode::detail {

inline constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
inline constexpr double kTwoPi = 2.0 * std::numbers::pi;
inline constexpr float kMinusInverseTwoPi = float(-1.0 / (2.0 * std::numbers::pi));  // phase -> fringes
// Tracked method: the most a pixel's coordinate may move between frames, in fringes (0.3 of a
// 20 px period: 6 px a frame, 360 px/s at 60 fps).
inline constexpr double kMaxTrackedShift = 0.3;

}  // namespace fringe::decode::detail
