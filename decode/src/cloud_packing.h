// Packing one row's unwrapped pixels into CloudPoints, shared by the reference and SIMD depth
// passes so the cloud layout is defined once.
#pragma once

#include <cstddef>
#include <cstdint>

#include "fringe/decode/depth.h"
#include "fringe/decode/types.h"

namespace fringe::decode::detail {

// Appends a point for every unwrapped pixel of row `y`; `depth` is that row's depth, `rgb` the
// row's interleaved colour or null (then the grey `texture` is used). Returns the new count.
inline std::size_t packRow(const uint8_t* state, const float* depth, const uint8_t* texture,
                           const uint8_t* rgb, int width, int height, int y, CloudPoint* cloud,
                           std::size_t count) {
  const float half_w = 0.5f * float(width);
  const float py = 0.5f * float(height) - float(y);
  for (int x = 0; x < width; ++x) {
    if (state[x] != pixel_state::kUnwrapped) continue;
    CloudPoint& p = cloud[count++];
    p.x = float(x) - half_w;
    p.y = py;
    p.z = depth[x];
    if (rgb) {
      p.r = rgb[3 * x];
      p.g = rgb[3 * x + 1];
      p.b = rgb[3 * x + 2];
    } else {
      p.r = p.g = p.b = texture[x];
    }
    p.pad = 0;
  }
  return count;
}

}  // namespace fringe::decode::detail
