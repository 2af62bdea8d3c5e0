// The definition of the wrapped-phase stage, in double precision. Slow on purpose: it is what
// every SIMD path is tested against.
#include <cmath>

#include "fringe/decode/types.h"
#include "fringe/decode/wrapped_phase.h"

namespace fringe::decode {
namespace {

template <typename T>
WrapStats reference(const FrameTriplet<T>& frames, const WrapParams& params,
                    const WrapOutputs& out) {
  WrapStats stats;
  const int width = frames[0].width();
  const int height = frames[0].height();
  for (int y = 0; y < height; ++y) {
    const T* r1 = frames[0].row(y);
    const T* r2 = frames[1].row(y);
    const T* r3 = frames[2].row(y);
    for (int x = 0; x < width; ++x) {
      const double i1 = r1[x];
      const double i2 = r2[x];
      const double i3 = r3[x];
      const double d1 = std::sqrt(3.0) * (i1 - i3);
      const double d2 = 2.0 * i2 - i1 - i3;
      const double b = std::sqrt(d1 * d1 + d2 * d2) / 3.0 * params.to_8bit;
      const double a = (i1 + i2 + i3) / 3.0 * params.to_8bit;
      out.phase.at(x, y) = float(std::atan2(d1, d2));
      out.modulation.at(x, y) = float(b);
      out.texture.at(x, y) = uint8_t(std::lround(std::fmin(std::fmax(a + b, 0.0), 255.0)));
      const double peak = std::fmax(i1, std::fmax(i2, i3));
      uint8_t state = 0;
      if (peak >= params.saturation_level) {
        state = pixel_state::kSaturated;
        ++stats.saturated;
      } else if (b < params.noise_threshold) {
        state = pixel_state::kDark;
        ++stats.dark;
      }
      out.state.at(x, y) = state;
      stats.max_modulation = std::fmax(stats.max_modulation, float(b));
    }
  }
  return stats;
}

}  // namespace

WrapStats wrapPhaseReference(const FrameTriplet<uint8_t>& frames, const WrapParams& params,
                             const WrapOutputs& out) {
  return reference(frames, params, out);
}

WrapStats wrapPhaseReference(const FrameTriplet<uint16_t>& frames, const WrapParams& params,
                             const WrapOutputs& out) {
  return reference(frames, params, out);
}

}  // namespace fringe::decode
