// Uncalibrated depth with the seed's (ThreePhase) model, so its users' settings carry over:
//
//   depth = (phase_cycles - plane_phase) * zscale,  plane_phase = 0.5 - (c - N/2) / zskew
//
// phase_cycles is the unwrapped phase in turns (radians / 2 pi); c is the pixel row y and N the
// image height for horizontal fringes (the seed's portrait set-up), the column x and width for
// vertical fringes. zskew = 0 drops the plane term. Point clouds put the image centre at the
// origin with y up, so viewers show the subject the right way up:
//   x = column - W/2,  y = H/2 - row,  z = depth.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "fringe/core/image.h"
#include "fringe/decode/types.h"

namespace fringe::decode {

struct SeedDepthModel {
  double zscale = 130.0;  // depth units per fringe period of phase
  double zskew = 24.0;    // pixels per period of the reference plane's phase; 0: no plane term
  FringeOrientation orientation = FringeOrientation::kHorizontal;
  std::vector<std::string> check() const;
};

struct CloudPoint {
  float x, y, z;
  uint8_t r, g, b, pad;
};

// Writes depth for unwrapped pixels (NaN elsewhere), sets `unwrapped` to NaN where the pixel
// has no phase, and packs one CloudPoint per unwrapped pixel into `cloud` (room for every
// pixel, caller-owned), coloured from `rgb` (interleaved, width*3 bytes per row) when given,
// else from the grey `texture`. Returns the number of points. computeSeedDepthReference is the
// scalar definition; computeSeedDepth the SIMD path (equal within float rounding).
std::size_t computeSeedDepthReference(ImageView<float> unwrapped, ImageView<const uint8_t> state,
                                      ImageView<const uint8_t> texture, const uint8_t* rgb,
                                      const SeedDepthModel& model, ImageView<float> depth,
                                      CloudPoint* cloud);
std::size_t computeSeedDepth(ImageView<float> unwrapped, ImageView<const uint8_t> state,
                             ImageView<const uint8_t> texture, const uint8_t* rgb,
                             const SeedDepthModel& model, ImageView<float> depth,
                             CloudPoint* cloud);

}  // namespace fringe::decode
