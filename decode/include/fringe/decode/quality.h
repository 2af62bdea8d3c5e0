// Per-pixel reliability for quality-guided unwrapping, fringe orientation and shift-direction
// detection, and mask erosion. Each works in place on the state byte (see types.h).
#pragma once

#include <array>
#include <cstdint>

#include "fringe/core/image.h"
#include "fringe/decode/types.h"

namespace fringe::decode {

// Ranks every valid pixel (state <= kMaxBadness) by badness, written into the state byte, and
// returns the index (y * width + x) of the first pixel of lowest badness, -1 if none is valid:
//   badness = |second difference of wrapped phase| along x + along y + 2.45 / B    [radians]
// quantised at 64 steps per radian and clipped to kMaxBadness. A second difference is blind to
// the fringe carrier (a steady phase ramp costs nothing), large across noise and phase
// discontinuities; 2.45 / B is three standard deviations of phase noise for one grey level
// of sensor noise at fringe amplitude B. A missing neighbour costs 1 radian, so region edges
// are unwrapped last. rankPixelQualityReference is the definition (scalar); rankPixelQuality
// the SIMD path, equal to it within one quantisation step.
constexpr float kBadnessStepsPerRadian = 64.0f;
int rankPixelQualityReference(ImageView<const float> phase, ImageView<const float> modulation,
                              ImageView<uint8_t> state);
int rankPixelQuality(ImageView<const float> phase, ImageView<const float> modulation,
                     ImageView<uint8_t> state);

struct FringeAnalysis {
  FringeOrientation orientation = FringeOrientation::kVertical;
  ShiftDirection direction = ShiftDirection::kForward;
  double period_pixels = 0.0;  // fringe period seen by the camera along the phase axis
  uint64_t samples = 0;        // pixel pairs the estimate rests on
};

// Looks at wrapped-phase differences between valid neighbours (every 4th row and column is
// enough) to tell which axis the phase varies along, and whether it falls along that axis
// (forward, the seed's order) or rises (frames given in reverse order).
FringeAnalysis analyseFringes(ImageView<const float> phase, ImageView<const uint8_t> state);

// Phase along the axis for a known orientation only.
ShiftDirection detectShiftDirection(ImageView<const float> phase, ImageView<const uint8_t> state,
                                    FringeOrientation orientation);

// Negates the phase in place: turns reverse-order frames into forward order.
void negatePhase(ImageView<float> phase);

// Marks valid pixels within `radius` (4-connected steps) of an invalid pixel or the image
// border as kRemoved. `scratch` is caller-owned, the size of the image.
void erodeValid(ImageView<uint8_t> state, int radius, ImageView<uint8_t> scratch);

}  // namespace fringe::decode
