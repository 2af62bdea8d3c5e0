// The offline and per-frame three-phase decoder: wrapped phase -> mask -> quality ranking ->
// unwrapping -> seed-model depth -> point cloud, with buffers owned and reused across calls.
//
// Threading: a ThreePhaseDecoder is used by one thread at a time. Ownership: the decoder owns
// every output image; result() borrows them until the next decode() call or destruction.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "fringe/core/image.h"
#include "fringe/core/result.h"
#include "fringe/decode/depth.h"
#include "fringe/decode/quality.h"
#include "fringe/decode/types.h"
#include "fringe/decode/unwrap.h"
#include "fringe/decode/wrapped_phase.h"

namespace fringe::decode {

struct DecodeOptions {
  float noise_threshold = 8.0f;  // minimum fringe amplitude B, 8-bit grey levels (16-bit scaled)
  // Samples at or above this level (native units) mark the pixel saturated; unset: the maximum
  // code of the bit depth (255, 1023, 4095 or 65535).
  std::optional<float> saturation_level;
  std::optional<FringeOrientation> orientation;  // unset: detect
  std::optional<ShiftDirection> direction;       // unset: detect
  int erode_pixels = 0;                          // erosion radius for ragged mask edges, 0..16
  UnwrapOptions unwrap;
  double zscale = 130.0;  // seed model, see depth.h
  double zskew = 24.0;

  std::vector<std::string> check() const;
};

struct DecodeTimings {
  double wrap_ms = 0, analyse_ms = 0, quality_ms = 0, unwrap_ms = 0, depth_ms = 0, total_ms = 0;
};

struct DecodeResult {
  int width = 0;
  int height = 0;
  Image<float> wrapped;     // radians, [-pi, pi]
  Image<float> modulation;  // fringe amplitude B, 8-bit grey levels
  Image<uint8_t> texture;   // scene fully lit, 8-bit
  Image<uint8_t> state;     // pixel_state codes after decoding
  Image<float> unwrapped;   // radians; NaN where there is no phase
  Image<float> depth;       // seed-model depth; NaN where there is no phase
  std::vector<CloudPoint> cloud_storage;  // room for every pixel; first cloud_size are valid
  std::size_t cloud_size = 0;
  FringeOrientation orientation = FringeOrientation::kVertical;
  ShiftDirection direction = ShiftDirection::kForward;
  bool orientation_detected = false;
  bool direction_detected = false;
  WrapStats wrap_stats;
  UnwrapStats unwrap_stats;
  DecodeTimings timings;
};

class ThreePhaseDecoder {
 public:
  // `options` must pass check(); the CLI and callers validate first.
  explicit ThreePhaseDecoder(DecodeOptions options);

  // Decodes one triplet. `rgb` (optional, interleaved, width*3 bytes a row) colours the cloud.
  // Fails with kBadInput for mismatched or empty frames and for frames with no fringe above
  // the noise threshold; the previous result is then unspecified.
  Status decode(const FrameTriplet<uint8_t>& frames, const uint8_t* rgb = nullptr);
  // 16-bit frames holding `bit_depth` significant bits (10, 12 or 16).
  Status decode(const FrameTriplet<uint16_t>& frames, int bit_depth, const uint8_t* rgb = nullptr);

  const DecodeResult& result() const { return result_; }
  const DecodeOptions& options() const { return options_; }

 private:
  template <typename T>
  Status decodeImpl(const FrameTriplet<T>& frames, float max_value, const uint8_t* rgb);

  DecodeOptions options_;
  DecodeResult result_;
  PhaseUnwrapper unwrapper_;
  Image<uint8_t> scratch_;
};

}  // namespace fringe::decode
