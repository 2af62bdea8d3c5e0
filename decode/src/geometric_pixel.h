// One pixel of the geometric-constraint depth pass: the scalar definition, shared by
// geometricDepthReference and the SIMD pass's row tails so both are written once.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "fringe/decode/geometric_depth.h"
#include "fringe/decode/types.h"

namespace fringe::decode::detail {

inline void geometricPixel(const GeometricDepthTable& table, int x, int y,
                           ImageView<const float> phase, ImageView<const float> modulation,
                           ImageView<const uint8_t> texture, const GeometricDepthOutputs& out,
                           GeometricDepthStats& stats) {
  uint8_t& state = out.state.at(x, y);
  float z = std::numeric_limits<float>::quiet_NaN(), u = z, confidence = 0.0f;
  if (state == 0) {
    const float g = table.base.at(x, y);
    const float v = -phase.at(x, y) * float(1.0 / (2.0 * std::numbers::pi)) - g;
    const float t = v - std::floor(v);
    const float inverse = table.c0.at(x, y) +
                          t * (table.c1.at(x, y) + t * (table.c2.at(x, y) + t * table.c3.at(x, y)));
    const float depth = 1.0f / inverse;
    const float coordinate = (g + t) * table.period;
    if (depth >= table.z_min && depth <= table.z_max && coordinate >= table.coordinate_min &&
        coordinate <= table.coordinate_max) {
      z = depth;
      u = coordinate;
      confidence = std::min(1.0f, modulation.at(x, y) * (1.0f / 127.5f));
      state = pixel_state::kUnwrapped;
    } else {
      state = pixel_state::kRemoved;
      ++stats.rejected;
    }
  }
  out.depth.at(x, y) = z;
  out.coordinate.at(x, y) = u;
  out.x.at(x, y) = z * table.ray_x.at(x, y);
  out.y.at(x, y) = z * table.ray_y.at(x, y);
  out.confidence.at(x, y) = confidence;
  if (state == pixel_state::kUnwrapped) {
    CloudPoint& p = out.cloud[stats.points++];
    p.x = out.x.at(x, y);
    p.y = out.y.at(x, y);
    p.z = z;
    p.r = p.g = p.b = texture.at(x, y);
    p.pad = 0;
  }
}

// One pixel of depthFromCoordinates: the same cubic, entered with t = u / P - base (no wrap),
// valid for t in [-1e-3, 1.001] (outside it the cubic extrapolates: the coordinate lies
// outside the depth window). out.coordinate, where given, gets u where a depth exists.
inline void coordinatePixel(const GeometricDepthTable& table, int x, int y,
                            ImageView<const float> coordinate, ImageView<const float> modulation,
                            ImageView<const uint8_t> texture, const GeometricDepthOutputs& out,
                            GeometricDepthStats& stats) {
  uint8_t& state = out.state.at(x, y);
  const float u = coordinate.at(x, y);
  float z = std::numeric_limits<float>::quiet_NaN(), confidence = 0.0f;
  if (state == 0) {
    const float t = u * (1.0f / table.period) - table.base.at(x, y);
    const float depth =
        1.0f / (table.c0.at(x, y) +
                t * (table.c1.at(x, y) + t * (table.c2.at(x, y) + t * table.c3.at(x, y))));
    if (t >= -1e-3f && t <= 1.001f && depth >= table.z_min && depth <= table.z_max) {
      z = depth;
      confidence = std::min(1.0f, modulation.at(x, y) * (1.0f / 127.5f));
      state = pixel_state::kUnwrapped;
    } else {
      state = pixel_state::kRemoved;
      ++stats.rejected;
    }
  }
  out.depth.at(x, y) = z;
  if (!out.coordinate.empty()) out.coordinate.at(x, y) = std::isfinite(z) ? u : z;
  out.x.at(x, y) = z * table.ray_x.at(x, y);
  out.y.at(x, y) = z * table.ray_y.at(x, y);
  out.confidence.at(x, y) = confidence;
  if (state == pixel_state::kUnwrapped) {
    CloudPoint& p = out.cloud[stats.points++];
    p.x = out.x.at(x, y);
    p.y = out.y.at(x, y);
    p.z = z;
    p.r = p.g = p.b = texture.at(x, y);
    p.pad = 0;
  }
}

}  // namespace fringe::decode::detail
