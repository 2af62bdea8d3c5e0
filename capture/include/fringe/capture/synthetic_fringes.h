// Synthetic three-phase captures with known phase: what a camera sees of a fringe pattern
// falling on a simple relief. The relief is given directly as a phase displacement (radians),
// the quantity the seed's uncalibrated model turns into depth, so tests can compare a decode
// against the truth pixel by pixel. Metric ray-cast scenes are the virtual rig's job.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "fringe/core/image.h"
#include "fringe/core/result.h"

namespace fringe::capture {

enum class SyntheticShape {
  kPlane,       // tilted plane filling the frame
  kSphere,      // spherical cap on a flat background, both lit
  kSteps,       // three terraces separated by sharp steps of 2 rad
  kTwoObjects,  // two separate caps on a dark background: two regions to unwrap
};
const char* toString(SyntheticShape shape);
Result<SyntheticShape> parseSyntheticShape(std::string_view name);

struct SyntheticOptions {
  int width = 640;
  int height = 480;
  double period_pixels = 24.0;   // fringe period on the camera image, pixels
  bool vertical_fringes = true;  // phase varies along x
  SyntheticShape shape = SyntheticShape::kSphere;
  double relief_radians = 12.0;  // peak phase displacement of the relief
  double ambient = 20.0;         // grey levels (8-bit scale) of light that is not the projector's
  double offset = 110.0;         // mean projector light on albedo 1, grey levels
  double amplitude = 90.0;       // fringe amplitude on albedo 1, grey levels
  double noise_sigma = 1.0;      // Gaussian sensor noise per sample, grey levels
  int bit_depth = 8;             // 8 or 16 (16: same scene scaled by 257)
  uint32_t seed = 1;             // noise seed; the same seed gives the same frames
  std::vector<std::string> check() const;
};

struct SyntheticCapture {
  std::array<Image<uint8_t>, 3> frames8;    // bit_depth 8
  std::array<Image<uint16_t>, 3> frames16;  // bit_depth 16
  // Unwrapped phase as the decoder reports it for these frames (the seed's sign: it falls
  // along the fringe axis), radians; NaN where the projector does not reach.
  Image<float> true_phase;
  Image<uint8_t> region;  // 0 = background without fringes, 1.. = object index
};

Result<SyntheticCapture> renderSyntheticFringes(const SyntheticOptions& options);

}  // namespace fringe::capture
