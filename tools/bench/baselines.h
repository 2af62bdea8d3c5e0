// The decoders Fringe is measured against, run in the same process by `fringe bench`:
//  - SeedBaseline: a plain C++ port of the seed's ThreePhase decoder: std::atan2 per pixel, the
//    range/sum noise mask, a priority-queue flood fill from the image centre, the zscale/zskew
//    depth, a std::vector point cloud built per frame.
//  - OpenCvBaseline: OpenCV contrib's structured_light SinusoidalPattern (PSP) computePhaseMap
//    followed by phase_unwrapping's HistogramPhaseUnwrapping.
// Benchmark code only: nothing in the product depends on these.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace fringe::bench {

struct SeedPoint {
  float x, y, z;
};

struct SeedTimings {
  double wrap_ms = 0, unwrap_ms = 0, depth_ms = 0, total_ms = 0;
  std::size_t points = 0;
};

// One decode of three 8-bit frames; allocates its working memory per call, as the seed does.
SeedTimings runSeedBaseline(const uint8_t* i1, const uint8_t* i2, const uint8_t* i3, int width,
                            int height, float noise_tolerance, float zscale, float zskew,
                            std::vector<float>* unwrapped_cycles = nullptr);

struct OpenCvTimings {
  double phase_ms = 0, unwrap_ms = 0, total_ms = 0;
  bool ok = true;
  std::string error;
};

OpenCvTimings runOpenCvBaseline(const uint8_t* i1, const uint8_t* i2, const uint8_t* i3, int width,
                                int height, int periods_across, bool horizontal_fringes);

}  // namespace fringe::bench
