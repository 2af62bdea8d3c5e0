// Display-to-camera latency from flashes: the projector alternates black and white screens,
// the camera runs free and records each frame's brightness with its timestamp; the latency is
// the shift of the flip timeline that best explains the brightness of every frame.
//
// Model: a frame exposing [t, t + exposure] on the camera's clock sees white for the part of
// that interval covered by the white screens shifted by the latency; its brightness, between
// the black and white levels, is that fraction. The estimate minimises the squared difference
// over all frames (a coarse 0.1 ms scan, then a fine one); frames exposed across a flash edge
// carry the information, so a camera at a rate slightly off the display's samples every phase.
// Each edge is also fitted on its own, for the spread.
#pragma once

#include <string>
#include <vector>

#include "fringe/core/clock.h"
#include "fringe/core/result.h"

namespace fringe::sync {

struct FlashFrame {
  MonotonicTime timestamp{};  // the camera's (what the matcher will be given)
  double brightness = 0;      // mean grey level of the watched region
};

struct FlashFlip {
  MonotonicTime recorded{};  // the flip's time as the projector loop recorded it
  bool white = false;        // the screen from this flip on
};

struct LatencyOptions {
  double exposure_s = 0.008;
  double max_latency_s = 0.25;  // the scan: 0 to this
  std::vector<std::string> check() const;
};

struct LatencyEstimate {
  double latency_s = 0;         // the best fit over all frames
  double spread_s = 0;          // the standard deviation of the per-edge fits
  int edges = 0;                // flash edges the camera saw
  int edges_measured = 0;       // edges with a frame exposed across them (those fix the latency)
  double rms_residual = 0;      // fit residual, in units of the white-black difference
  double black = 0, white = 0;  // the camera's levels
};

Result<LatencyEstimate> estimateLatency(const std::vector<FlashFrame>& frames,
                                        const std::vector<FlashFlip>& flips,
                                        const LatencyOptions& options);

}  // namespace fringe::sync
