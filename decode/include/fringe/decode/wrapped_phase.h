// Wrapped phase, fringe amplitude (modulation) and texture from three phase-shifted frames.
//
// For frames I1, I2, I3 with shifts -2pi/3, 0, +2pi/3 (the seed's formula):
//   phase      = atan2(sqrt(3) (I1 - I3), 2 I2 - I1 - I3)          radians, in [-pi, pi]
//   modulation = sqrt(3 (I1 - I3)^2 + (2 I2 - I1 - I3)^2) / 3      fringe amplitude B
//   texture    = (I1 + I2 + I3) / 3 + B                            the scene fully lit
// Modulation and texture are on the 8-bit scale whatever the input depth (16-bit input is
// scaled by 255/65535), so one noise threshold serves every camera.
//
// wrapPhaseReference is the definition (double precision, scalar). wrapPhase is the fast path
// (SIMD, dispatched at run time to the best compiled target: AVX-512, AVX2, SSE4 on x86, NEON
// on ARM); it agrees with the reference to 1e-4 rad in phase (tested on every target).
#pragma once

#include <array>
#include <cstdint>

#include "fringe/core/image.h"

namespace fringe::decode {

struct WrapParams {
  float noise_threshold = 8.0f;     // minimum fringe amplitude B, 8-bit grey levels
  float saturation_level = 255.0f;  // native units; a sample at or above it saturates the pixel
  float to_8bit = 1.0f;             // native units to the 8-bit scale (255 / maximum value)
};

// Caller-owned outputs, all the size of the frames; wrapPhase only writes through them.
struct WrapOutputs {
  ImageView<float> phase;
  ImageView<float> modulation;
  ImageView<uint8_t> texture;
  ImageView<uint8_t> state;  // pixel_state codes: 0, kSaturated or kDark
};

struct WrapStats {
  uint64_t saturated = 0;
  uint64_t dark = 0;
  float max_modulation = 0.0f;
};

template <typename T>
using FrameTriplet = std::array<ImageView<const T>, 3>;

WrapStats wrapPhaseReference(const FrameTriplet<uint8_t>& frames, const WrapParams& params,
                             const WrapOutputs& out);
WrapStats wrapPhaseReference(const FrameTriplet<uint16_t>& frames, const WrapParams& params,
                             const WrapOutputs& out);

WrapStats wrapPhase(const FrameTriplet<uint8_t>& frames, const WrapParams& params,
                    const WrapOutputs& out);
WrapStats wrapPhase(const FrameTriplet<uint16_t>& frames, const WrapParams& params,
                    const WrapOutputs& out);

}  // namespace fringe::decode
