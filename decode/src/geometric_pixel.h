// One pixel of the geometric-constraint depth passes: the scalar definition, shared by
// geometricDepthReference / depthFromCoordinatesReference and the SIMD passes' row tails so
// each is written once.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "fringe/decode/geometric_depth.h"
#include "fringe/decode/types.h"

namespace fringe::decode::detail {

// kFromCoordinate = false: geometricDepthReference's pixel (t from the wrapped phase, the
// coordinate from t); true: depthFromCoordinatesReference's (t = u / P - base, valid for t in
// [-1e-3, 1.001]: outside it the cubic extrapolates, the coordinate lies outside the depth
// window). out.coordinate, where given, gets the coordinate where a depth exists, NaN elsewhere.
template <bool kFromCoordinate>
inline void depthPixel(const GeometricDepthTable& table, int x, int y, ImageView<const float> input,
                       ImageView<const float> modulation, ImageView<const uint8_t> texture,
                       const GeometricDepthOutputs& out, GeometricDepthStats& stats) {
  uint8_t& state = out.state.at(x, y);
  float z = std::numeric_limits<float>::quiet_NaN(), u = z, confidence = 0.0f;
  if (state == 0) {
    const float g = table.base.at(x, y);
    float t = 0.0f, coordinate = 0.0f;
    bool in_window = false;
    if constexpr (kFromCoordinate) {
      coordinate = input.at(x, y);
      t = coordinate * (1.0f / table.period) - g;
      in_window = t >= -1e-3f && t <= 1.001f;
    } else {
      const float v = -input.at(x, y) * float(1.0 / (2.0 * std::numbers::pi)) - g;
      t = v - std::floor(v);
      coordinate = (g + t) * table.period;
      in_window = coordinate >= table.coordinate_min && coordinate <= table.coordinate_max;
    }
    const float inverse = table.c0.at(x, y) +
                          t * (table.c1.at(x, y) + t * (table.c2.at(x, y) + t * table.c3.at(x, y)));
    const float depth = 1.0f / inverse;
    if (in_window && depth >= table.z_min && depth <= table.z_max) {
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
  if (!out.coordinate.empty()) out.coordinate.at(x, y) = u;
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
