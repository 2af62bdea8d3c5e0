// LibcameraOptions::check(): built with or without libcamera (see libcamera_camera.h).
#include "fringe/capture/libcamera_camera.h"

namespace fringe::capture {

std::vector<std::string> LibcameraOptions::check() const {
  std::vector<std::string> problems;
  if (camera.empty()) problems.push_back("no libcamera camera given (an id, or 1 for the first)");
  if (width < 0 || height < 0 || (width == 0) != (height == 0))
    problems.push_back("the camera size must be WxH, both positive");
  if (buffers < 2 || buffers > 32) problems.push_back("the camera needs 2 to 32 buffers");
  if (!(fps >= 0 && fps <= 10000)) problems.push_back("the camera rate must be 0 to 10000 fps");
  if (exposure_us < 0) problems.push_back("the exposure must be positive (microseconds)");
  if (!(gain >= 0)) problems.push_back("the gain must be positive");
  if (frames_per_pattern < 1 || first_phase_frame < 0 || pattern_count < 1)
    problems.push_back("bad pattern cycle (frames per pattern >= 1, first phase >= 0)");
  return problems;
}

}  // namespace fringe::capture
