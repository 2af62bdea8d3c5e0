// The marker and tracked methods' depth-step test (MetricDecoder::separateDepthSteps drives it)
// per image row: the scalar definition (findStepsReference, step_kernels.cpp) and its SIMD
// path (step_simd.cpp, per Highway target), tested against each other on every target
// (tests/decode/test_step_kernels.cpp). Internal to fringe::decode. Neither allocates.
#pragma once

#include <cstdint>

#include "fringe/decode/pattern_set.h"

namespace fringe::decode::detail {

// A step between two unwrapped neighbours i -> n is a depth step when no smooth surface makes
// it: the fringes' mean brightness A = texture - B jumps by more than kStepBrightnessJump, their
// amplitude B by more than kStepAmplitudeJump (the marker stripe's own edges change B by
// 1 / kMarkerContrast), or the phase step departs by more than kStepSlopeChange from the steps
// either side of it along the same line (kStepLargest where neither side is unwrapped).
constexpr float kStepSlopeChange = 1.0f;                       // rad per pixel
constexpr float kStepLargest = 0.5f * 3.14159265358979f;       // rad
constexpr float kStepBrightnessJump = 1.6f;                    // ratio
constexpr float kStepAmplitudeJump = float(1.25 / kMarkerContrast);

// The brightness criterion alone: the fringes' mean brightness of two neighbours jumps as on no
// smooth surface.
inline bool brightnessJump(float ai, float an) {
  const float low = ai < an ? ai : an, high = ai < an ? an : ai;
  return high > kStepBrightnessJump * (low > 1.0f ? low : 1.0f);
}

// The test's brightness criteria (they need no phase): the mean brightness a or the amplitude b
// of two neighbours jumps as on no smooth surface.
inline bool brightnessStep(float ai, float an, float bi, float bn) {
  const float b_low = bi < bn ? bi : bn, b_high = bi < bn ? bn : bi;
  return brightnessJump(ai, an) || b_high > kStepAmplitudeJump * (b_low > 0.5f ? b_low : 0.5f);
}

// Row y of the unwrapped phase u, amplitude b, texture and state, and the rows around it
// (null where the image has none).
struct StepRow {
  int width = 0;
  const float* u = nullptr;
  const float* b = nullptr;
  const uint8_t* texture = nullptr;
  const uint8_t* state = nullptr;
  const float* u_below = nullptr;  // row y + 1
  const float* b_below = nullptr;
  const uint8_t* texture_below = nullptr;
  const uint8_t* state_below = nullptr;
  const float* u_above = nullptr;  // row y - 1
  const uint8_t* state_above = nullptr;
  const float* u_two_below = nullptr;  // row y + 2
  const uint8_t* state_two_below = nullptr;
};

// For x in [x_begin, x_end): suspect[x] = 1 if the step x -> x + 1 is a depth step, + 2 if
// the step (x, y) -> (x, y + 1) is (both pixels kUnwrapped, each inside the image); returns how
// many x have a nonzero entry.
int findStepsReference(const StepRow& row, int x_begin, int x_end, uint8_t* suspect);
int findSteps(const StepRow& row, uint8_t* suspect);  // the whole row

}  // namespace fringe::decode::detail
