// The live camera's command-line options (fringe run --camera v4l2:PATH|libcamera:ID ...).
#pragma once

#include <memory>

#include "args.h"
#include "fringe/capture/frame_source.h"
#include "fringe/core/result.h"

namespace fringe::tools {

// --camera, --camera-format, --camera-size, --camera-fps, --camera-buffers, --camera-control,
// --camera-stall-s, --camera-reconnect, --camera-config.
void addCameraOptions(ArgParser& p);
// --camera-config FILE: fills in the camera options the command line leaves out (its controls
// go first, the command line's after them). Errors: unreadable file, not JSON, unknown keys,
// wrong types.
Status applyCameraConfig(ArgParser& p);
// Opens the camera --camera names (p.has("camera") must hold): a V4L2 or a libcamera camera.
Result<std::unique_ptr<capture::FrameSource>> openCameraFrom(const ArgParser& p,
                                                             int frames_per_pattern,
                                                             int first_phase_frame);

}  // namespace fringe::tools
