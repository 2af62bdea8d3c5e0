// Exposure advice for a projector-camera pair: how long each pattern is on screen, what share
// of a free-running camera's frames can see one pattern only, and the colour-wheel rule for
// DLP projectors (the seed's "at least 1/60th of a second": a DLP draws each frame as a
// sequence of colour-wheel segments, so an exposure of less than a whole number of display
// periods sees a different part of that sequence in every frame).
#pragma once

#include <string>
#include <vector>

namespace fringe::sync {

struct ExposurePlan {
  double display_hz = 60.0;
  int hold = 1;  // vsyncs per pattern
  double camera_fps = 60.0;
  double exposure_s = 0.008;
  double timing_sigma_s = 0.5e-3;  // the matcher's uncertainty (software sync)
  bool free_running = true;        // false: the camera is triggered from the projector's VSYNC
};

struct ExposureAdvice {
  double pattern_s = 0;    // how long one pattern is on screen
  double clean_share = 0;  // free running: share of frames whose exposure fits one pattern
  std::vector<std::string> notes;
  std::vector<std::string> warnings;
};

ExposureAdvice adviseExposure(const ExposurePlan& plan);

}  // namespace fringe::sync
