// What several benchmarks share: "WxH,..." size lists and the benchmarks' camera (the virtual
// rig's head at 800 mm, the geometric three-frame set, paced at a camera rate).
#pragma once

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "fringe/capture/virtual_camera.h"
#include "fringe/core/result.h"
#include "fringe/decode/calibration.h"
#include "fringe/decode/depth_frame.h"
#include "fringe/pipeline/pipeline.h"

namespace fringe::tools {

class ArgParser;

// "WxH,WxH,...".
Result<std::vector<std::pair<int, int>>> parseSizes(const std::string& list);

// --sizes bound to `sizes` (LIST of WxH): the field's sizes are the default --help shows.
void bindSizes(ArgParser& p, std::vector<std::pair<int, int>>& sizes);

// The benchmarks' camera: the virtual rig's head turning and nodding at 800 mm in front of a
// w x h camera, paced at `fps`, showing `method`'s three-frame set (the live default unless
// told: pipeline::kDefaultLiveMethod) decoded in 680..920 mm.
struct BenchCamera {
  decode::RigCalibration rig;
  pipeline::PipelineOptions options;  // decode settings for it; the rest at their defaults
  std::unique_ptr<capture::VirtualCamera> camera;
};
Result<BenchCamera> benchCamera(int w, int h, double fps, int loop_frames, uint64_t frame_limit,
                                decode::AbsoluteMethod method = pipeline::kDefaultLiveMethod);

// Depth frames of the virtual rig's moving head at w x h, decoded by the real pipeline: what
// the recorder is fed in `bench record` (real depth compresses like real depth, noise and all).
Result<std::vector<decode::DepthFrame>> renderedDepthFrames(int w, int h, int count);

}  // namespace fringe::tools
