// The seed depth model's per-row coefficients and the packing of one row's unwrapped pixels
// into CloudPoints, shared by the reference and SIMD depth passes so both are defined once.
#pragma once

#include <cstddef>
#include <cstdint>

#include "fringe/decode/depth.h"
#include "fringe/decode/types.h"

namespace fringe::decode::detail {

// depth(x, y) = (phase * per_radian - plane(x, y)) * zscale, with the reference plane written
// per row as plane = a + c * x (c = 0 for horizontal fringes, whose plane varies along y).
struct SeedPlane {
  float zscale, inv_skew, per_radian, half_w, half_h;
  bool vertical;
  SeedPlane(const SeedDepthModel& model, int width, int height)
      : zscale(float(model.zscale)),
        inv_skew(model.zskew == 0.0 ? 0.0f : float(1.0 / model.zskew)),
        per_radian(float(1.0 / (2.0 * 3.14159265358979323846))),
        half_w(0.5f * float(width)),
        half_h(0.5f * float(height)),
        vertical(model.orientation == FringeOrientation::kVertical) {}
  float a(int y) const {
    return vertical ? 0.5f + half_w * inv_skew : 0.5f - (float(y) - half_h) * inv_skew;
  }
  float c() const { return vertical ? -inv_skew : 0.0f; }
};

// Appends a point for every unwrapped pixel in [x_begin, x_end) of row `y`; `depth` is that
// row's depth, `rgb` the row's interleaved colour or null (then the grey `texture` is used).
// Returns the new count.
inline std::size_t packRange(const uint8_t* state, const float* depth, const uint8_t* texture,
                             const uint8_t* rgb, int width, int height, int y, int x_begin,
                             int x_end, CloudPoint* cloud, std::size_t count) {
  const float half_w = 0.5f * float(width);
  const float py = 0.5f * float(height) - float(y);
  for (int x = x_begin; x < x_end; ++x) {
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
