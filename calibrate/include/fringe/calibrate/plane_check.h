// `fringe calibrate check`: scan the flat board with the calibration and see what it measures.
// The board's decoded surface should be a plane (flatness), and its corners, found in the
// camera image and put on that surface, should lie the printed square size apart (scale). A
// wrong baseline or focal length shows up as a scale error, a wrong distortion as a bowl.
#pragma once

#include <filesystem>

#include "fringe/calibrate/board.h"
#include "fringe/core/result.h"
#include "fringe/decode/calibration.h"
#include "fringe/calibrate/session.h"

namespace fringe::calibrate {

struct PlaneCheck {
  int points = 0;              // decoded points on the board
  double flatness_rms_mm = 0;  // about the fitted plane: robust (1.4826 x median |distance|)
  double flatness_p99_mm = 0;  // 99th percentile of |distance|
  double distance_mm = 0;      // the plane's distance from the camera along the optical axis
  double tilt_degrees = 0;     // between the plane's normal and the optical axis
  int corners = 0;
  double scale_error_percent = 0;  // corner spacing measured / printed - 1
  double corner_rms_mm = 0;        // corners about the printed grid after the best similarity
};

// `view_dir` holds board.png and the column Gray-code + phase set of `spec` (a session view).
Result<PlaneCheck> checkPlane(const decode::RigCalibration& rig, const SessionSpec& spec,
                              const std::filesystem::path& view_dir, float noise_threshold);

}  // namespace fringe::calibrate
