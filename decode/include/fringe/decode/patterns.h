// Three-phase sinusoidal fringe patterns for the projector.
//
// Pattern k (k = 0, 1, 2) is I_k(u) = 0.5 + 0.5 cos(2 pi u / period - (k - 1) 2 pi / 3), where u is
// the projector column (vertical fringes) or row (horizontal fringes). This is the seed's
// (ThreePhase's) pattern set: decoding frames captured in this order with the seed's formula
// gives the phase -2 pi u / period (mod 2 pi), which falls along u; that sign is kept so
// ThreePhase users' zscale and zskew carry over unchanged.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "fringe/core/image.h"
#include "fringe/core/result.h"
#include "fringe/decode/types.h"

namespace fringe::decode {

struct PatternOptions {
  int width = 1024;   // projector width, pixels
  int height = 768;   // projector height, pixels
  double period = 32.0;  // fringe period, projector pixels (>= 3)
  FringeOrientation orientation = FringeOrientation::kVertical;
  // Projector gamma to pre-compensate: the pattern is written as I^(1/gamma) so a projector
  // with this response emits a true sinusoid. 1.0 leaves the pattern linear.
  double gamma = 1.0;
  int bit_depth = 8;  // 8 or 16 bits per pattern pixel

  // Every problem at once, one per line; empty when the options are usable.
  std::vector<std::string> check() const;
};

// Pattern values in [0, 1] before quantisation; used by generation and by tests.
double patternIntensity(const PatternOptions& options, int step, double x, double y);

// Generates the three patterns at 8 bits (bit_depth 8) as 8-bit images.
Result<std::array<Image<uint8_t>, 3>> generateThreePhasePatterns8(const PatternOptions& options);
// Same at 16 bits.
Result<std::array<Image<uint16_t>, 3>> generateThreePhasePatterns16(const PatternOptions& options);

}  // namespace fringe::decode
