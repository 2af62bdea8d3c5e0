// Reliability ranking, fringe analysis and erosion over the state byte.
#include "fringe/decode/quality.h"

#include "quality_math.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>

namespace fringe::decode {
namespace {

using detail::isValid;
using detail::wrapToPi;

}  // namespace

int rankPixelQualityReference(ImageView<const float> phase, ImageView<const float> modulation,
                              ImageView<uint8_t> state) {
  const int width = phase.width();
  const int height = phase.height();
  int best = 256;
  int best_index = -1;
  for (int y = 0; y < height; ++y) {
    const float* wu = y > 0 ? phase.row(y - 1) : nullptr;
    const float* wd = y + 1 < height ? phase.row(y + 1) : nullptr;
    const uint8_t* su = y > 0 ? state.row(y - 1) : nullptr;
    const uint8_t* sd = y + 1 < height ? state.row(y + 1) : nullptr;
    uint8_t* s = state.row(y);
    for (int x = 0; x < width; ++x) {
      if (!isValid(s[x])) continue;
      const uint8_t q = detail::badnessAt(phase.row(y), wu, wd, s, su, sd, modulation.row(y)[x], x, width);
      s[x] = q;
      if (q < best) {
        best = q;
        best_index = y * width + x;
      }
    }
  }
  return best_index;
}

FringeAnalysis analyseFringes(ImageView<const float> phase, ImageView<const uint8_t> state) {
  double sum_dx = 0.0, sum_dy = 0.0, abs_dx = 0.0, abs_dy = 0.0;
  uint64_t nx = 0, ny = 0;
  for (int y = 0; y + 1 < phase.height(); y += 4) {
    const float* w = phase.row(y);
    const float* wd = phase.row(y + 1);
    const uint8_t* s = state.row(y);
    const uint8_t* sd = state.row(y + 1);
    for (int x = 0; x + 1 < phase.width(); x += 2) {
      if (!isValid(s[x])) continue;
      if (isValid(s[x + 1])) {
        const float d = wrapToPi(w[x + 1] - w[x]);
        sum_dx += d;
        abs_dx += std::fabs(d);
        ++nx;
      }
      if (isValid(sd[x])) {
        const float d = wrapToPi(wd[x] - w[x]);
        sum_dy += d;
        abs_dy += std::fabs(d);
        ++ny;
      }
    }
  }
  FringeAnalysis analysis;
  const double mean_abs_dx = nx ? abs_dx / double(nx) : 0.0;
  const double mean_abs_dy = ny ? abs_dy / double(ny) : 0.0;
  const bool vertical = mean_abs_dx >= mean_abs_dy;
  analysis.orientation = vertical ? FringeOrientation::kVertical : FringeOrientation::kHorizontal;
  const double mean_signed = vertical ? (nx ? sum_dx / double(nx) : 0.0)
                                      : (ny ? sum_dy / double(ny) : 0.0);
  analysis.direction = mean_signed <= 0.0 ? ShiftDirection::kForward : ShiftDirection::kReverse;
  analysis.period_pixels = std::fabs(mean_signed) > 1e-9 ? 2.0 * std::numbers::pi / std::fabs(mean_signed) : 0.0;
  analysis.samples = vertical ? nx : ny;
  return analysis;
}

ShiftDirection detectShiftDirection(ImageView<const float> phase, ImageView<const uint8_t> state,
                                    FringeOrientation orientation) {
  double sum = 0.0;
  const bool vertical = orientation == FringeOrientation::kVertical;
  for (int y = 0; y + 1 < phase.height(); y += 4) {
    const float* w = phase.row(y);
    const float* wd = phase.row(y + 1);
    const uint8_t* s = state.row(y);
    const uint8_t* sd = state.row(y + 1);
    for (int x = 0; x + 1 < phase.width(); x += 2) {
      if (!isValid(s[x])) continue;
      if (vertical && isValid(s[x + 1])) sum += wrapToPi(w[x + 1] - w[x]);
      if (!vertical && isValid(sd[x])) sum += wrapToPi(wd[x] - w[x]);
    }
  }
  return sum <= 0.0 ? ShiftDirection::kForward : ShiftDirection::kReverse;
}

void negatePhase(ImageView<float> phase) {
  for (int y = 0; y < phase.height(); ++y) {
    float* w = phase.row(y);
    for (int x = 0; x < phase.width(); ++x) w[x] = -w[x];
  }
}

void erodeValid(ImageView<uint8_t> state, int radius, ImageView<uint8_t> scratch) {
  const int width = state.width();
  const int height = state.height();
  for (int step = 0; step < radius; ++step) {
    for (int y = 0; y < height; ++y) std::memcpy(scratch.row(y), state.row(y), std::size_t(width));
    for (int y = 0; y < height; ++y) {
      const uint8_t* c = scratch.row(y);
      const uint8_t* u = y > 0 ? scratch.row(y - 1) : nullptr;
      const uint8_t* d = y + 1 < height ? scratch.row(y + 1) : nullptr;
      uint8_t* out = state.row(y);
      for (int x = 0; x < width; ++x) {
        if (!isValid(c[x])) continue;
        const bool edge = x == 0 || x + 1 == width || !u || !d || !isValid(c[x - 1]) ||
                          !isValid(c[x + 1]) || !isValid(u[x]) || !isValid(d[x]);
        if (edge) out[x] = pixel_state::kRemoved;
      }
    }
  }
}

}  // namespace fringe::decode
