// The depth-step test's scalar definition (step_kernels.h); its SIMD path is step_simd.cpp.
#include <algorithm>
#include <cmath>

#include "fringe/decode/types.h"
#include "step_kernels.h"

namespace fringe::decode {

namespace detail {

namespace {

// Whether the step between two unwrapped neighbours i and n (phase u, amplitude b, mean
// brightness a) is a depth step; u_before / u_after: the phase one further on either side along
// the same line, where those pixels are unwrapped.
inline bool stepSuspect(float ui, float un, float bi, float bn, float ai, float an, bool before, float u_before,
                        bool after, float u_after) {
  if (brightnessStep(ai, an, bi, bn)) return true;
  const float step = un - ui;
  if (!before && !after) return std::fabs(step) > kStepLargest;
  float expected = 0.0f;
  if (before && after)
    expected = 0.5f * ((ui - u_before) + (u_after - un));
  else
    expected = before ? ui - u_before : u_after - un;
  return std::fabs(step - expected) > kStepSlopeChange;
}

}  // namespace

int findStepsReference(const StepRow& row, int x_begin, int x_end, uint8_t* suspect) {
  constexpr uint8_t kU = pixel_state::kUnwrapped;
  const int w = row.width;
  int found = 0;
  for (int x = x_begin; x < x_end; ++x) {
    suspect[x] = 0;
    if (row.state[x] != kU) continue;
    // The fringes' mean brightness A = texture - B (the marker stripe lowers B, never A).
    const float a = float(row.texture[x]) - row.b[x];
    if (x + 1 < w && row.state[x + 1] == kU) {
      const bool before = x > 0 && row.state[x - 1] == kU, after = x + 2 < w && row.state[x + 2] == kU;
      if (stepSuspect(row.u[x], row.u[x + 1], row.b[x], row.b[x + 1], a, float(row.texture[x + 1]) - row.b[x + 1],
                      before, before ? row.u[x - 1] : 0.0f, after, after ? row.u[x + 2] : 0.0f)) {
        suspect[x] |= 1;
      }
    }
    if (row.state_below != nullptr && row.state_below[x] == kU) {
      const bool before = row.state_above != nullptr && row.state_above[x] == kU;
      const bool after = row.state_two_below != nullptr && row.state_two_below[x] == kU;
      if (stepSuspect(row.u[x], row.u_below[x], row.b[x], row.b_below[x], a,
                      float(row.texture_below[x]) - row.b_below[x], before, before ? row.u_above[x] : 0.0f, after,
                      after ? row.u_two_below[x] : 0.0f)) {
        suspect[x] |= 2;
      }
    }
    found += suspect[x] != 0;
  }
  return found;
}

}  // namespace detail

}  // namespace fringe::decode
