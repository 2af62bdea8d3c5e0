// Shared set-up of the calibration tests: the rendered sessions they calibrate (the virtual
// rig's test truth, a 9x7 checkerboard with a blank strip, read noise 1 grey level, 0.6 px
// optical blur) and the comparisons against the truth.
#pragma once

#include <gtest/gtest.h>

#include <cstdio>
#include <string>
#include <vector>

#include "fringe/calibrate/board.h"
#include "fringe/decode/calibration.h"
#include "fringe/calibrate/virtual_session.h"

namespace fringe::calibrate::fixtures {

inline VirtualSessionOptions standardOptions() {
  VirtualSessionOptions o;
  o.truth = calibrationTestRig();
  o.board = *parseBoardSpec("checker:9x7:25:blank=200");
  o.photometric.exposure = 0.42;
  o.photometric.read_noise = 1.0;
  o.photometric.camera_blur_pixels = 0.6;
  o.views = 12;
  o.checker.squares_x = 8;
  o.checker.squares_y = 6;
  o.checker.square_px = 40;
  return o;
}

inline VirtualSessionOptions cameraOnly(int views) {
  VirtualSessionOptions o = standardOptions();
  o.camera_only = true;
  o.room_light = 1.6;
  o.views = views;
  o.max_tilt_degrees = 45;
  return o;
}

inline bool anyContains(const std::vector<std::string>& lines, const std::string& text) {
  for (const auto& l : lines)
    if (l.find(text) != std::string::npos) return true;
  return false;
}

inline void expectLensNear(const char* what, const decode::LensModel& got,
                           const decode::LensModel& truth, double focal_fraction, double centre_px,
                           double k1, double k2, double tangential = 0.001) {
  std::printf(
      "%s: fx %.2f (true %.2f) fy %.2f (%.2f) cx %.2f (%.2f) cy %.2f (%.2f) k1 %.5f (%.5f) k2 %.5f "
      "(%.5f) p1 %.5f (%.5f) p2 %.5f (%.5f)\n",
      what, got.fx, truth.fx, got.fy, truth.fy, got.cx, truth.cx, got.cy, truth.cy,
      got.distortion[0], truth.distortion[0], got.distortion[1], truth.distortion[1],
      got.distortion[2], truth.distortion[2], got.distortion[3], truth.distortion[3]);
  EXPECT_NEAR(got.fx, truth.fx, focal_fraction * truth.fx) << what;
  EXPECT_NEAR(got.fy, truth.fy, focal_fraction * truth.fy) << what;
  EXPECT_NEAR(got.cx, truth.cx, centre_px) << what;
  EXPECT_NEAR(got.cy, truth.cy, centre_px) << what;
  EXPECT_NEAR(got.distortion[0], truth.distortion[0], k1) << what;
  EXPECT_NEAR(got.distortion[1], truth.distortion[1], k2) << what;
  EXPECT_NEAR(got.distortion[2], truth.distortion[2], tangential) << what;
  EXPECT_NEAR(got.distortion[3], truth.distortion[3], tangential) << what;
}

}  // namespace fringe::calibrate::fixtures
